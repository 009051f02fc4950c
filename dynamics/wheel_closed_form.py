"""Closed-form wheel model: quadratic stress fits integrated exactly (Jia, Smith & Peng 2013).

After Jia, Smith & Peng, "Fast analytical models of wheeled locomotion in
deformable terrain for mobile robots", Robotica 31(1), 2013 (the seed paper's
ref. [20], Sec. II-A): every distribution of :mod:`dynamics.stress` (sigma,
tau_x, tau_y and the side-wall term) is replaced on the rear region
[theta_2, theta_m] and on the front region [theta_m, theta_1] by a quadratic,
and its products with 1, cos(theta) and sin(theta) are integrated exactly
(the antiderivatives in docs/references.md, "For quadratic stress p = A + B theta +
C theta^2 ...").

Choice of fit (where Jia et al. tabulate fitted coefficients): each quadratic
interpolates the distribution at the three Gauss-Legendre points of its
region, m and m +/- h sqrt(3/5) (m midpoint, h half-width). Against
interpolation at both ends and the midpoint (Simpson-like, same cost but one
shared sample) this is 10-20 times more accurate on the test grid, because
the stresses are least polynomial at the region ends (sigma ~ (theta_1 -
theta)^n at the entry, the shear boundary layer of a braked wheel there),
which the Gauss points avoid; and nothing is evaluated at 0^n. Six stress
evaluations per state.

Sinkage from load is non-iterative: Bekker's estimate followed by
CLOSED_FORM_NEWTON_STEPS unrolled Newton steps on the closed-form Fz
(:mod:`dynamics.sinkage`): one closed-form expression of (W, s, beta), C2 in
the smooth variant.
"""

from __future__ import annotations

import math

import casadi as ca

from .branching import Ops
from .contact import Contact, contact, sinkage_exponent
from .params import Soil, Wheel
from .sinkage import bekker_sinkage, load_function, newton_sinkage
from .wheel_forces import Moments, Profile, assemble, profile

CLOSED_FORM_NEWTON_STEPS = 3

#: Offset of the outer fit points from the region midpoint, in half-widths (Gauss-Legendre, 3 points).
FIT_OFFSET = math.sqrt(3 / 5)


def quadratic_moments(lo, hi, f_minus, f_mid, f_plus):
    """Exact (int p, int p cos, int p sin) over [lo, hi] [value x rad] for the fitted quadratic.

    p interpolates f_minus, f_mid, f_plus at m - d, m, m + d, with m the
    midpoint, h the half-width and d = FIT_OFFSET h. Written about m,
    p = f_mid + B t + C t^2 with t = theta - m, so the odd parts vanish on [-h, h]:
    int p dt = 2 h f_mid + 2/3 C h^3,
    int p cos t dt = 2 f_mid sin h + 2 C (h^2 sin h + 2 h cos h - 2 sin h),
    int p sin t dt = 2 B (sin h - h cos h),
    and cos(theta) = cos m cos t - sin m sin t, sin(theta) = sin m cos t + cos m sin t.
    """
    m, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    d = FIT_OFFSET * h
    B = (f_plus - f_minus) / (2 * d)
    C = (f_minus - 2 * f_mid + f_plus) / (2 * d * d)
    sh, ch = ca.sin(h), ca.cos(h)
    i_one = 2 * h * f_mid + (2.0 / 3.0) * C * h**3
    i_cos = 2 * f_mid * sh + 2 * C * (h * h * sh + 2 * h * ch - 2 * sh)
    i_sin = 2 * B * (sh - h * ch)
    cm, sm = ca.cos(m), ca.sin(m)
    return i_one, cm * i_cos - sm * i_sin, sm * i_cos + cm * i_sin


def region_moments(soil: Soil, wheel: Wheel, c: Contact, lo, hi, ops: Ops, *, rear: bool) -> Moments:
    """Moments of the quadratic fits of every distribution on the region [lo, hi]."""
    m, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    p: list[Profile] = [profile(soil, wheel, c, m + k * FIT_OFFSET * h, ops, rear=rear) for k in (-1, 0, 1)]
    s_one, s_cos, s_sin = quadratic_moments(lo, hi, *(q.sigma for q in p))
    x_one, x_cos, x_sin = quadratic_moments(lo, hi, *(q.tau_x for q in p))
    y_one = quadratic_moments(lo, hi, *(q.tau_y for q in p))[0]
    w_one = quadratic_moments(lo, hi, *(q.side_wall for q in p))[0]
    return Moments(s_cos, s_sin, x_cos, x_sin, x_one, y_one, w_one)


def fit_pieces(soil: Soil) -> int:
    """Quadratic fits per region: 1 (Jia et al.), 2 for a soil with the issue-13 terms.

    A slip-dependent exponent and the sideways contact make contacts wide (the
    rear region reaches -theta_1 at 90 deg, the trials sink beyond the axle),
    where one quadratic per region misses the reference by a few per cent;
    two halves per region keep the agreement of tests/test_wheel_accuracy.py
    (docs/wheel.md) at twice the stress evaluations. The classical presets keep
    one piece (unchanged numbers). A branch on parameters, not on the state.
    """
    return 2 if (soil.sideways_contact or soil.exponent_varies) else 1


def _pieces_moments(soil, wheel, c, lo, hi, ops, *, rear: bool, pieces: int) -> Moments:
    edges = [lo + (hi - lo) * k / pieces for k in range(pieces + 1)]
    total = region_moments(soil, wheel, c, edges[0], edges[1], ops, rear=rear)
    for a, b in zip(edges[1:-1], edges[2:]):
        total = total + region_moments(soil, wheel, c, a, b, ops, rear=rear)
    return total


def closed_form_state(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, ops: Ops) -> dict:
    """Wheel outputs at a given sinkage [m], slip ratio [-], slip angle [rad], in closed form."""
    c = contact(soil, wheel, sinkage, slip_ratio, slip_angle, ops)
    k = fit_pieces(soil)
    m = _pieces_moments(soil, wheel, c, c.theta_2, c.theta_m, ops, rear=True, pieces=k) + _pieces_moments(
        soil, wheel, c, c.theta_m, c.theta_1, ops, rear=False, pieces=k
    )
    return assemble(soil, wheel, c, m, ops)


def closed_form_sinkage(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, ops: Ops):
    """Sinkage [m] with closed-form Fz = load [N]: Bekker's estimate + unrolled Newton steps."""
    start = bekker_sinkage(soil, wheel, load, sinkage_exponent(soil, slip_ratio, slip_angle, ops), slip_angle)
    return newton_sinkage(load_function(closed_form_state, soil, wheel, ops), wheel, load, slip_ratio, slip_angle,
                          start, CLOSED_FORM_NEWTON_STEPS, ops)
