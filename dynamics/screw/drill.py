"""Torque and thrust of a conical screw drilling down into soil (Nagaoka 2011, 5.5, eqs. 5.9-5.26, 5.43-5.44).

The flight is a logarithmic helix on a cone with its apex down (:class:`~dynamics.screw.params.DrillScrew`):
at the angle theta along the flight from its top end, every radius and the
flight's height above the apex scale by e^(-a theta):
r_c(theta), r_s(theta), r_sc = (r_c + r_s) / 2 and l(theta) = L e^(-a theta).
The screw's apex is at depth h and it turns at f rev/s while it advances at
v_z.

The soil on the flight over dtheta is a block of height H (eqs. 5.19-5.20):
the whole column up to the surface on the top turn (H = h - l, theta < 2 pi),
below it at most the gap to the flight above, p(theta) = l (e^(2 pi a) - 1),
and at most what one revolution brings in, k_H v_z / f: H = min(p, k_H v_z / f).
On it act, per radian (eq. 5.15): F0 = mu N on the flight; F1 = mu sigma_1 H
r_c sec(alpha_c) on the cone; F2 = mu (sigma_2 / K0) dA(theta - 2 pi) under
the flight above (none on the top turn); F3 = (tan(phi) sigma_3 + C) H r_s
sec(alpha_s), the soil's shear at the flight edge (F2 times H / H_buried on
a turn that reaches out of the ground); its weight W = gamma H dA
(eq. 5.16), dA = (r_s^2 - r_c^2) / 2 the flight's area per radian. With
Y_S'' = 0 (eq. 5.18): N = D sin(eta) + W cos(eta) + F1 sin(alpha1 - eta) +
F3 sin(alpha3 - eta), D from the energy of lifting the soil (eq. 5.21, read
pointwise): D r_sc = W H tan(eta) / (2 pi).

The stresses come from the cavity the cone opens (:mod:`dynamics.screw.cavity`):
in one revolution the cone, advancing v_z / f, widens the hole at a depth by
q = (v_z / f) tan(alpha_c) (eq. 5.40), xi = r_c / (r_c + q) (eq. 5.39);
sigma_1 at the cone, sigma_2 at the upper flight's r_sc and sigma_3 at the
flight edge r_s (eq. 5.44), all at the block's mid-depth z = h - l - H / 2
(eq. 5.26), floored at the surface.

Torque (eqs. 5.22-5.25): M_T = int (N r_sc sin eta + F0 r_sc cos eta +
F1 r_c cos alpha1 + F2 e^(2 pi a) r_sc cos eta) dtheta. Thrust, the axial
resultant of the same forces on the screw, positive down (propulsive):
int (N cos eta - F0 sin eta - F1 sin alpha1 - F2 sin eta) dtheta (the seed's
text ends before it states one). Readings of the garbled equations: docs/screw.md.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from ..branching import EXACT, Ops
from ..errors import check_range
from .arrays import broadcast_inputs, map_outputs
from .cavity import plastic_radius_ratio, radial_stress, wall_stress
from .params import CavitySoil, DrillScrew
from .quadrature import integrate

#: Gauss-Legendre nodes per flight turn.
NODES_PER_TURN = 16
#: Blend width of the soil height's min and of the surface cut [m].
HEIGHT_WIDTH = 1e-4
#: Largest apex depth the model accepts [m].
MAX_DEPTH = 10.0

DRILL_OUTPUTS = ("depth", "torque", "thrust", "power", "top_wall_stress", "top_plastic_ratio")


def flight_scale(screw: DrillScrew, theta):
    """e^(-a theta) [-]: the logarithmic helix's scale at theta from the flight's top end."""
    return ca.exp(-screw.spiral_rate * theta)


def helix_angles(screw: DrillScrew, advance, theta):
    """(alpha1, alpha3) [rad] (eq. 5.17): the acting angles of F1 and F3.

    alpha1 = atan((L / r_c) a / sqrt(1 + a^2)), the helix's slope on the cone;
    alpha3 = atan((v_z / f) / (2 pi r_s(theta) cos alpha_s') + tan alpha_s'),
    alpha_s' = atan((L / r_s) a / sqrt(1 + a^2)) the helix's slope at the flight
    edge: the edge's path against the ground per revolution (the seed prints
    the top radius R0 where this uses the local r_s(theta); equal on the top turn).
    """
    a, L = screw.spiral_rate, screw.length
    alpha1 = math.atan(L / screw.cone_radius * a / math.sqrt(1 + a * a))
    edge = math.atan(L / screw.flight_radius * a / math.sqrt(1 + a * a))
    rs = screw.flight_radius * flight_scale(screw, theta)
    alpha3 = ca.atan(advance / (2 * math.pi * rs * math.cos(edge)) + math.tan(edge))
    return alpha1, alpha3


def soil_height(screw: DrillScrew, depth, advance, theta, top: bool, ops: Ops, expansion: float = 1.0):
    """(H, H_buried) [m]: the soil's height on the flight at theta (eqs. 5.19-5.20) and what it is once buried.

    Top turn: H = h - l (the column to the surface). Below: H_buried =
    min(p, k_H v_z / f) and H = min(h - l, H_buried), so a turn reaching out
    of the ground carries only the soil below the surface (0 above it).
    """
    above = ops.relu(depth - screw.length * flight_scale(screw, theta), HEIGHT_WIDTH)
    if top:
        return above, above
    gap = screw.length * flight_scale(screw, theta) * (math.exp(2 * math.pi * screw.spiral_rate) - 1)
    buried = ops.min(gap, expansion * advance, HEIGHT_WIDTH)
    return ops.min(above, buried, HEIGHT_WIDTH), buried


def element(soil: CavitySoil, screw: DrillScrew, depth, advance, theta, top: bool, ops: Ops,
            expansion: float = 1.0) -> dict:
    """Forces per radian on the block at theta [N/rad] and its integrands of torque [N m/rad] and thrust [N/rad]."""
    a, eta, mu = screw.spiral_rate, screw.slope_angle, soil.wall_friction
    scale = flight_scale(screw, theta)
    rc, rs = screw.cone_radius * scale, screw.flight_radius * scale
    rsc = 0.5 * (rc + rs)
    area = 0.5 * (rs * rs - rc * rc)
    H, buried = soil_height(screw, depth, advance, theta, top, ops, expansion)
    z = ops.relu(depth - screw.length * scale - 0.5 * H, HEIGHT_WIDTH)
    alpha1, alpha3 = helix_angles(screw, advance, theta)
    q = advance * math.tan(screw.cone_half_angle)
    xi = rc / (rc + q)
    sigma1 = wall_stress(soil, z, xi, ops)
    sigma3 = radial_stress(soil, z, xi, rc, rs, ops)
    weight = soil.weight_density * H * area
    f1 = mu * sigma1 * H * rc / math.cos(screw.cone_half_angle)
    f3 = (math.tan(soil.friction_angle) * sigma3 + soil.cohesion) * H * rs / math.cos(screw.flight_half_angle)
    if top:
        f2, up = 0.0, 0.0
    else:
        up = math.exp(2 * math.pi * a)  # the flight above is larger by e^(2 pi a)
        sigma2 = radial_stress(soil, z, xi, rc, rsc * up, ops)
        # under the flight above only where the block is in the ground: the fraction H / H_buried of it
        f2 = mu * sigma2 / soil.at_rest_ratio * area * up * up * H / buried
    d = weight * H * math.tan(eta) / (2 * math.pi * rsc)
    n = (d * math.sin(eta) + weight * math.cos(eta) + f1 * math.sin(alpha1 - eta)
         + f3 * ca.sin(alpha3 - eta))
    f0 = mu * n
    ce, se = math.cos(eta), math.sin(eta)
    torque = n * rsc * se + f0 * rsc * ce + f1 * rc * math.cos(alpha1) + f2 * up * rsc * ce
    thrust = n * ce - f0 * se - f1 * math.sin(alpha1) - f2 * se
    return {"N": n, "D": d, "W": weight, "F0": f0, "F1": f1, "F2": f2, "F3": f3, "H": H, "z": z, "xi": xi,
            "sigma1": sigma1, "torque": torque, "thrust": thrust}


def check_drill_state(screw: DrillScrew, *, depth=None, rotation_speed=None, penetration_speed=None,
                      expansion=1.0) -> None:
    """Validate a numeric state: depth (0, 10] m, rotation (0, 100] rev/s, penetration (0, 1] m/s, k_H [1, 100]."""
    def num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if num(depth):
        check_range("depth", depth, 0, MAX_DEPTH, lo_open=True, unit="m")
    if num(rotation_speed):
        check_range("rotation_speed", rotation_speed, 0, 100.0, lo_open=True, unit="rev/s")
    if num(penetration_speed):
        check_range("penetration_speed", penetration_speed, 0, 1.0, lo_open=True, unit="m/s")
    check_range("expansion", expansion, 1, 100)


def drill_state(soil: CavitySoil, screw: DrillScrew, depth, rotation_speed, penetration_speed, *, ops: Ops = EXACT,
                expansion: float = 1.0) -> dict:
    """Outputs (keys :data:`DRILL_OUTPUTS`) at apex depth h [m], f [rev/s], v_z [m/s].

    torque M_T [N m] and thrust [N] (positive: the soil pushes the screw
    down), power 2 pi f M_T [W]; top_wall_stress sigma_1 on the cone at the
    top of the flight [Pa] and top_plastic_ratio (R_e / R_p)^2 there [-]
    (> 1: a plastic zone). ``expansion``: k_H of eq. (5.20), 1 for a
    self-standing borehole drilled at constant speed.
    """
    check_drill_state(screw, depth=depth, rotation_speed=rotation_speed, penetration_speed=penetration_speed,
                      expansion=expansion)
    advance = penetration_speed / rotation_speed
    torque = thrust = 0.0
    for k in range(math.ceil(screw.turns)):
        lo, hi = 2 * math.pi * k, min(2 * math.pi * (k + 1), screw.end_angle)
        top = k == 0

        def f(t, top=top):
            e = element(soil, screw, depth, advance, t, top, ops, expansion)
            return ca.vertcat(e["torque"], e["thrust"])

        total = integrate(f, lo, hi, NODES_PER_TURN)
        torque, thrust = torque + total[0], thrust + total[1]
    top = element(soil, screw, depth, advance, 0.0, True, ops, expansion)
    return {"depth": depth, "torque": torque, "thrust": thrust, "power": 2 * math.pi * rotation_speed * torque,
            "top_wall_stress": top["sigma1"], "top_plastic_ratio": plastic_radius_ratio(soil, top["z"], top["xi"])}


@functools.lru_cache(maxsize=32)
def drill_function(soil: CavitySoil, screw: DrillScrew, *, ops: Ops = EXACT, expansion: float = 1.0) -> ca.Function:
    """casadi.Function (depth, rotation_speed, penetration_speed) -> DRILL_OUTPUTS."""
    h, f, v = ca.SX.sym("depth"), ca.SX.sym("rotation_speed"), ca.SX.sym("penetration_speed")
    out = drill_state(soil, screw, h, f, v, ops=ops, expansion=expansion)
    return ca.Function("screw_drill", [h, f, v], [out[k] for k in DRILL_OUTPUTS],
                       ["depth", "rotation_speed", "penetration_speed"], list(DRILL_OUTPUTS),
                       {"allow_duplicate_io_names": True})


def evaluate_drill(soil: CavitySoil, screw: DrillScrew, *, depth, rotation_speed, penetration_speed,
                   ops: Ops = EXACT, expansion: float = 1.0) -> dict:
    """The drill on numpy inputs broadcast together; dict of arrays, keys :data:`DRILL_OUTPUTS`."""
    shape, flat = broadcast_inputs((depth, rotation_speed, penetration_speed),
                                   ("depth", "rotation_speed", "penetration_speed"),
                                   lambda **state: check_drill_state(screw, **state, expansion=expansion))
    return map_outputs(drill_function(soil, screw, ops=ops, expansion=expansion), shape, flat, DRILL_OUTPUTS)
