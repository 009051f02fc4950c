"""Named parameter sets with their sources.

Soils
-----
``icra2019``
    Seed paper, Pavlov & Johnson (ICRA 2019), Table I (Soil Direct #90 sand):
    phi 29 deg, c 0, n 1.0, k_c 0.9 kN/m^(n+1), k_phi 1523.4 kN/m^(n+2),
    K 0.025 m. Density not given: 1500 kg/m^3 assumed (typical loose sand).
``icra2019-calibrated``
    A later (unpublished) calibration of the same sand by the seed paper's
    authors: lumped k = k_c/b + k_phi =
    8000 kN/m^(n+2) (stored as k_phi, k_c = 0), n = 1.46, c = 1.0 kPa,
    phi 29 deg, K = 0.021 m, density 1330 kg/m^3. The slip-dependent exponent
    (+0.01 s) is not modelled.
``dry-sand``
    Wong, *Theory of Ground Vehicles* (4th ed., 2008), Table 2.3, dry sand:
    n 1.1, k_c 0.99, k_phi 1528.43, c 1.04 kPa, phi 28 deg; K 0.025 m
    (upper end of Wong's 0.01-0.025 m for sand); density 1600 kg/m^3.
``lunar``
    Nagaoka dissertation (2011), Table 3.4, lunar soil simulant: phi 35 deg,
    c 170 Pa, k_phi 814.4 kN/m^(n+2), k_c 1379 N/m^(n+1), K 0.018 m, n 1.0,
    c1 0.4, c2 0.15; density 1600 kg/m^3 assumed, lunar gravity not applied
    (gravity belongs to the rover).
``toyoura``
    Ishigami et al. (J. Field Robotics 2007), Toyoura sand: n 1.0,
    k_c 1.37, k_phi 814, c 0.8 kPa, phi 37.2 deg, K 0.01 m (the paper lets
    K_y depend on slip angle; a constant is used here), c1 0.4, c2 0.15;
    density 1500 kg/m^3.
``sandy-loam``
    Wong (2008), Table 2.3, sandy loam (11 % moisture): n 0.7, k_c 5.27,
    k_phi 1515.04, c 1.7 kPa, phi 29 deg, K 0.025 m; density 1700 kg/m^3.
``testbed-sand``
    The seed paper's authors' calibration of their testbed sand for the K10
    testbed wheel, from the header of ``data/wheel_testbed_trials.csv``
    (their public repository robomechanics/3d-terramechanics): lumped
    k = 8000 kN/m^(n+2) (stored as k_phi, k_c = 0), n = n0 + n1 s driving,
    n0 + n2 |s| braking with n0 1.46, n1 0.01, n2 0.74, c 1 kPa, phi 29 deg,
    K 0.021 m (both directions), density 1330 kg/m^3. Where the model cannot
    take it: the authors tuned the peak-stress angle per slip angle (values
    not given; Ishigami's c1 0.4, c2 0.15 are used), and their 3-D model's
    contact geometry is approximated by ``sideways_contact``,
    ``side_crossing`` and ``shear_resultant`` (on).
``testbed-calibrated``
    Fitted by ``trenchplan calibrate`` to the 108 trials of
    ``data/wheel_testbed_trials.csv`` (k10-testbed wheel, base testbed-sand,
    sideways contact, crossing-time limit and shear on the resultant
    displacement on; 10 parameters, 4 starts, all reaching the same optimum):
    k 11367 kN/m^(n+2), K_x 37.9 mm, K_y 28.7 mm, c1 0.268, c2 -0.187,
    lambda 0.425, n1 0.221, n2 0.752 (braking along the heading), lateral
    softening a 3.45, grouser thrust along the heading chi 1 (at the top of
    its range: the whole heading shear across the grousers). The soil's
    strength and density (phi 29 deg, c 1 kPa, 1330 kg/m^3) and n0 1.46 are
    the authors' calibration, not fitted, so the bulldozing terms (frontal
    and side face) carry no fitted parameter. The command, the fit report and
    the cross-validation are in README.md ("Wheel model against the testbed
    trials").

Wheels
------
``k10-mini``
    Seed paper Table I: r 48 mm, b 50 mm, h_g 5 mm, zeta 0.1; mu = 0.1
    (the grouser blend of docs/references.md; zeta already includes mu).
``k10-testbed``
    The seed paper's authors' testbed wheel (header of
    ``data/wheel_testbed_trials.csv`` and shared notes): r 58 mm to the rim,
    b 50 mm, h_g 5 mm, mu 0.1, zeta 0.2.
``k10-testbed-smooth``
    The same testbed wheel without grousers, as in the seed paper's authors'
    rover parameters (robomechanics/3d-terramechanics, the repository cited in
    the header of ``data/wheel_testbed_trials.csv``): r 58 mm, b 50 mm, h_g 0,
    tip ratio mu 1 (the whole rim is the contact surface). zeta 0: no grousers
    to fill (eq. 3 of the seed paper carries no soil at h_g = 0 whatever zeta;
    the paper observes that smooth wheels carry some, which it does not model).
    Every grouser term is off on it (docs/wheel.md, "Terms that need grousers").

Rovers
------
``k10-mini``
    NASA Ames K10 mini ("microwave-sized"). Mass 4.08 kg so that each wheel
    carries the seed paper's 10 N under Earth gravity; wheelbase 0.30 m,
    track 0.30 m, pivot 0.12 m above ground at mid-wheelbase. Geometry is an
    estimate: the paper gives none.
"""

from __future__ import annotations

from .errors import InputError
from .params import Rover, Soil, Wheel

