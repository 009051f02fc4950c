"""The synthetic soil-screw model of one screw unit (Nagaoka 2011, section 3.5).

The soil between two flights over an angle dtheta is a block that slides
along the flight (X_S) and stays on it (Y_S'' = 0). On it act, per radian
of the block's angle (eq. 3.42):

* F0 = mu N, friction on the flight's upper face (N the flight's normal force);
* F1 = mu sigma p r0, friction on the cylinder between the flights;
* F2 = mu K0 sigma (R0^2 - r0^2) / 2, friction on the lower face of the next flight;
* F3 = tau p R0, the outside soil's shear on the block's outer face,
  at the angle alpha3 of the block's motion against it (eq. 3.43);

with alpha0 = alpha1 = alpha2 = eta. The two balances give (eqs. 3.44, 3.45,
F0 = mu N substituted)

    D = (F1 + F2 + F3 (cos(alpha3 - eta) + mu sin(alpha3 - eta))) / (cos eta - mu sin eta),
    N = D sin(eta) + F3 sin(alpha3 - eta).

Over the n_t = b / p turns in contact the unit's axial force is
n_t int (N cos eta - (F0 + F1 + F2) sin eta) dtheta (eq. 3.47): algebraically
n_t int F3 sin(alpha3) dtheta, the axial part of the outside soil's shear on
the blocks (the friction cancels: tests/test_screw_unit.py checks it). The
lateral force (eq. 3.48) and the torque (eqs. 3.49-3.52) follow from the same
forces. The block's displacement against the outside soil is eq. (3.28) on
the velocity of eq. (3.46), c5 (s p / 2 pi, R0 cos theta + tan(alpha) (1 - s)
p / 2 pi, R0 sin theta). Readings of the garbled equations: docs/screw.md.
"""

from __future__ import annotations

import math

import casadi as ca

from ..branching import Ops
from ..contact import Contact
from ..errors import check_range
from ..params import DEG, Soil
from ..stress import mobilised_fraction, normal_stress
from .geometry import envelope
from .params import ScrewUnit
from . import quadrature
from .quadrature import integrate

#: Blend width of the smooth norms of the block's velocity [m/rad].
LENGTH_WIDTH = 1e-4


def check_not_self_locking(unit: ScrewUnit) -> None:
    """The block slides along the flight only if cos(eta) > mu sin(eta), i.e. eta < atan(1 / mu)."""
    if unit.wall_friction > 0:
        top = math.atan(1 / unit.wall_friction)
        check_range("unit.slope_angle", unit.slope_angle, 0, top, hi_open=True, unit="deg", scale=1 / DEG,
                    bounds="the synthetic model's soil jams on a flight steeper than atan(1 / unit.wall_friction)")


def block_velocity(unit: ScrewUnit, theta, slip, slip_angle, handedness: int):
    """(L_vjx, L_vjy, L_vjz) [m/rad]: the block's velocity against the outside soil per radian (eq. 3.46).

    Axially s p / (2 pi) (the flights push the soil back by what the unit
    slips); around the axis the envelope's R0 (cos theta, sin theta) plus the
    unit's sideways speed (1 - s) p tan(alpha) / (2 pi), taken along the
    local lateral axis h y; all times c5.
    """
    lead = unit.pitch / (2 * math.pi)
    c5, R0 = unit.transport_factor, unit.flight_radius
    return (c5 * slip * lead,
            c5 * (R0 * ca.cos(theta) + handedness * ca.tan(slip_angle) * (1 - slip) * lead),
            c5 * R0 * ca.sin(theta))


def block_displacement(unit: ScrewUnit, c: Contact, theta, slip, slip_angle, handedness: int, ops: Ops):
    """j(theta) [m]: the path length of eq. (3.46)'s velocity from the entry angle to theta (eq. 3.28)."""
    def speed(t):
        return ops.norm(block_velocity(unit, t, slip, slip_angle, handedness), LENGTH_WIDTH)
    return integrate(speed, theta, c.theta_1, quadrature.CONTACT_NODES)


def block_forces(soil: Soil, unit: ScrewUnit, c: Contact, theta, slip, slip_angle, handedness: int, ops: Ops, *,
                 rear: bool) -> dict:
    """sigma [Pa] and N, D, F0..F3 [N/rad] and alpha3 [rad] on the block at theta."""
    mu, eta = unit.wall_friction, unit.slope_angle
    r0, R0, p = unit.cylinder_radius, unit.flight_radius, unit.pitch
    sigma = normal_stress(soil, envelope(unit), c, theta, ops, rear=rear)
    j = block_displacement(unit, c, theta, slip, slip_angle, handedness, ops)
    tau = (soil.cohesion + sigma * ca.tan(soil.friction_angle)) * mobilised_fraction(j, soil.shear_modulus_x, ops)
    vx, vy, vz = block_velocity(unit, theta, slip, slip_angle, handedness)
    alpha3 = ca.atan2(vx, ops.norm([vy, vz], LENGTH_WIDTH))  # eq. 3.43; vx >= 0 for s >= 0
    f1 = mu * sigma * p * r0
    f2 = mu * unit.lateral_pressure_ratio * sigma * 0.5 * (R0 * R0 - r0 * r0)
    f3 = tau * p * R0
    d = (f1 + f2 + f3 * (ca.cos(alpha3 - eta) + mu * ca.sin(alpha3 - eta))) / (math.cos(eta) - mu * math.sin(eta))
    n = d * math.sin(eta) + f3 * ca.sin(alpha3 - eta)
    return {"sigma": sigma, "tau": tau, "N": n, "D": d, "F0": mu * n, "F1": f1, "F2": f2, "F3": f3, "alpha3": alpha3}


def synthetic_forces(soil: Soil, unit: ScrewUnit, c: Contact, slip, slip_angle, handedness: int, ops: Ops) -> dict:
    """Traction of one unit without its frontal bulldozing: axial, lateral (to +y) [N], torque [N m].

    Per radian (eqs. 3.47-3.52, R = (R0 + r0) / 2):
    axial N cos(eta) - (F0 + F1 + F2) sin(eta); lateral along h y,
    ((F0 + F1 + F2) cos(eta) + N sin(eta)) cos(theta) - sigma r0 p sin(theta)
    (the compaction resistance on the cylinder; the seed prints sin xi, see
    docs/screw.md); torque N R sin(eta) + (F0 + F2) R cos(eta) + F1 r0 cos(eta);
    all times the n_t = b / p turns in contact.
    """
    check_not_self_locking(unit)
    eta, r0, R = unit.slope_angle, unit.cylinder_radius, unit.mean_radius
    ce, se = math.cos(eta), math.sin(eta)
    turns = unit.length / unit.pitch

    def integrand(theta, rear):
        f = block_forces(soil, unit, c, theta, slip, slip_angle, handedness, ops, rear=rear)
        friction = f["F0"] + f["F1"] + f["F2"]
        axial = f["N"] * ce - friction * se
        lateral = (friction * ce + f["N"] * se) * ca.cos(theta) - f["sigma"] * r0 * unit.pitch * ca.sin(theta)
        torque = f["N"] * R * se + (f["F0"] + f["F2"]) * R * ce + f["F1"] * r0 * ce
        return ca.vertcat(axial, lateral, torque)

    total = quadrature.over_contact(integrand, c)
    return {"axial": turns * total[0], "lateral": handedness * turns * total[1], "torque": turns * total[2]}
