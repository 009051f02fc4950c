"""Geometry and contact of a Screw Drive Rover unit (Nagaoka 2011, section 3.4).

The unit lies with its axis x along the direction it faces, sunk h below the
surface (measured at the flight edge, radius R0). Angles theta_s are measured
at the axis from the downward vertical, in the cross-section normal to the
axis, positive toward the side where the rotating surface enters the soil.

The flight pushes the soil along its normal n, which at the bottom of the
unit is horizontal at eta from the axis (eta the slope angle): the thrust of
one unit is F n, so F cos(eta) along x and F sin(eta) sideways (eqs. 3.34,
3.37). In the vertical plane that contains n (the shear plane) the unit's
envelope, a cylinder of radius R0, is the ellipse of eq. (3.23) with
gamma_E = 90 deg - eta: semi-axes R0 (vertical) and R0 / sin(eta) (along n).
Readings of the garbled equations: docs/screw.md.
"""

from __future__ import annotations

import math

import casadi as ca

from ..branching import Ops
from ..contact import Contact, entry_angle, peak_angle, sinkage_exponent
from ..params import Soil, Wheel
from .params import ScrewUnit

#: Blend width of the slip-sinkage relu and of the bulldozing depth [m].
DEPTH_WIDTH = 1e-4

#: Floor of the bulldozing depth h_B [m]: a nanometre, B(h_B) there is about 1e-7 N.
MIN_BULLDOZING_DEPTH = 1e-9

#: The running sinkage h may reach at most this fraction of R0 + r0, where the front cap is buried (the
#: bulldozing law needs h_B < 2 r0) [-].
MAX_SINKAGE_FRACTION = 0.999


def envelope(unit: ScrewUnit) -> Wheel:
    """The unit's envelope as a smooth rigid cylinder (radius R0, width b, no grousers).

    The conventional reading treats the unit "as though the shape of the screw
    unit were a circular cylinder" (dissertation 3.5.1): its normal stress is
    the wheel's Wong-Reece stress (:func:`dynamics.stress.normal_stress`) on
    this cylinder, Bekker's width b being the unit's length.
    """
    return Wheel(radius=unit.flight_radius, width=unit.length, grouser_height=0.0, grouser_tip_ratio=0.0,
                 grouser_fill=0.0, name=f"{unit.name} envelope")


def max_sinkage(unit: ScrewUnit) -> float:
    """Largest running sinkage [m]: the cylinder's front cap (radius r0) is buried at h = R0 + r0."""
    return MAX_SINKAGE_FRACTION * (unit.flight_radius + unit.cylinder_radius)


def running_sinkage(soil: Soil, unit: ScrewUnit, static_sinkage, slip, ops: Ops):
    """h = h0 + c4 s [m] (eq. 3.29; c4 = soil.slip_sinkage), s >= 0, capped below :func:`max_sinkage`."""
    h = static_sinkage + soil.slip_sinkage * slip
    return ops.min(h, max_sinkage(unit), DEPTH_WIDTH)


def shearing_factor(unit: ScrewUnit) -> float:
    """f_s = p / r0 - pi (R0 + r0)(tan eta + cot eta) / (2 r0) [-] (eq. 3.30); >= 0 exactly for eta >= 45 deg."""
    eta, r0, R0 = unit.slope_angle, unit.cylinder_radius, unit.flight_radius
    return unit.pitch / r0 - math.pi * (R0 + r0) * (math.tan(eta) + 1 / math.tan(eta)) / (2 * r0)


def shearing_distance(unit: ScrewUnit) -> float:
    """d_s [m], the effective soil-shearing distance (eq. 3.31).

    pi (R0 + r0) tan(eta) / (2 sin eta) if f_s >= 0 (eta >= 45 deg: the shear
    runs across the flights), else pi (R0 + r0) tan(eta) / (2 cos eta)
    (confined between two flights). Continuous at 45 deg. A branch on a
    parameter, so the same in both variants.
    """
    eta, r0, R0 = unit.slope_angle, unit.cylinder_radius, unit.flight_radius
    across = math.sin(eta) if shearing_factor(unit) >= 0 else math.cos(eta)
    return math.pi * (R0 + r0) * math.tan(eta) / (2 * across)


def ellipse_semi_axis(unit: ScrewUnit) -> float:
    """R0 sec(gamma_E) = R0 / sin(eta) [m], the envelope's horizontal semi-axis in the shear plane."""
    return unit.flight_radius / math.sin(unit.slope_angle)


def ellipse_radius(unit: ScrewUnit, theta):
    """R_E(theta_s) = R0 sqrt(cos^2 theta + sin^2 theta sec^2 gamma_E) [m] (eq. 3.23), gamma_E = 90 deg - eta."""
    a = ellipse_semi_axis(unit)
    return ca.sqrt((unit.flight_radius * ca.cos(theta)) ** 2 + (a * ca.sin(theta)) ** 2)


def profile_angle(unit: ScrewUnit, theta):
    """xi(theta_s) [rad]: the elliptic profile's tangent to the horizontal, tan xi = sin(eta) tan(theta_s).

    The angle at which tau and sigma act on the elliptic surface (eq. 3.35);
    xi = theta_s for eta = 90 deg (a circle: the wheel).
    """
    return ca.atan2(math.sin(unit.slope_angle) * ca.sin(theta), ca.cos(theta))


def unit_contact(soil: Soil, unit: ScrewUnit, sinkage, slip, ops: Ops) -> Contact:
    """Entry, rear and peak angles at the running sinkage h [m] and slip s [-].

    theta_sf = acos(1 - h / R0) (the envelope's entry angle), theta'_sr =
    -c3 theta_sf (Table 3.4, c3 the "angle coefficient of theta'_sr"),
    theta_m = (c1 + c2 s) theta_sf (Table 3.4's c1, c2). Returned as a
    :class:`dynamics.contact.Contact` of the envelope, so the wheel's stress
    functions apply unchanged.
    """
    theta_f = entry_angle(envelope(unit), sinkage)
    return Contact(
        sinkage=sinkage,
        theta_1=theta_f,
        theta_2=-unit.rear_angle_ratio * theta_f,
        theta_m=peak_angle(soil, theta_f, slip, ops),
        spin_ratio=1.0,
        slip_angle=0.0,
        shear_radius=unit.flight_radius,
        exponent=sinkage_exponent(soil, slip, 0.0, ops),
    )


def bulldozing_depth(unit: ScrewUnit, sinkage, ops: Ops):
    """h_B = h - (R0 - r0) [m] (eq. 3.32): the depth of the cylinder's hemispherical front.

    Floored at :data:`MIN_BULLDOZING_DEPTH` (the front above the surface): eq.
    (3.32) has sqrt(h_B), whose infinite slope at 0 times the zero slope of the
    floor would make the derivative NaN.
    """
    return ops.max(sinkage - (unit.flight_radius - unit.cylinder_radius), MIN_BULLDOZING_DEPTH, DEPTH_WIDTH)
