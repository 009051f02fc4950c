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

from .contact import Contact, abs_sin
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
    return wheel.width * bulldozing_per_width(soil, wheel.radius, sinkage)


def bulldozing_per_width(soil: Soil, radius: float, depth):
    """B(h_B) [N/m] >= 0 of eq. (3.32) for a round face of radius ``radius`` [m] at bulldozing depth h_B [m].

    The soil wedge ahead of a wheel rim, or of the hemispherical front of a
    screw unit (:mod:`dynamics.screw.bulldozing`); h_B in (0, 2 radius).
    """
    xc, phi = rupture_angle(soil), soil.friction_angle
    cot_xc, tan_xp, cot_xp = 1 / ca.tan(xc), ca.tan(xc + phi), 1 / ca.tan(xc + phi)
    sin_a = ca.sqrt(depth / (2 * radius))
    cos_a = ca.sqrt(1 - depth / (2 * radius))
    weight_term = 0.5 * soil.weight_density * depth**2 * (
        (cot_xc * cos_a + sin_a) / (cot_xp * cos_a + sin_a)
    )
    cohesion_term = soil.cohesion * depth * (tan_xp + cot_xc) * cos_a / (cos_a + sin_a * tan_xp)
    return weight_term + cohesion_term


def side_wall_coefficients(soil: Soil) -> tuple[float, float]:
    """Hegedus' D1 = cot X_c + tan(X_c + phi), D2 = cot X_c + cot^2 X_c / cot phi [-]."""
    xc, phi = rupture_angle(soil), soil.friction_angle
    cot_xc = 1 / ca.tan(xc)
    return cot_xc + ca.tan(xc + phi), cot_xc + cot_xc**2 * ca.tan(phi)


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


def bulldozing_along_travel(frontal, side_face, slip_angle, ops):
    """(against the heading, along the axle) [N] of the bulldozing resultant R_t against the travel.

    Each face pushes its wedge in proportion to its advance into the soil
    (the dissertation's decomposition of bulldozing along the motion, eq.
    3.33): R_t = B cos(beta) + S |sin beta|, B the frontal term (eq. 3.32), S
    the side face (:func:`slip_angle_side_face`). R_t acts against the
    direction of travel: R_t cos(beta) against the heading, R_t sin(beta)
    along the axle (positive to the wheel's right for beta > 0, odd in beta).
    |sin beta| is x^2 / sqrt(x^2 + w^2) in the smooth variant (0 with zero
    slope at beta = 0, w = SLIP_ANGLE_WIDTH / sharpness).
    """
    sb, cb = ca.sin(slip_angle), ca.cos(slip_angle)
    total = frontal * cb + side_face * abs_sin(slip_angle, ops)
    return total * cb, total * sb


def _cos_power_integral(k: int, theta):
    """Antiderivative of cos^k(theta), k = 0..4 (exact)."""
    s, t = ca.sin(theta), theta
    return {
        0: t,
        1: s,
        2: t / 2 + ca.sin(2 * t) / 4,
        3: s - s**3 / 3,
        4: 3 * t / 8 + ca.sin(2 * t) / 4 + ca.sin(4 * t) / 32,
    }[k]


def side_face_integral(soil: Soil, wheel: Wheel, c: Contact, lo, hi):
    """int_lo^hi R_b(h(theta)) r cos(theta) dtheta [N]: passive side-face resistance by vertical slices.

    A vertical slice of the wheel's side face at x = r sin(theta) reaches the
    rim at depth h = r (cos theta - cos theta_1) below the surface and carries
    R_b(h) dx (Hegedus' force per unit length of a wall of depth h, as in
    :func:`side_wall_bulldozing`), dx = r cos(theta) dtheta. Integrated along
    the rim through its lowest point this is the whole submerged face, also for
    a sinkage beyond the axle (theta > 90 deg: dx < 0 removes the part of each
    slice above the upper rim). Ishigami's form uses the arm r - h cos(theta)
    instead, which agrees for shallow contact but turns negative beyond the axle.
    Exact: a polynomial of degree 3 in u = cos(theta), integrated term by term.
    """
    d1, d2 = side_wall_coefficients(soil)
    r, cc = wheel.radius, ca.cos(c.theta_1)
    a, q = d1 * soil.cohesion, 0.5 * d1 * d2 * soil.weight_density
    h = [-r * cc, r]  # coefficients of h in powers of u
    rb = _poly_add(_poly_scale(h, a), _poly_scale(_poly_mul(h, h), q))  # R_b(u)
    poly = _poly_mul(rb, [0, r])  # R_b(u) r u
    return sum(coef * (_cos_power_integral(k, hi) - _cos_power_integral(k, lo)) for k, coef in enumerate(poly))


def _poly_mul(p, q):
    out = [0] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] = out[i + j] + a * b
    return out


def _poly_add(p, q):
    n = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(n)]


def _poly_scale(p, k):
    return [k * a for a in p]


def slip_angle_side_face(soil: Soil, wheel: Wheel, c: Contact):
    """Side-face bulldozing magnitude [N] with ``soil.sideways_contact`` (docs/wheel.md).

    The front of the face, [theta_2, theta_1], always meets the soil (as in
    Ishigami's term); its rear, [-theta_1, theta_2], meets fresh soil as the
    travel turns sideways, weighted sin^2(beta) (0 in the wheel's own rut at
    beta = 0, the whole face at 90 deg).
    """
    front = side_face_integral(soil, wheel, c, c.theta_2, c.theta_1)
    rear = side_face_integral(soil, wheel, c, -c.theta_1, c.theta_2)
    return front + ca.sin(c.slip_angle) ** 2 * rear
