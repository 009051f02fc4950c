"""Closed-form wheel model: quadratic stress fits integrated exactly (Jia, Smith & Peng 2013).

After Jia, Smith & Peng, "Fast analytical models of wheeled locomotion in
deformable terrain for mobile robots", Robotica 31(1), 2013 (the seed paper's
ref. [20], Sec. II-A): every stress distribution of :mod:`dynamics.stress`
(sigma, tau_x, tau_y and the side-wall term) is replaced on the rear region
[theta_2, theta_m] and on the front region [theta_m, theta_1] by the
quadratic through its values at both ends and the midpoint, and the products
with 1, cos(theta), sin(theta) are integrated exactly (notes, "For quadratic
stress ... the antiderivatives are exact"). At theta_1 every distribution is
zero (sigma = 0 at the entry, j = 0, h = 0), and so is sigma at theta_2 when
theta_2 < 0; those samples are set to 0 rather than evaluated.

Sinkage from load is non-iterative: Bekker's estimate followed by
CLOSED_FORM_NEWTON_STEPS unrolled Newton steps on the closed-form Fz
(:mod:`dynamics.sinkage`), one closed-form expression of (W, s, beta), C2 in
the smooth variant.
"""

from __future__ import annotations

import functools

import casadi as ca

from .branching import Ops
from .contact import contact
from .params import Soil, Wheel
from .sinkage import bekker_sinkage, newton_sinkage
from .wheel_forces import Moments, Profile, assemble, profile

CLOSED_FORM_NEWTON_STEPS = 3


def quadratic_moments(lo, hi, f_lo, f_mid, f_hi):
    """Exact (int p, int p cos, int p sin) over [lo, hi] for the quadratic p through 3 samples.

    Written about the midpoint m with half-width h, p = f_mid + B t + C t^2,
    t = theta - m, so the odd parts vanish on [-h, h]:
    int p dt = 2 h f_mid + 2/3 C h^3,
    int p cos t dt = 2 f_mid sin h + 2 C (h^2 sin h + 2 h cos h - 2 sin h),
    int p sin t dt = 2 B (sin h - h cos h),
    and cos(theta) = cos m cos t - sin m sin t, sin(theta) = sin m cos t + cos m sin t.
    """
    m, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    B = (f_hi - f_lo) / (2 * h)
    C = (f_lo - 2 * f_mid + f_hi) / (2 * h * h)
    sh, ch = ca.sin(h), ca.cos(h)
    i_one = 2 * h * f_mid + (2.0 / 3.0) * C * h**3
    i_cos = 2 * f_mid * sh + 2 * C * (h * h * sh + 2 * h * ch - 2 * sh)
    i_sin = 2 * B * (sh - h * ch)
    cm, sm = ca.cos(m), ca.sin(m)
    return i_one, cm * i_cos - sm * i_sin, sm * i_cos + cm * i_sin


def fitted_moments(lo, hi, a: Profile, mid: Profile, b: Profile) -> Moments:
    """Moments of the quadratic fits of every distribution on [lo, hi]."""
    s_one, s_cos, s_sin = quadratic_moments(lo, hi, a.sigma, mid.sigma, b.sigma)
    x_one, x_cos, x_sin = quadratic_moments(lo, hi, a.tau_x, mid.tau_x, b.tau_x)
    y_one, _, _ = quadratic_moments(lo, hi, a.tau_y, mid.tau_y, b.tau_y)
    w_one, _, _ = quadratic_moments(lo, hi, a.side_wall, mid.side_wall, b.side_wall)
    return Moments(s_cos, s_sin, x_cos, x_sin, x_one, y_one, w_one)


def closed_form_state(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, ops: Ops) -> dict:
    """Wheel outputs at a given sinkage [m], slip ratio [-], slip angle [rad], in closed form."""
    c = contact(soil, wheel, sinkage, slip_ratio, slip_angle, ops)
    t1, t2, tm = c.theta_1, c.theta_2, c.theta_m
    exit_sigma = None if soil.rebound_ratio == 0 else 0.0  # theta_e(theta_2) = theta_1
    at_exit = profile(soil, wheel, c, t2, ops, rear=True, sigma=exit_sigma)
    at_peak = profile(soil, wheel, c, tm, ops, rear=False)
    rear_mid = profile(soil, wheel, c, 0.5 * (t2 + tm), ops, rear=True)
    front_mid = profile(soil, wheel, c, 0.5 * (tm + t1), ops, rear=False)
    at_entry = Profile(0.0, 0.0, 0.0, 0.0)
    m = fitted_moments(t2, tm, at_exit, rear_mid, at_peak) + fitted_moments(tm, t1, at_peak, front_mid, at_entry)
    return assemble(soil, wheel, c, m, ops)


@functools.lru_cache(maxsize=None)
def closed_form_fz(soil: Soil, wheel: Wheel, ops: Ops) -> ca.Function:
    """(sinkage, slip_ratio, slip_angle) -> (Fz, dFz/dsinkage) of the closed form."""
    z, s, b = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    fz = closed_form_state(soil, wheel, z, s, b, ops)["Fz"]
    return ca.Function("closed_form_fz", [z, s, b], [fz, ca.jacobian(fz, z)])


def closed_form_sinkage(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, ops: Ops):
    """Sinkage [m] with closed-form Fz = load [N]: Bekker's estimate + unrolled Newton steps."""
    return newton_sinkage(closed_form_fz(soil, wheel, ops), wheel, load, slip_ratio, slip_angle,
                          bekker_sinkage(soil, wheel, load), CLOSED_FORM_NEWTON_STEPS, ops)
