"""Typed, immutable physical parameters in SI units.

Angles are radians. Bekker moduli are stored in SI: ``k_c`` in N/m^(n+1) and
``k_phi`` in N/m^(n+2) (tables usually give kN/m^(n+1) and kN/m^(n+2): use
:meth:`Soil.from_table` to convert). Construction validates every field and
raises :class:`dynamics.errors.ParameterError` naming the field and range.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

from .errors import check_range

DEG = math.pi / 180.0
GRAVITY = 9.81  # m/s^2, Earth: the paper's testbed
#: Largest sinkage exponent at any slip (Bekker's sinkage estimate needs n < 3) [-].
MAX_EXPONENT = 2.8


@dataclass(frozen=True)
class Soil:
    """Soil parameters (Bekker pressure-sinkage, Janosi-Hanamoto shear, Mohr-Coulomb).

    Attributes
    ----------
    friction_angle : float
        Internal friction angle phi [rad]; also used as the angle of repose of
        the displaced soil in the trench model (seed paper, Table I, eq. 4).
    cohesion : float
        Cohesion c [Pa].
    sinkage_exponent : float
        Bekker sinkage exponent n [-].
    k_c : float
        Cohesive modulus [N/m^(n+1)].
    k_phi : float
        Frictional modulus [N/m^(n+2)].
    shear_modulus_x : float
        Longitudinal shear deformation modulus K_x [m].
    shear_modulus_y : float
        Lateral shear deformation modulus K_y [m].
    weight_density : float
        Bulk weight density gamma = rho g [N/m^3].
    c1, c2 : float
        theta_m = (c1 + c2 s) theta_1 [-].
    rebound_ratio : float
        lambda in theta_2 = -acos(1 - lambda z0 / r) [-], 0 gives theta_2 = 0.
    slip_sinkage : float
        c4 in h = h0 + c4 s (dissertation eq. 3.29) [m]; used only when the
        slip-sinkage option is switched on.
    exponent_driving, exponent_braking, exponent_lateral : float
        n1, n2, n3 of the slip-dependent sinkage exponent
        n = n0 + n1 max(s, 0) + n2 max(cos beta - rho, 0) + n3 (1 - cos beta) [-]
        (rho = r omega / v; the braking term is -s at beta = 0), n0 =
        ``sinkage_exponent`` (Ding et al., J. Terramechanics 48(1), 2011, for
        n1; the braking term as calibrated by the seed paper's authors; the
        lateral term is this package's extension to slip angle, see
        docs/wheel.md). All 0 (a constant exponent) unless a preset sets them.
    modulus_lateral : float
        a in the lateral softening of the pressure-sinkage modulus,
        k exp(-a (1 - cos beta)) [-] (docs/wheel.md, "Lateral softening of the
        modulus"; :func:`dynamics.stress.contact_modulus`). 0 (off) unless a
        preset sets it.
    side_crossing : bool
        Crossing-time limit of the rim's shear travel along the heading
        (docs/wheel.md, "Crossing-time limit"; :func:`dynamics.stress.rim_travel`):
        at a slip angle a soil element leaves the rim sideways after crossing
        the wheel's width, so the rim shears it along the heading for at most
        that time. False (the classical kinematics) for the published presets.
    shear_resultant : bool
        One Janosi-Hanamoto curve on the resultant of the scaled shear
        displacements (j_x / K_x, j_y / K_y), so that the shear stress never
        exceeds the Mohr-Coulomb limit as a vector and points along the scaled
        displacement (docs/wheel.md, "Shear on the resultant displacement";
        :func:`dynamics.stress.resultant_fractions`). False (Ishigami's
        independent directions) for the published presets.
    grouser_thrust_fraction : float
        chi, with ``shear_resultant``: the grousers carry a fraction
        chi e cos(beta) of the shear along the heading on the heading
        displacement alone (Janosi-Hanamoto on j_x, as Ishigami 2007), the
        rest on the resultant curve; the lateral shear stays on the resultant [-]
        (docs/wheel.md, "Grouser thrust along the heading";
        :func:`dynamics.stress.shear_stresses`). e is the wheel's grouser
        engagement (:func:`dynamics.contact.grouser_engagement`): 1 for grousers
        of 3 mm or more, 0 for a smooth rim. 0 unless a preset sets it;
        without ``shear_resultant`` the heading shear is on j_x alone anyway
        and it is not used.
    sideways_contact : bool
        Contact and bulldozing of a wheel whose travel turns sideways
        (docs/wheel.md, "Sideways contact"): the rear of the rim and of the
        side face meet fresh soil with weight sin^2(beta) (exit angle
        theta_2 = -acos(1 - lambda' z0 / r), lambda' = lambda + (1 - lambda)
        sin^2(beta); side-face bulldozing by vertical slices over the whole
        submerged face), and the bulldozing resultant B cos(beta) + S |sin beta|
        acts against the travel (after the dissertation's decomposition along
        the motion, eq. 3.33). False (the classical geometry) for the
        published presets, which were identified with it.
    name, source : str
        Preset name and bibliographic source of the values.
    """

    friction_angle: float
    cohesion: float
    sinkage_exponent: float
    k_c: float
    k_phi: float
    shear_modulus_x: float
    shear_modulus_y: float
    weight_density: float = 1500.0 * GRAVITY
    c1: float = 0.4
    c2: float = 0.15
    rebound_ratio: float = 0.0
    slip_sinkage: float = 0.0
    exponent_driving: float = 0.0
    exponent_braking: float = 0.0
    exponent_lateral: float = 0.0
    modulus_lateral: float = 0.0
    grouser_thrust_fraction: float = 0.0
    side_crossing: bool = False
    shear_resultant: bool = False
    sideways_contact: bool = False
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        p = f"soil.{self.name}" if self.name != "custom" else "soil"
        check_range(f"{p}.friction_angle", self.friction_angle, 0, math.pi / 2,
                    lo_open=True, hi_open=True, unit="deg", scale=1 / DEG)
        check_range(f"{p}.cohesion", self.cohesion, 0, 1e6, unit="Pa")
        check_range(f"{p}.sinkage_exponent", self.sinkage_exponent, 0.2, 2.5)
        check_range(f"{p}.k_c", self.k_c, -1e8, 1e8, unit="N/m^(n+1)")
        check_range(f"{p}.k_phi", self.k_phi, 0, 1e10, lo_open=True, unit="N/m^(n+2)")
        check_range(f"{p}.shear_modulus_x", self.shear_modulus_x, 0, 1.0, lo_open=True, unit="m")
        check_range(f"{p}.shear_modulus_y", self.shear_modulus_y, 0, 1.0, lo_open=True, unit="m")
        check_range(f"{p}.weight_density", self.weight_density, 0, 1e5, lo_open=True, unit="N/m^3")
        check_range(f"{p}.c1", self.c1, 0, 1, hi_open=True)
        check_range(f"{p}.c2", self.c2, -1, 1)
        check_range(f"{p}.rebound_ratio", self.rebound_ratio, 0, 1)
        check_range(f"{p}.slip_sinkage", self.slip_sinkage, 0, 0.5, unit="m")
        check_range(f"{p}.exponent_driving", self.exponent_driving, -1, 1)
        check_range(f"{p}.exponent_braking", self.exponent_braking, -1, 1.5)
        check_range(f"{p}.exponent_lateral", self.exponent_lateral, -1, 1.5)
        check_range(f"{p}.modulus_lateral", self.modulus_lateral, 0, 10)
        check_range(f"{p}.grouser_thrust_fraction", self.grouser_thrust_fraction, 0, 1)
        check_range(f"{p}.largest sinkage exponent n0 + max(n1, n2) + n3", self.largest_exponent,
                    0.2, MAX_EXPONENT)

    @property
    def largest_exponent(self):
        """n0 + max(n1, n2, 0) + max(n3, 0): the largest sinkage exponent over all slips [-]."""
        return self.sinkage_exponent + max(self.exponent_driving, self.exponent_braking, 0.0) \
            + max(self.exponent_lateral, 0.0)

    @property
    def exponent_varies(self) -> bool:
        """True if the sinkage exponent depends on slip (any of n1, n2, n3 nonzero, or symbolic)."""
        return any(not isinstance(v, (int, float)) or v != 0
                   for v in (self.exponent_driving, self.exponent_braking, self.exponent_lateral))

    @classmethod
    def from_table(
        cls,
        *,
        phi_deg: float,
        c_kpa: float,
        n: float,
        k_c_table: float,
        k_phi_table: float,
        K: float,
        K_y: float | None = None,
        density: float = 1500.0,
        **kw,
    ) -> "Soil":
        """Build from a table row in the usual units (deg, kPa, kN/m^(n+1), kN/m^(n+2), m, kg/m^3)."""
        return cls(
            friction_angle=phi_deg * DEG,
            cohesion=c_kpa * 1e3,
            sinkage_exponent=n,
            k_c=k_c_table * 1e3,
            k_phi=k_phi_table * 1e3,
            shear_modulus_x=K,
            shear_modulus_y=K if K_y is None else K_y,
            weight_density=density * GRAVITY,
            **kw,
        )

    def replace(self, **changes) -> "Soil":
        return replace(self, **changes)

    def with_symbols(self, **symbols) -> "Soil":
        """A copy whose named fields are casadi expressions (unvalidated).

        For building the wheel physics as a function of soil parameters
        (calibration, :mod:`planner.calibrate`): the physics reads every field
        through casadi operations, so a field may be a symbol. The result is not
        a valid preset: never hash it into a cached Function, and validate the
        numbers it is evaluated at by building a real :class:`Soil` from them.
        """
        unknown = set(symbols) - set(self.__dataclass_fields__)
        if unknown:
            raise ValueError(f"soil has no field {', '.join(sorted(unknown))}")
        out = object.__new__(Soil)
        for name in self.__dataclass_fields__:
            object.__setattr__(out, name, symbols.get(name, getattr(self, name)))
        return out

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Wheel:
    """Rigid wheel, grousered or smooth (``grouser_height`` 0).

    Attributes
    ----------
    radius : float
        r [m], to the rim (grouser roots).
    width : float
        b [m].
    grouser_height : float
        h_g [m]; every grouser term vanishes continuously as h_g -> 0
        (docs/wheel.md, "Terms that need grousers").
    grouser_tip_ratio : float
        mu, the fraction of the rim area covered by grouser tips [-].
    grouser_fill : float
        zeta, the grouser volume fraction of eq. 3 of the seed paper: mu times
        the fraction of each grouser filled with soil while trenching [-].
    name : str
        Preset name.
    """

    radius: float
    width: float
    grouser_height: float = 0.0
    grouser_tip_ratio: float = 0.1
    grouser_fill: float = 0.1
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        p = "wheel"
        check_range(f"{p}.radius", self.radius, 0, 2.0, lo_open=True, unit="m")
        check_range(f"{p}.width", self.width, 0, 2.0, lo_open=True, unit="m")
        check_range(f"{p}.grouser_height", self.grouser_height, 0, 0.5 * self.radius, unit="m")
        check_range(f"{p}.grouser_tip_ratio", self.grouser_tip_ratio, 0, 1)
        check_range(f"{p}.grouser_fill", self.grouser_fill, 0, 1)

    @property
    def diameter(self) -> float:
        return 2.0 * self.radius

    def replace(self, **changes) -> "Wheel":
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Rover:
    """Four-wheel rover on two rockers joined by an unactuated pivot (differential).

    Frame: x forward (direction of travel), y to the right, z up; the origin is
    the centre of the wheel contact rectangle on the ground. Each rocker
    carries a front and a rear wheel and pivots about a transverse axis.

    Attributes
    ----------
    mass : float
        Total mass [kg].
    wheelbase : float
        Distance between front and rear axles [m].
    track : float
        Distance between left and right wheel centre planes [m].
    cg_x : float
        Forward position of the centre of gravity from the mid-wheelbase [m].
    pivot_x : float
        Forward position of the rocker pivot from the mid-wheelbase [m].
    pivot_height : float
        Height of the rocker pivot above the ground [m].
    gravity : float
        Gravitational acceleration [m/s^2].
    wheel : Wheel
        The wheel fitted at all four corners.
    """

    mass: float
    wheelbase: float
    track: float
    wheel: Wheel
    cg_x: float = 0.0
    pivot_x: float = 0.0
    pivot_height: float = 0.1
    gravity: float = GRAVITY
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        check_range("rover.mass", self.mass, 0, 1e4, lo_open=True, unit="kg")
        check_range("rover.wheelbase", self.wheelbase, self.wheel.diameter, 20.0, unit="m",
                    bounds="the lower bound is the wheel's diameter: front and rear wheels may not overlap")
        check_range("rover.track", self.track, self.wheel.width, 20.0, lo_open=True, unit="m",
                    bounds="the lower bound is the wheel's width")
        check_range("rover.cg_x", self.cg_x, -0.5 * self.wheelbase, 0.5 * self.wheelbase,
                    lo_open=True, hi_open=True, unit="m", bounds="within half the wheelbase of its middle")
        check_range("rover.pivot_x", self.pivot_x, -0.5 * self.wheelbase, 0.5 * self.wheelbase,
                    lo_open=True, hi_open=True, unit="m", bounds="within half the wheelbase of its middle")
        check_range("rover.pivot_height", self.pivot_height, 0, 10.0, lo_open=True, unit="m")
        check_range("rover.gravity", self.gravity, 0, 30.0, lo_open=True, unit="m/s^2")

    @property
    def weight(self) -> float:
        """Total weight [N]."""
        return self.mass * self.gravity

    def replace(self, **changes) -> "Rover":
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


#: Smallest sinkage [m] and load [N] a state may have: a nanometre and a micronewton. Below about
#: 1e-248 N and 1e-312 m (subnormal numbers) the Bekker powers underflow and the models return NaN;
#: nothing physical is lighter or shallower than these bounds.
MIN_SINKAGE = 1e-9
MIN_LOAD = 1e-6
MAX_LOAD = 1e5


def check_state(wheel: Wheel, *, sinkage=None, slip_ratio=None, slip_angle=None, load=None) -> None:
    """Validate a numeric wheel state; symbolic arguments are skipped.

    Ranges: sinkage in [:data:`MIN_SINKAGE`, 2 r) m, slip ratio in [-1, 1),
    slip angle in [-90, 90] deg, load in [:data:`MIN_LOAD`, :data:`MAX_LOAD`] N.
    """
    def num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if num(sinkage):
        check_range("sinkage", sinkage, MIN_SINKAGE, wheel.diameter, hi_open=True, unit="m")
    if num(slip_ratio):
        check_range("slip_ratio", slip_ratio, -1, 1, hi_open=True)
    if num(slip_angle):
        check_range("slip_angle", slip_angle, -math.pi / 2, math.pi / 2, unit="deg", scale=1 / DEG)
    if num(load):
        check_range("load", load, MIN_LOAD, MAX_LOAD, unit="N")


__all__ = ["DEG", "GRAVITY", "MIN_SINKAGE", "MIN_LOAD", "MAX_LOAD", "Soil", "Wheel", "Rover", "check_state", "field"]
