"""Named parameter sets of the screw systems, with their sources (Nagaoka 2011).

Screw Drive Rover units
-----------------------
``nagaoka-eta5``, ``nagaoka-eta16``, ``nagaoka-eta30``
    Dissertation Table 3.4: slope angle eta 5, 16, 30 deg, cylinder radius r0
    35 mm, flight radius R0 50 mm, c3 0.2 (Fig. 3.20(a)). Length b 0.256 m:
    Table 3.4 gives none; the laboratory unit of Fig. 4.2 (same R0) is 256 mm
    long. c5 0.1 (Fig. 3.23). The synthetic model's mu 0.5 and K0 0.5 are not
    given for the rover: the nominal quartz-sand values of section 5.5.3 are
    used (its drawbar pull does not depend on either, docs/screw.md). The soil
    of Table 3.4 is the ``lunar`` preset of :mod:`dynamics.presets`
    (c4 = ``slip_sinkage``).

Drill screws
------------
``ssd``
    The single conical screw unit SSD (dissertation 5.4): L 0.05 m, D_c
    0.03 m, D_s 0.05 m, slope angle 10 deg. The number of flight turns (4) is
    not given in the text (chapter 2's geometry is not in it): four turns of
    the logarithmic helix end 8.5 mm above the apex.

Cavity-expansion soils
----------------------
``quartz-sand``
    Dissertation 5.5.3, the nominal quartz sand: phi 33 deg, C 0 Pa,
    rho 1523 kg/m^3 (gamma = rho g, g = 9.81 m/s^2), K0 0.5, Delta 0.03,
    nu 0.4, E 1.0e6 Pa, mu 0.5.

Borers (Table 5.5)
------------------
``boring-drill``: R_r 0.05 m, H_r = h (the rod reaches the surface), g 9.81 m/s^2, rho 1600 kg/m^3.
``subsurface-explorer``: R_r 0.05 m, H_r 0.3 m, g 9.81 m/s^2, rho 1600 kg/m^3.
"""

from __future__ import annotations

from ..params import DEG, GRAVITY
from ..presets import SOILS, _get
from .params import Borer, CavitySoil, DrillScrew, ScrewUnit

_TABLE_3_4 = "Nagaoka, PhD dissertation 2011, Table 3.4 (length from Fig. 4.2; c5 from Fig. 3.23; mu, K0 from 5.5.3)"

SCREW_UNITS: dict[str, ScrewUnit] = {
    f"nagaoka-eta{eta}": ScrewUnit(slope_angle=eta * DEG, cylinder_radius=0.035, flight_radius=0.05, length=0.256,
                                   rear_angle_ratio=0.2, transport_factor=0.1, wall_friction=0.5,
                                   lateral_pressure_ratio=0.5, name=f"nagaoka-eta{eta}", source=_TABLE_3_4)
    for eta in (5, 16, 30)
}

DRILL_SCREWS: dict[str, DrillScrew] = {
    "ssd": DrillScrew(length=0.05, cone_radius=0.015, flight_radius=0.025, slope_angle=10 * DEG, turns=4.0,
                      name="ssd", source="Nagaoka, PhD dissertation 2011, 5.4 (SSD prototype); 4 turns assumed"),
}

CAVITY_SOILS: dict[str, CavitySoil] = {
    "quartz-sand": CavitySoil(friction_angle=33 * DEG, cohesion=0.0, weight_density=1523.0 * GRAVITY,
                              at_rest_ratio=0.5, plastic_volume_change=0.03, poisson_ratio=0.4,
                              youngs_modulus=1.0e6, wall_friction=0.5, name="quartz-sand",
                              source="Nagaoka, PhD dissertation 2011, 5.5.3 (nominal quartz sand)"),
}

BORERS: dict[str, Borer] = {
    "boring-drill": Borer(radius=0.05, length=None, density=1600.0, gravity=9.81, name="boring-drill",
                          source="Nagaoka, PhD dissertation 2011, Table 5.5"),
    "subsurface-explorer": Borer(radius=0.05, length=0.3, density=1600.0, gravity=9.81, name="subsurface-explorer",
                                 source="Nagaoka, PhD dissertation 2011, Table 5.5"),
}


def screw_unit(name: str) -> ScrewUnit:
    """Screw Drive Rover unit preset by name."""
    return _get(SCREW_UNITS, "unit", name)


def drill_screw(name: str) -> DrillScrew:
    """Drill screw preset by name."""
    return _get(DRILL_SCREWS, "screw", name)


def cavity_soil(name: str) -> CavitySoil:
    """Cavity-expansion soil by name: a preset of :data:`CAVITY_SOILS`, or a wheel-soil preset of
    :data:`dynamics.presets.SOILS` with its friction angle, cohesion and density and the nominal quartz
    sand's elastic constants (:meth:`CavitySoil.from_soil`)."""
    if name not in SOILS or name in CAVITY_SOILS:
        return _get({**CAVITY_SOILS, **SOILS}, "soil", name)  # the allowed names of both tables if unknown
    nominal = CAVITY_SOILS["quartz-sand"]
    return CavitySoil.from_soil(SOILS[name], at_rest_ratio=nominal.at_rest_ratio,
                                plastic_volume_change=nominal.plastic_volume_change,
                                poisson_ratio=nominal.poisson_ratio, youngs_modulus=nominal.youngs_modulus,
                                wall_friction=nominal.wall_friction,
                                source=f"{SOILS[name].source}; elastic constants of {nominal.source}")


def borer(name: str) -> Borer:
    """Borer preset (Table 5.5) by name."""
    return _get(BORERS, "borer", name)