SOILS: dict[str, Soil] = {
    "icra2019": Soil.from_table(
        phi_deg=29.0, c_kpa=0.0, n=1.0, k_c_table=0.9, k_phi_table=1523.4, K=0.025,
        density=1500.0, name="icra2019",
        source="Pavlov & Johnson, ICRA 2019, Table I (Soil Direct #90 sand)",
    ),
    "icra2019-calibrated": Soil.from_table(
        phi_deg=29.0, c_kpa=1.0, n=1.46, k_c_table=0.0, k_phi_table=8000.0, K=0.021,
        density=1330.0, name="icra2019-calibrated",
        source="later calibration of Soil Direct #90 by the seed paper's authors (unpublished)",
    ),
    "dry-sand": Soil.from_table(
        phi_deg=28.0, c_kpa=1.04, n=1.1, k_c_table=0.99, k_phi_table=1528.43, K=0.025,
        density=1600.0, c1=0.43, c2=0.32, name="dry-sand",
        source="Wong, Theory of Ground Vehicles, 4th ed. 2008, Table 2.3",
    ),
    "lunar": Soil.from_table(
        phi_deg=35.0, c_kpa=0.17, n=1.0, k_c_table=1.379, k_phi_table=814.4, K=0.018,
        density=1600.0, slip_sinkage=0.02, name="lunar",
        source="Nagaoka, PhD dissertation 2011, Table 3.4 (lunar soil simulant)",
    ),
    "toyoura": Soil.from_table(
        phi_deg=37.2, c_kpa=0.8, n=1.0, k_c_table=1.37, k_phi_table=814.0, K=0.01,
        density=1500.0, name="toyoura",
        source="Ishigami et al., J. Field Robotics 24(3) 2007 (Toyoura sand)",
    ),
    "sandy-loam": Soil.from_table(
        phi_deg=29.0, c_kpa=1.7, n=0.7, k_c_table=5.27, k_phi_table=1515.04, K=0.025,
        density=1700.0, name="sandy-loam",
        source="Wong, Theory of Ground Vehicles, 4th ed. 2008, Table 2.3",
    ),
    "testbed-sand": Soil.from_table(
        phi_deg=29.0, c_kpa=1.0, n=1.46, k_c_table=0.0, k_phi_table=8000.0, K=0.021,
        density=1330.0, exponent_driving=0.01, exponent_braking=0.74, sideways_contact=True, side_crossing=True,
        shear_resultant=True,
        name="testbed-sand",
        source="the seed paper's authors' calibration of their testbed sand, header of "
        "data/wheel_testbed_trials.csv (robomechanics/3d-terramechanics)",
    ),
    "testbed-calibrated": Soil.from_table(
        phi_deg=29.0, c_kpa=1.0, n=1.46, k_c_table=0.0, k_phi_table=11367.0, K=0.037922, K_y=0.028726,
        density=1330.0, c1=0.26754, c2=-0.18709, rebound_ratio=0.42492, exponent_driving=0.22128,
        exponent_braking=0.75242, modulus_lateral=3.4526, grouser_thrust_fraction=1.0, sideways_contact=True,
        side_crossing=True, shear_resultant=True,
        name="testbed-calibrated",
        source="trenchplan calibrate data/wheel_testbed_trials.csv --wheel k10-testbed --soil testbed-sand "
        "--fit k_phi,shear_modulus_x,shear_modulus_y,c1,c2,rebound_ratio,exponent_driving,exponent_braking,"
        "modulus_lateral,grouser_thrust_fraction (rounded; phi, c, n0 and density are the authors' calibration; README)",
    ),
}

WHEELS: dict[str, Wheel] = {
    "k10-mini": Wheel(
        radius=0.048, width=0.050, grouser_height=0.005, grouser_tip_ratio=0.1,
        grouser_fill=0.1, name="k10-mini",
        source="Pavlov & Johnson, ICRA 2019, Table I (K10 mini wheel)",
    ),
    "k10-testbed": Wheel(
        radius=0.058, width=0.050, grouser_height=0.005, grouser_tip_ratio=0.1,
        grouser_fill=0.2, name="k10-testbed",
        source="the seed paper's authors' testbed wheel, header of data/wheel_testbed_trials.csv",
    ),
    "k10-testbed-smooth": Wheel(
        radius=0.058, width=0.050, grouser_height=0.0, grouser_tip_ratio=1.0,
        grouser_fill=0.0, name="k10-testbed-smooth",
        source="the seed paper's authors' testbed wheel without grousers, their rover parameters "
        "(robomechanics/3d-terramechanics, cited in the header of data/wheel_testbed_trials.csv)",
    ),
}

ROVERS: dict[str, Rover] = {
    "k10-mini": Rover(
        mass=4.0 * 10.0 / 9.81, wheelbase=0.30, track=0.30, wheel=WHEELS["k10-mini"],
        cg_x=0.0, pivot_x=0.0, pivot_height=0.12, name="k10-mini",
        source="NASA Ames K10 mini; 10 N per wheel as in the seed paper, geometry estimated",
    ),
}


class UnknownPreset(InputError):
    """A preset name that is not in the table; the message lists the allowed names."""


def _get(table: dict, kind: str, name: str):
    if name not in table:
        raise UnknownPreset(f"{kind} = '{name}' is unknown: allowed {', '.join(sorted(table))}")
    return table[name]


def soil(name: str) -> Soil:
    """Soil preset by name (see module docstring for sources)."""
    return _get(SOILS, "soil", name)


def wheel(name: str) -> Wheel:
    """Wheel preset by name."""
    return _get(WHEELS, "wheel", name)


def rover(name: str) -> Rover:
    """Rover preset by name."""
    return _get(ROVERS, "rover", name)
