"""Bulldozing resistance: frontal (dissertation eq. 3.32) and side wall (Hegedus).

Units: N, m, rad. All functions return CasADi expressions of the sinkage or
of the contact angle.

Frontal bulldozing, Nagaoka dissertation eq. (3.32)
---------------------------------------------------
Per unit width of the soil wedge pushed ahead of the wheel, with bulldozing
depth h_B, critical rupture angle X_c = pi/4 - phi/2 and the ideal bulldozing
angle a,

    B = 1/2 gamma h_B^2 (cot X_c + tan a) / (cot(X_c + phi) + tan a)
        + c h_B (tan(X_c + phi) + cot X_c) / (1 + tan a tan(X_c + phi)),

times the wheel width b. For a = 0 both terms are Rankine's passive earth
pressure (1/2 gamma h^2 K_p + 2 c h sqrt(K_p), K_p = tan^2(pi/4 + phi/2)).

Reading of the garbled text (choices, see docs/wheel.md):

* The seed prints the angle as "sec(sqrt(h_B / (2 r0)))"; the chord from the
  wheel's lowest point to the entry point makes a = asin(sqrt(h_B / (2 r)))
  = theta_1 / 2 with the horizontal, which is what is used.
* The seed prints the tan a terms with a minus sign (cot X_c - tan a, ...).
  Read that way both denominators vanish at a = X_c, i.e. at the sinkage
  h_B = r (1 - sin phi), inside the valid range (0, 2 r) for every preset
  (0.40 r to 0.53 r), and B changes sign beyond it. The face is therefore
  measured the other way (a rake leaning back from the vertical), which makes
  every denominator positive: B is finite and non-negative over the whole
  range (0, 2 r), and increasing in h_B up to at least 1.6 r for every
  preset (beyond, the cohesion term fades as a -> 90 deg).
* Bulldozing depth h_B = sinkage (the dissertation's h - (R0 - r0) is for its
  screw unit; a wheel's rim reaches h_B = z0 below the surface).

Each term is multiplied through by cos a so nothing is infinite as
h_B -> 2 r (a -> 90 deg).
"""

from __future__ import annotations

import math

import casadi as ca

from .contact import Contact
from .params import Soil, Wheel


def rupture_angle(soil: Soil) -> float:
    """Critical rupture angle X_c = pi/4 - phi/2 [rad] (Hegedus; dissertation eq. 3.32)."""
    return math.pi / 4 - soil.friction_angle / 2


def frontal_bulldozing(soil: Soil, wheel: Wheel, sinkage):
    """Frontal bulldozing resistance b B(h_B) [N] >= 0, acting against the heading (eq. 3.32).

    Parameters
    ----------
    sinkage : float or casadi expression
        Bulldozing depth h_B = z0 [m], in (0, 2 r).
    """
    xc, phi = rupture_angle(soil), soil.friction_angle
    cot_xc, tan_xp, cot_xp = 1 / math.tan(xc), math.tan(xc + phi), 1 / math.tan(xc + phi)
    sin_a = ca.sqrt(sinkage / (2 * wheel.radius))
    cos_a = ca.sqrt(1 - sinkage / (2 * wheel.radius))
    weight_term = 0.5 * soil.weight_density * sinkage**2 * (
        (cot_xc * cos_a + sin_a) / (cot_xp * cos_a + sin_a)
    )
    cohesion_term = soil.cohesion * sinkage * (tan_xp + cot_xc) * cos_a / (cos_a + sin_a * tan_xp)
    return wheel.width * (weight_term + cohesion_term)


def side_wall_coefficients(soil: Soil) -> tuple[float, float]:
    """Hegedus' D1 = cot X_c + tan(X_c + phi), D2 = cot X_c + cot^2 X_c / cot phi [-]."""
    xc, phi = rupture_angle(soil), soil.friction_angle
    cot_xc = 1 / math.tan(xc)
    return cot_xc + math.tan(xc + phi), cot_xc + cot_xc**2 * math.tan(phi)


def side_wall_bulldozing(soil: Soil, wheel: Wheel, c: Contact, theta):
    """R_b(theta) (r - h cos theta) [N/rad], the side-wall term of F_y (Ishigami et al. 2007).

    R_b = D1 (c h + D2 gamma h^2 / 2) [N/m] per unit length of the side wall
    (Hegedus), h(theta) = r (cos theta - cos theta_1) the soil depth at theta.
    Its integral over the contact is a magnitude; the sign follows the
    lateral slip (see :func:`dynamics.wheel_forces.assemble`).
    """
    d1, d2 = side_wall_coefficients(soil)
    r = wheel.radius
    h = r * (ca.cos(theta) - ca.cos(c.theta_1))
    rb = d1 * (soil.cohesion * h + 0.5 * d2 * soil.weight_density * h * h)
    return rb * (r - h * ca.cos(theta))
