"""The conventional terramechanics reading of one screw unit (Nagaoka 2011, section 3.4).

The unit is a cylinder of radius R0 (its envelope) whose flight shears the
soil along the flight normal n. In the shear plane (vertical, through n) the
envelope is the ellipse of eq. (3.23), and the unit acts on the soil as a
wheel with that elliptic rim would, rolling along n:

* normal stress sigma(theta_s): Wong-Reece on the envelope at its local depth
  R0 (cos theta_s - cos theta_sf) (:func:`dynamics.stress.normal_stress`, the
  "sigma(theta_s) of eq. 3.10");
* soil displacement j(theta_s), eqs. (3.24)-(3.28): the slip of the
  elliptic rim against the soil along the rim, from the entry angle to
  theta_s, j = s_E(theta_s, theta_sf) - q a (sin theta_sf - sin theta_s), with
  s_E the ellipse's arc length, a = R0 / sin(eta) its semi-axis along n and q
  the unit's speed along n over the speed the flight gives it without slip
  (:func:`travel_ratio`): Wong-Reece's j for a rim of that shape (for eta =
  90 deg, a circle, exactly the wheel's);
* shear stress tau = (c + sigma tan phi)(1 - exp(-j / K)) (Janosi-Hanamoto,
  :func:`dynamics.stress.mobilised_fraction`);
* the traction along n, eqs. (3.35)-(3.36):
  F = b_s sin(eta) int_theta'sr^theta_sf (tau cos xi - sigma sin xi) R_E dtheta_s,
  with xi the profile angle (:func:`dynamics.screw.geometry.profile_angle`)
  and b_s = (b / p) d_s the length sheared: the effective shearing distance
  d_s (eq. 3.31) in each of the b / p pitches in contact ("let the integral
  region be determined based on d_s", :func:`shearing_length`).

Readings of the garbled equations and their reasons: docs/screw.md.
"""

from __future__ import annotations

import math

import casadi as ca

from ..branching import Ops
from ..contact import Contact
from ..params import Soil
from ..stress import mobilised_fraction, normal_stress
from .geometry import ellipse_radius, ellipse_semi_axis, envelope, profile_angle, shearing_distance
from .params import ScrewUnit
from . import quadrature
from .quadrature import integrate


def travel_ratio(unit: ScrewUnit, slip, slip_angle, handedness: int):
    """q = (1 - s)(1 - h tan(alpha) tan(eta)) [-]: the speed along n over the flight's no-slip speed along n.

    The unit advances along its axis at v_x = (1 - s) p omega / (2 pi)
    (eq. 3.7's slip) and sideways at v_y = -v_x tan(alpha) (slip angle alpha >
    0: travel turned to the left, y to the right); the flight normal n =
    (cos eta, h sin eta), h = +1 or -1 the hand of the screw, so v . n = v_x
    (cos eta - h sin eta tan alpha), against p omega cos(eta) / (2 pi) without slip.
    """
    return (1 - slip) * (1 - handedness * ca.tan(slip_angle) * math.tan(unit.slope_angle))


def rim_speed(unit: ScrewUnit, theta):
    """|dP_E/dtheta| = sqrt(a^2 cos^2 theta + R0^2 sin^2 theta) [m/rad]: the elliptic rim's arc length per radian."""
    a = ellipse_semi_axis(unit)
    return ca.sqrt((a * ca.cos(theta)) ** 2 + (unit.flight_radius * ca.sin(theta)) ** 2)


def displacement(unit: ScrewUnit, c: Contact, theta, ratio):
    """j(theta_s) [m] (eq. 3.28 along the rim): arc length from theta_s to theta_sf - q a (sin theta_sf - sin theta_s).

    The rim point moves along the rim by its arc length while the unit
    carries it forward along n by q a (sin theta_sf - sin theta_s) (its
    horizontal arc, a cos(t) per radian, times q). Smooth in the state: no
    blend needed.
    """
    arc = integrate(lambda t: rim_speed(unit, t), theta, c.theta_1, quadrature.CONTACT_NODES)
    return arc - ratio * ellipse_semi_axis(unit) * (ca.sin(c.theta_1) - ca.sin(theta))


def shearing_length(unit: ScrewUnit) -> float:
    """b_s = (b / p) d_s [m]: the effective shearing distance (eq. 3.31) times the pitches in contact.

    b_s sin(eta) = b tan(eta) / 2 below 45 deg and b / 2 above.
    """
    return unit.length / unit.pitch * shearing_distance(unit)


def stresses(soil: Soil, unit: ScrewUnit, c: Contact, theta, ratio, ops: Ops, *, rear: bool):
    """(sigma, tau) [Pa] at theta_s."""
    sigma = normal_stress(soil, envelope(unit), c, theta, ops, rear=rear)
    j = displacement(unit, c, theta, ratio)
    tau = (soil.cohesion + sigma * ca.tan(soil.friction_angle)) * mobilised_fraction(j, soil.shear_modulus_x, ops)
    return sigma, tau


def conventional_forces(soil: Soil, unit: ScrewUnit, c: Contact, slip, slip_angle, handedness: int,
                        ops: Ops) -> dict:
    """Traction of one unit without its frontal bulldozing: axial, lateral (to +y) [N], torque [N m].

    Axial F cos(eta) and lateral h F sin(eta) (eqs. 3.34, 3.37), F the traction
    along n; torque about the axis: the moment of tau along the elliptic
    tangent, b_s sin(eta) R0 int tau (sin theta_s sin xi + sin(eta) cos theta_s
    cos xi) R_E dtheta_s (the normal stress on the round envelope is radial, so
    it has none); at eta = 90 deg (a circle) the wheel's R0 int tau b_s R0 dtheta.
    """
    ratio = travel_ratio(unit, slip, slip_angle, handedness)
    eta = unit.slope_angle
    se = math.sin(eta)

    def integrand(theta, rear):
        sigma, tau = stresses(soil, unit, c, theta, ratio, ops, rear=rear)
        xi = profile_angle(unit, theta)
        re = ellipse_radius(unit, theta)
        cx, sx = ca.cos(xi), ca.sin(xi)
        return ca.vertcat((tau * cx - sigma * sx) * re, tau * (ca.sin(theta) * sx + se * ca.cos(theta) * cx) * re)

    total = quadrature.over_contact(integrand, c)
    scale = shearing_length(unit) * se
    traction = scale * total[0]
    return {"axial": traction * math.cos(eta), "lateral": handedness * traction * se,
            "torque": scale * unit.flight_radius * total[1]}


__all__ = ["travel_ratio", "rim_speed", "displacement", "shearing_length", "stresses", "conventional_forces"]
