"""Typed, immutable parameters of the screw systems of Nagaoka (2011), in SI units.

Angles are radians (the CLI and YAML take degrees in ``*_deg`` fields).
Construction validates every field and raises
:class:`dynamics.errors.ParameterError` naming the field and its allowed range.

* :class:`ScrewUnit`: one Archimedean screw unit of the Screw Drive Rover
  (dissertation ch. 3, Table 3.4).
* :class:`DrillScrew`: the single conical screw unit SSD of the screw drill
  (dissertation 5.4, Fig. 5.10).
* :class:`CavitySoil`: the Mohr-Coulomb elasto-plastic soil of the cylindrical
  cavity expansion (dissertation 5.5.2), built from strength parameters and
  the elastic constants; :meth:`CavitySoil.from_soil` reuses a
  :class:`dynamics.params.Soil` preset's strength and density.
* :class:`Borer`: a cylinder pushed into the ground against Rankine skin
  friction (dissertation 5.3, Table 5.5).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from ..errors import check_range
from ..params import DEG, GRAVITY, Soil


class _Parameters:
    """replace() and to_dict() for the frozen parameter dataclasses below."""

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ScrewUnit(_Parameters):
    """One Archimedean screw unit: a cylinder of radius r0 with a helical flight out to R0.

    Attributes
    ----------
    slope_angle : float
        eta [rad], the flight's angle to the plane normal to the axis at the
        flight's mid-height (R0 + r0) / 2 (dissertation 4.1.2); the pitch is
        p = pi (R0 + r0) tan(eta) (:attr:`pitch`, the relation that puts the
        sign change of eq. 3.30 at 45 deg). Allowed [1, 89] deg.
    cylinder_radius : float
        r0 [m], radius of the screw cylinder.
    flight_radius : float
        R0 [m], radius of the flight edge (> r0).
    length : float
        b [m], the unit's length in contact with the soil along its axis.
    rear_angle_ratio : float
        c3 [-]: the rear contact angle theta'_sr = -c3 theta_sf (Table 3.4).
    transport_factor : float
        c5 [-]: the soil transportation factor of the synthetic model (eq. 3.46).
    wall_friction : float
        mu [-]: friction coefficient between the screw and the soil (eq. 3.42).
    lateral_pressure_ratio : float
        K0 [-]: the soil's lateral pressure ratio on the flight faces (eq. 3.42, F2).
    name, source : str
        Preset name and bibliographic source of the values.
    """

    slope_angle: float
    cylinder_radius: float
    flight_radius: float
    length: float
    rear_angle_ratio: float = 0.2
    transport_factor: float = 0.1
    wall_friction: float = 0.5
    lateral_pressure_ratio: float = 0.5
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        p = "unit"
        check_range(f"{p}.slope_angle", self.slope_angle, 1 * DEG, 89 * DEG, unit="deg", scale=1 / DEG)
        check_range(f"{p}.cylinder_radius", self.cylinder_radius, 0, 0.5, lo_open=True, unit="m")
        check_range(f"{p}.flight_radius", self.flight_radius, self.cylinder_radius, 0.5, lo_open=True, unit="m",
                    bounds="the lower bound is unit.cylinder_radius")
        check_range(f"{p}.length", self.length, 0, 2.0, lo_open=True, unit="m")
        check_range(f"{p}.rear_angle_ratio", self.rear_angle_ratio, 0, 1)
        check_range(f"{p}.transport_factor", self.transport_factor, 0, 1, lo_open=True)
        check_range(f"{p}.wall_friction", self.wall_friction, 0, 1.5)
        check_range(f"{p}.lateral_pressure_ratio", self.lateral_pressure_ratio, 0, 2, lo_open=True)

    @property
    def mean_radius(self) -> float:
        """R = (R0 + r0) / 2 [m], the flight's mid-height, where eta is measured."""
        return 0.5 * (self.flight_radius + self.cylinder_radius)

    @property
    def pitch(self) -> float:
        """p = 2 pi R tan(eta) [m]: the axial advance per revolution of a screw that does not slip."""
        return 2 * math.pi * self.mean_radius * math.tan(self.slope_angle)



