"""The propulsive depth limit: Rankine skin friction on a cylinder pushed into soil (Nagaoka 2011, 5.3, eqs. 5.1-5.2).

Rankine's passive pressure at depth z (eq. 5.1) with no surface load and no
cohesion, as the seed assumes, is sigma_P = rho g z K_P; on a cylinder of
radius R_r whose lateral surface is in contact from depth h - H_r to its apex
depth h (clipped at the surface), with friction mu:

    F_r = 2 pi R_r mu K_P int rho g z dz
        = pi R_r mu K_P rho g h^2                 for 0 <= h <= H_r,
        = pi R_r mu K_P rho g (2 h H_r - H_r^2)   for h > H_r      (eq. 5.2).

A boring drill's rod reaches the surface (H_r = h); a subsurface explorer's
body is H_r long. F_r / g, the mass whose weight would push the cylinder in,
does not depend on g (Fig. 5.6).
"""

from __future__ import annotations

import math

from ..branching import EXACT, Ops
from ..errors import check_range
from .params import Borer

#: Blend width of the smooth switch at h = H_r [m].
DEPTH_WIDTH = 1e-3


def skin_friction(borer: Borer, depth, mu_kp: float, ops: Ops = EXACT):
    """F_r [N] (eq. 5.2) at apex depth h [m] for the product mu K_P [-] of friction and Rankine's coefficient.

    Written as pi R_r mu K_P rho g (h^2 - max(h - H_r, 0)^2): the two cases of
    eq. (5.2) in one expression (the boring drill: H_r = h, the first case).
    """
    check_range("mu_kp", mu_kp, 0, 10, lo_open=True)
    if isinstance(depth, (int, float)):
        check_range("depth", depth, 0, 100.0, unit="m")
    scale = math.pi * borer.radius * mu_kp * borer.density * borer.gravity
    if borer.length is None:
        return scale * depth * depth
    buried_above = ops.relu(depth - borer.length, DEPTH_WIDTH)
    return scale * (depth * depth - buried_above * buried_above)


def required_mass(borer: Borer, depth, mu_kp: float, ops: Ops = EXACT):
    """F_r / g [kg]: the mass whose weight balances the skin friction (the abscissa of Fig. 5.6)."""
    return skin_friction(borer, depth, mu_kp, ops) / borer.gravity


def depth_limit(borer: Borer, mass: float, mu_kp: float) -> float:
    """The apex depth [m] at which the skin friction equals the weight of ``mass`` [kg] (eq. 5.2 inverted, exact).

    h = sqrt(m / (pi R_r mu K_P rho)) while that is <= H_r, else
    (m / (pi R_r mu K_P rho) + H_r^2) / (2 H_r).
    """
    check_range("mass", mass, 0, 1e7, unit="kg")
    check_range("mu_kp", mu_kp, 0, 10, lo_open=True)
    area = mass / (math.pi * borer.radius * mu_kp * borer.density)  # h^2 (or 2 h H_r - H_r^2) [m^2]
    if borer.length is None or area <= borer.length ** 2:
        return math.sqrt(area)
    return (area + borer.length ** 2) / (2 * borer.length)
