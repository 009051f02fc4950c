"""Cylindrical cavity expansion in a Mohr-Coulomb elasto-plastic soil (Nagaoka 2011, 5.5.2, eqs. 5.27-5.44).

A cavity of radius r_p at depth z is expanded to R_p (here by the cone of a
screw drill). Around it a plastic zone reaches R_e; beyond, the soil is
elastic and tends to the at-rest pressure K0 gamma z. With
sigma* = sigma + C cot(phi) and k = 2 sin(phi) / (1 + sin(phi)):

* elastic zone (eq. 5.30): sigma_r = K0 gamma z + (K0 gamma z + C cot phi) sin(phi) (R_e / r)^2;
* plastic zone (eqs. 5.28, 5.32): sigma*_r(r) = sigma*_r(R_p) (R_p / r)^k;
* at the cavity wall (eq. 5.43): sigma*_r(R_p) = (K0 gamma z + C cot phi)(1 + sin phi) x^(k / 2),
  x = (R_e / R_p)^2 = (1 + Delta - xi^2) / (1 + Delta - (C3 - 1)^2) (eq. 5.41),
  xi = r_p / R_p, C3 = (1 + nu)(K0 gamma z + C cot phi) sin(phi) / E (eq. 5.38).

A plastic zone exists while xi < |C3 - 1| (eq. 5.42). Beyond it (a cavity
expanded less than the soil's elastic limit, e.g. a cylinder, xi = 1) the
seed's equations have no answer; the expansion is then elastic,
sigma_r(r) = K0 gamma z + 2 G (1 - xi)(R_p / r)^2, 2 G = E / (1 + nu), which
meets the plastic solution at xi = 1 - C3 (both give K0 gamma z + (K0 gamma z
+ C cot phi) sin(phi) at the wall): the stress is continuous in xi.
"""

from __future__ import annotations

import math

import casadi as ca

from ..branching import Ops
from .params import CavitySoil

#: Blend width of the switches plastic / elastic (in xi) and plastic zone / elastic zone (in r / R_e) [-].
SWITCH_WIDTH = 1e-3


def at_rest_pressure(soil: CavitySoil, depth):
    """K0 gamma z [Pa], the lateral pressure far from the cavity (the boundary condition at r = infinity)."""
    return soil.at_rest_ratio * soil.weight_density * depth


def _cohesion_shift(soil: CavitySoil) -> float:
    """C cot(phi) [Pa]."""
    return soil.cohesion / math.tan(soil.friction_angle)


def _exponent(soil: CavitySoil) -> float:
    """k = 2 sin(phi) / (1 + sin(phi)) [-]."""
    s = math.sin(soil.friction_angle)
    return 2 * s / (1 + s)


def elastic_strain(soil: CavitySoil, depth):
    """C3 = (1 + nu)(K0 gamma z + C cot phi) sin(phi) / E [-] (eq. 5.38): dU_e = C3 R_e."""
    return ((1 + soil.poisson_ratio) * (at_rest_pressure(soil, depth) + _cohesion_shift(soil))
            * math.sin(soil.friction_angle) / soil.youngs_modulus)


def plastic_radius_ratio(soil: CavitySoil, depth, xi):
    """(R_e / R_p)^2 [-] (eq. 5.41), xi = r_p / R_p; > 1 where a plastic zone exists (eq. 5.42)."""
    c3 = elastic_strain(soil, depth)
    delta = soil.plastic_volume_change
    return (1 + delta - xi * xi) / (1 + delta - (c3 - 1) ** 2)


def plastic_margin(soil: CavitySoil, depth, xi):
    """|C3 - 1| - xi [-]: >= 0 where the expansion leaves a plastic zone (eq. 5.42)."""
    return ca.fabs(elastic_strain(soil, depth) - 1) - xi


def radial_stress(soil: CavitySoil, depth, xi, wall_radius, r, ops: Ops):
    """sigma_r [Pa] at radius r >= R_p around a cavity expanded from xi R_p to R_p = ``wall_radius`` at depth z.

    With a plastic zone (eq. 5.42): eq. (5.43) at the wall, the plastic decay
    (eq. 5.44) out to R_e, the elastic field (eq. 5.30) beyond; otherwise the
    elastic expansion of the module docstring.
    """
    p0 = at_rest_pressure(soil, depth)
    shift, k = _cohesion_shift(soil), _exponent(soil)
    sin_phi = math.sin(soil.friction_angle)
    x = plastic_radius_ratio(soil, depth, xi)
    wall = (p0 + shift) * (1 + sin_phi) * x ** (k / 2)  # sigma* at R_p, eq. 5.43
    boundary_radius = wall_radius * ca.sqrt(ops.max(x, 1.0, SWITCH_WIDTH))
    plastic_zone = wall * (wall_radius / r) ** k - shift  # eq. 5.44
    elastic_zone = p0 + (p0 + shift) * sin_phi * (boundary_radius / r) ** 2  # eq. 5.30
    plastic = ops.where(boundary_radius / r - 1, plastic_zone, elastic_zone, SWITCH_WIDTH)
    elastic = p0 + soil.youngs_modulus / (1 + soil.poisson_ratio) * (1 - xi) * (wall_radius / r) ** 2
    return ops.where(plastic_margin(soil, depth, xi), plastic, elastic, SWITCH_WIDTH)


def wall_stress(soil: CavitySoil, depth, xi, ops: Ops):
    """sigma_1 = sigma_r(R_p) [Pa] (eq. 5.43, or the elastic expansion without a plastic zone)."""
    return radial_stress(soil, depth, xi, 1.0, 1.0, ops)