@dataclass(frozen=True)
class DrillScrew(_Parameters):
    """A conical screw: a flight wound as a logarithmic helix on a cone, apex down (SSD, Fig. 5.10).

    The cone and the flight edge are similar cones with the apex at the tip, so
    at angle theta (measured along the flight from its top end) the cone radius,
    the flight-edge radius and the flight's height above the apex all scale by
    exp(-a theta) (:mod:`dynamics.screw.drill_geometry`).

    Attributes
    ----------
    length : float
        L [m], the screw's length from the apex to its top.
    cone_radius : float
        r_c [m], the cone's radius at the top (D_c / 2).
    flight_radius : float
        r_s [m], the flight edge's radius at the top (D_s / 2), > r_c.
    slope_angle : float
        eta [rad], the flight's slope to the horizontal at its mid-height
        (r_c + r_s) / 2; constant along a logarithmic helix. Allowed [1, 60] deg.
    turns : float
        Number of flight turns from the top toward the tip [-].
    """

    length: float
    cone_radius: float
    flight_radius: float
    slope_angle: float
    turns: float = 4.0
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        p = "screw"
        check_range(f"{p}.length", self.length, 0, 2.0, lo_open=True, unit="m")
        check_range(f"{p}.cone_radius", self.cone_radius, 0, 0.5, lo_open=True, unit="m")
        check_range(f"{p}.flight_radius", self.flight_radius, self.cone_radius, 0.5, lo_open=True, unit="m",
                    bounds="the lower bound is screw.cone_radius")
        check_range(f"{p}.slope_angle", self.slope_angle, 1 * DEG, 60 * DEG, unit="deg", scale=1 / DEG)
        check_range(f"{p}.turns", self.turns, 1, 20)

    @property
    def mean_radius(self) -> float:
        """r_sc at the top = (r_c + r_s) / 2 [m]."""
        return 0.5 * (self.cone_radius + self.flight_radius)

    @property
    def spiral_rate(self) -> float:
        """a [1/rad] of r(theta) = r(0) exp(-a theta): tan(eta) = a l / r_sc, so a = tan(eta) r_sc / L."""
        return math.tan(self.slope_angle) * self.mean_radius / self.length

    @property
    def cone_half_angle(self) -> float:
        """alpha_c = atan(r_c / L) [rad], the half apex angle of the inner cone."""
        return math.atan(self.cone_radius / self.length)

    @property
    def flight_half_angle(self) -> float:
        """alpha_s = atan(r_s / L) [rad], the half apex angle of the cone of the flight edge."""
        return math.atan(self.flight_radius / self.length)

    @property
    def end_angle(self) -> float:
        """theta_end = 2 pi turns [rad]."""
        return 2 * math.pi * self.turns



@dataclass(frozen=True)
class CavitySoil(_Parameters):
    """Mohr-Coulomb elasto-plastic soil for the cylindrical cavity expansion (dissertation 5.5.2).

    Attributes
    ----------
    friction_angle : float
        phi [rad], (0, 90) deg; also the soil-soil friction tan(phi) of the
        shear at the flight edge (eq. 5.15, F3).
    cohesion : float
        C [Pa].
    weight_density : float
        gamma = rho g [N/m^3].
    at_rest_ratio : float
        K0 [-], the coefficient of lateral earth pressure at rest.
    plastic_volume_change : float
        Delta [-], the mean change ratio of the cross section in the plastic zone (eq. 5.36).
    poisson_ratio : float
        nu [-], [0, 0.5).
    youngs_modulus : float
        E [Pa].
    wall_friction : float
        mu [-], the friction coefficient between the screw and the soil (eq. 5.15).
    """

    friction_angle: float
    cohesion: float
    weight_density: float
    at_rest_ratio: float = 0.5
    plastic_volume_change: float = 0.03
    poisson_ratio: float = 0.4
    youngs_modulus: float = 1.0e6
    wall_friction: float = 0.5
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        p = "soil"
        check_range(f"{p}.friction_angle", self.friction_angle, 1 * DEG, 60 * DEG, unit="deg", scale=1 / DEG)
        check_range(f"{p}.cohesion", self.cohesion, 0, 1e6, unit="Pa")
        check_range(f"{p}.weight_density", self.weight_density, 0, 1e5, lo_open=True, unit="N/m^3")
        check_range(f"{p}.at_rest_ratio", self.at_rest_ratio, 0, 3, lo_open=True)
        check_range(f"{p}.plastic_volume_change", self.plastic_volume_change, 0, 1)
        check_range(f"{p}.poisson_ratio", self.poisson_ratio, 0, 0.5, hi_open=True)
        check_range(f"{p}.youngs_modulus", self.youngs_modulus, 1e4, 1e11, unit="Pa")
        check_range(f"{p}.wall_friction", self.wall_friction, 0, 1.5)

    @classmethod
    def from_soil(cls, soil: Soil, **elastic) -> "CavitySoil":
        """A cavity soil with the strength (phi, c) and weight density of a :class:`dynamics.params.Soil`.

        ``elastic``: the other fields (K0, Delta, nu, E, mu; defaults the nominal quartz sand of 5.5.3).
        """
        return cls(friction_angle=soil.friction_angle, cohesion=soil.cohesion, weight_density=soil.weight_density,
                   name=elastic.pop("name", soil.name), source=elastic.pop("source", soil.source), **elastic)



@dataclass(frozen=True)
class Borer(_Parameters):
    """A cylinder of radius R_r pushed into the ground, its lateral surface in contact over H_r (Table 5.5).

    Attributes
    ----------
    radius : float
        R_r [m].
    length : float or None
        H_r [m], the length of the lateral surface in contact; ``None`` for a
        boring drill, whose rod reaches the surface (H_r = h, the apex depth).
    density : float
        rho [kg/m^3], the soil's bulk density.
    gravity : float
        g [m/s^2].
    """

    radius: float
    length: float | None
    density: float = 1600.0
    gravity: float = GRAVITY
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        check_range("borer.radius", self.radius, 0, 2.0, lo_open=True, unit="m")
        if self.length is not None:
            check_range("borer.length", self.length, 0, 100.0, lo_open=True, unit="m")
        check_range("borer.density", self.density, 0, 2e4, lo_open=True, unit="kg/m^3")
        check_range("borer.gravity", self.gravity, 0, 30.0, lo_open=True, unit="m/s^2")
