"""From stress distributions to the forces on one wheel (shared by both wheel models).

A wheel model only has to supply the *angular moments* of the stress
distributions over the contact [theta_2, theta_1] (:class:`Moments`): the
reference model by quadrature, the closed form by exact integration of
quadratic fits. :func:`assemble` turns them into the wheel's outputs, so the
force equations exist once:

    Fz = b int (r sigma cos(theta) + R tau_x sin(theta)) dtheta
    Fx = b int (R tau_x cos(theta) - r sigma sin(theta)) dtheta     (drawbar pull)
    Fy = R b int tau_y dtheta + sign(beta) int R_b (r - h cos(theta)) dtheta
    T  = R^2 b int tau_x dtheta

(Wong & Reece 1967; Ishigami et al. 2007 for Fy; docs/references.md "Forces on one
wheel"), with r the rim radius, R = r + h_g the shear radius (see
:mod:`dynamics.stress`). Sign conventions:

* Fx > 0 forward along the heading; frontal bulldozing is NOT included (it is
  the separate output ``bulldozing`` >= 0, acting against the heading).
* Fy is the soil's force along the axle, positive to the wheel's right. With
  beta > 0 (wheel turned right of travel) the wheel slides left relative to
  its heading, j_y > 0, so Fy > 0; Fy(-beta) = -Fy(beta). The side-wall term
  resists the lateral slip: it carries sign(beta) (tanh in the smooth
  variant), so Fy = 0 at beta = 0.
* Fz > 0 up (the load the soil carries), T > 0 driving.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from .bulldozing import bulldozing_along_travel, frontal_bulldozing, side_wall_bulldozing, slip_angle_side_face
from .branching import Ops
from .contact import Contact
from .params import Soil, Wheel
from .stress import normal_stress, shear_stresses

#: Blend width of sign(beta) on the side-wall term [rad].
SLIP_ANGLE_WIDTH = 0.02

#: Output names, in order (the public tuple of :mod:`dynamics.wheel`).
WHEEL_OUTPUTS = ("sinkage", "entry_angle", "exit_angle", "Fx", "Fy", "Fz", "torque", "bulldozing")


class Profile(NamedTuple):
    """Stress-like quantities at one angle: sigma, tau_x, tau_y [Pa], side wall [N/rad]."""

    sigma: object
    tau_x: object
    tau_y: object
    side_wall: object


class Moments(NamedTuple):
    """Integrals over the contact [theta_2, theta_1] (units: Pa rad, side wall N)."""

    sigma_cos: object
    sigma_sin: object
    tau_x_cos: object
    tau_x_sin: object
    tau_x: object
    tau_y: object
    side_wall: object

    def __add__(self, other: "Moments") -> "Moments":  # type: ignore[override]
        return Moments(*(a + b for a, b in zip(self, other)))


def profile(soil: Soil, wheel: Wheel, c: Contact, theta, ops: Ops, *, rear: bool) -> Profile:
    """All integrands at angle theta in the rear ([theta_2, theta_m]) or front region."""
    sigma = normal_stress(soil, wheel, c, theta, ops, rear=rear)
    tau_x, tau_y = shear_stresses(soil, c, theta, sigma, ops)
    return Profile(sigma, tau_x, tau_y, side_wall_bulldozing(soil, wheel, c, theta))


def assemble(soil: Soil, wheel: Wheel, c: Contact, m: Moments, ops: Ops) -> dict:
    """The wheel outputs (keys :data:`WHEEL_OUTPUTS`) from the contact and the stress moments."""
    r, b, R = wheel.radius, wheel.width, c.shear_radius
    lateral_sign = ops.sign(c.slip_angle, SLIP_ANGLE_WIDTH)
    frontal = frontal_bulldozing(soil, wheel, c.sinkage)
    lateral = lateral_sign * m.side_wall
    if soil.sideways_contact:
        # the bulldozed soil resists the travel, not the heading (docs/wheel.md, "Sideways contact")
        frontal, lateral = bulldozing_along_travel(frontal, slip_angle_side_face(soil, wheel, c), c.slip_angle, ops)
    return {
        "sinkage": c.sinkage,
        "entry_angle": c.theta_1,
        "exit_angle": c.theta_2,
        "Fx": b * (R * m.tau_x_cos - r * m.sigma_sin),
        "Fy": R * b * m.tau_y + lateral,
        "Fz": b * (r * m.sigma_cos + R * m.tau_x_sin),
        "torque": R * R * b * m.tau_x,
        "bulldozing": frontal,
    }


def moments_from_samples(theta, weights, p: Profile) -> Moments:
    """Moments of a quadrature rule: sum_i w_i f(theta_i) (1, cos, sin) for lists of samples."""
    cos, sin = ca.cos(theta), ca.sin(theta)
    dot = lambda f, g: ca.dot(weights * f, g)  # noqa: E731
    one = ca.DM.ones(theta.shape)
    return Moments(
        dot(p.sigma, cos), dot(p.sigma, sin), dot(p.tau_x, cos), dot(p.tau_x, sin),
        dot(p.tau_x, one), dot(p.tau_y, one), dot(p.side_wall, one),
    )
