"""Soil-flow phases of the trench model (Pavlov & Johnson, ICRA 2019, Sec. II-B, eqs. 1-7, Fig. 4).

Two readings of the text share phases 1-2 (:func:`soil_separation`,
:func:`grouser_removal`, with a ``trench_model`` switch where they differ):
``"paper"`` (this module's phases 3-4, our own reading of the text, below) and
``"reference"`` (:mod:`dynamics.trench_reference`, the choices of the authors'
validated implementation, found from its output). ``"reference"`` is the default.

Each phase is a function of CasADi expressions written once against an
:class:`~dynamics.branching.Ops`, so the exact variant (the paper's branches)
and the smooth variant (C2 blends) are the same code. All functions take the
slip angle as ``a = |beta|`` [rad] (the wheel turned to the right of travel,
as the paper assumes); :mod:`dynamics.trench` mirrors the result for beta < 0.

Frame: y lateral [m], positive to the right of the direction of travel, 0 at
the centre of the wheel's footprint; z up [m], 0 = undisturbed surface.
``T = tan(phi)`` with ``phi`` the angle of repose (``soil.friction_angle``).

Readings of the ``"paper"`` model where the text is ambiguous (all conserve area exactly):

* Regimes: *low* beta < 10 deg, *high* tan(beta) > b / (2 sqrt(2 r h0 - h0^2))
  (the front and rear corners align), *intermediate* otherwise; the soil is split
  evenly for beta < 10 deg and beta > 80 deg (Sec. II-B-1).
* eq. 7 as printed: the deepest point sits ``(w - b cos beta) / 2`` from the
  right edge of the wheel's surface intersection, i.e. at y = b cos(beta) / 2,
  the right end of the wheel's deepest chord (the bottom line of the grousers).
  Below 10 deg the split is even and the trench symmetric, so there y = 0.
* Flat bottom (Fig. 4f): depth h0; its right end stays at the eq. 7 point
  and it grows to the left, inside the wheel's deepest chord; below 10 deg it
  is centred (symmetric). Written with a pin fraction ``lam`` (1: right end
  pinned, 1/2: centred), blended across 10 deg.
* Piles only shrink: "the soil is assumed to move along the steepest gradient,
  meaning only inward flow", so each final peak lies in [0, h_2] of its pile.
  Where eq. 7 would break that, the peak sits on the bound and eq. 7 is
  dropped; an exhausted pile (h_2 = 0, e.g. the grousers took all of A_R1)
  leaves soil on one side only (Sec. IV "piles of sand on both sides or just
  one side"). If both peaks sit on bounds (all soil carried by the grousers at
  beta ~ 0 and high slip) eq. 6 is dropped too: the trench walls stand at the
  angle of repose, the width follows from the area, centred on the band.
* Deposition (phase 4) as one fill of the set-aside area A' into the trench,
  parametrised by the fill level m above the bottom and the notch width B:
  filled area F = m p3 + m^2 / T - B^2 T / 4 (exact for the walls at phi).
  Low angles: B = 0 (a raised flat bottom, "centred" because the level fill of
  a symmetric trench is symmetric). Intermediate angles (Fig. 4g): a step
  (shelf) of width q against the left wall, whose right edge starts at the
  right end of the grouser's bottom edge (the eq. 7 point) and whose face lies
  at the angle of repose (so no slope is steeper than phi); it first grows in
  height (stage 1, B = m / T) until its left end reaches the left end of the
  wheel's deepest chord (y = -b cos(beta) / 2) or the shelf reaches the surface,
  then widens to the right (stage 2, m fixed, B shrinking); when it reaches the
  far wall (B = 0) it is a flat bottom that rises further (stage 3).
  Step height m_s = B T / 2 is the drop from the shelf to the notch bottom.
"""

from __future__ import annotations

import math

import casadi as ca

from .branching import Ops, tan
from .kinematics import MIN_SPIN_RATIO, spin_ratio

#: Regime boundaries of the soil split [rad] (Sec. II-B-1).
LOW_ANGLE = 10.0 * math.pi / 180.0
HIGH_SPLIT_ANGLE = 80.0 * math.pi / 180.0

#: The readings of the trench model: the authors' implementation (default) and ours of the text.
TRENCH_MODELS = ("reference", "paper")
DEFAULT_TRENCH_MODEL = "reference"

#: Smooth-variant blend widths (divided by the sharpness): angles [rad], lengths [m], areas [m^2].
ANGLE_WIDTH = 0.02
LENGTH_WIDTH = 2e-4
AREA_WIDTH = 1e-6


def sqrt_pos(x, ops: Ops, eps: float):
    """sqrt(max(x, 0)); smooth: sqrt(softplus(x) + (eps / sharpness)^2), finite slope at 0.

    ``eps`` [m] is the length scale of the regularisation (x is in m^2).
    """
    if not ops.is_smooth:
        return ca.sqrt(ops.relu(x, eps * eps))
    e = eps / ops.sharpness
    return ca.sqrt(ops.relu(x, eps * eps) + e * e)


def where_all(ops: Ops, cond, a: tuple, b: tuple, width: float) -> tuple:
    """Element-wise ``ops.where`` over two tuples of expressions (one case of the model each)."""
    return tuple(ops.where(cond, ai, bi, width) for ai, bi in zip(a, b))


# -- phase 1: soil separation ------------------------------------------------------

def soil_separation(wheel, sinkage, a, ops: Ops, *, trench_model: str) -> dict:
    """Projected wheel area and its split into left and right piles (eqs. 1-2, Fig. 4a-b).

    The projection is the h0 x b cos(beta) rectangle of the tread plus the
    wheel's side face beyond it, of width ``w - b cos(beta)`` at the surface with
    w = b cos(beta) + 2 sin(beta) sqrt(2 r h0 - h0^2) (eq. 7). Eq. 1's A_el:

    * ``paper``: sin(beta) (r^2 acos((r - h0) / r) - (r - h0) sqrt(2 r h0 - h0^2)),
      the circular side segment of depth h0 squeezed by sin(beta);
    * ``reference``: each of the two side regions a parabolic segment of area
      (w - b cos beta) h0 / 3, so A_el = 2 (w - b cos beta) h0 / 3 (the authors'
      implementation; reproduces its A_tot on the 75-case grid to 5e-12 m^2).

    Split (eq. 2): even below 10 deg and above 80 deg (both readings) and, in
    the ``reference`` reading, also whenever A_el <= h0 b cos(beta) (the side
    regions no larger than the central rectangle; e.g. h0 = 15 mm, beta = 45 deg
    splits evenly, h0 = 25 mm, beta = 45 deg does not); otherwise the left pile
    gets A_el and the right pile the rectangle (wheel turned right). Valid for h0 <= r.

    Returns areas [m^2] ``A_el``, ``A_rect``, ``A_tot`` (eq. 1), ``A_L1``, ``A_R1``
    (eq. 2), lengths [m] ``w`` and ``half_chord`` = sqrt(2 r h0 - h0^2), and the
    regime weights ``low``, ``even``, ``wide`` (beta > 80 deg).
    """
    r, b = wheel.radius, wheel.width
    h0 = sinkage
    half_chord = sqrt_pos(2 * r * h0 - h0 * h0, ops, 1e-5)
    w = b * ca.cos(a) + 2 * ca.sin(a) * half_chord
    a_rect = h0 * b * ca.cos(a)
    low = ops.step(LOW_ANGLE - a, ANGLE_WIDTH)
    wide = ops.step(a - HIGH_SPLIT_ANGLE, ANGLE_WIDTH)
    even = low + wide
    if trench_model == "paper":
        # The clip only keeps a solver's trial sinkage outside (0, 2r) finite (no effect inside).
        cos_entry = ops.clip((r - h0) / r, -1 + 1e-9, 1 - 1e-9, 1e-4)
        segment = r * r * ca.acos(cos_entry) - (r - h0) * half_chord
        a_el = ca.sin(a) * segment
    else:
        a_el = 2 * (w - b * ca.cos(a)) * h0 / 3
        # even also when the side regions are no larger than the rectangle (between 10 and 80 deg)
        even = even + (1 - even) * ops.step(a_rect - a_el, AREA_WIDTH)
    a_tot = a_el + a_rect  # eq. 1
    a_l1 = even * a_tot / 2 + (1 - even) * a_el  # eq. 2
    a_r1 = even * a_tot / 2 + (1 - even) * a_rect
    return dict(A_el=a_el, A_rect=a_rect, A_tot=a_tot, A_L1=a_l1, A_R1=a_r1, w=w,
                half_chord=half_chord, low=low, even=even, wide=wide)


# -- phase 2: grouser soil removal ------------------------------------------------

def grouser_removal(soil, wheel, sep: dict, slip_ratio, a, ops: Ops, *, trench_model: str) -> dict:
    """Soil carried by the grousers and the piles left beside the wheel (eqs. 3-4, Fig. 4c).

    A_rot = zeta h_g b r omega / v (eq. 3 with omega in rad/s; r omega / v =
    :func:`dynamics.kinematics.spin_ratio`), bounded by the soil the grousers
    meet: A_tot below 10 deg (drawn equally from both piles), A_R1 otherwise
    (drawn from the right pile, the direction of rotation). At high angles it
    joins the left pile (A_L2 = A_L1 + A_rot); otherwise it is set aside
    (``A_aside``) for phase 4. Pile heights: h = sqrt(2 A tan(phi)) (eq. 4).
    The ``reference`` reading takes r omega / v without the floor that keeps the
    wheel model's divisions finite: a locked wheel (s = -1) carries no soil
    (the data's omega = 0 at s = -1), which decides its shape class.
    ``A_rot_free`` is the unbounded eq. 3 value.
    """
    b = wheel.width
    tan_phi = tan(soil.friction_angle)
    low = sep["low"]
    rho = spin_ratio(slip_ratio, ops, floor=MIN_SPIN_RATIO if trench_model == "paper" else 0.0)
    a_rot_free = wheel.grouser_fill * wheel.grouser_height * b * rho
    bound = low * sep["A_tot"] + (1 - low) * sep["A_R1"]
    a_rot = ops.min(a_rot_free, bound, AREA_WIDTH)
    # tan(beta) > b / (2 sqrt(2 r h0 - h0^2)), compared as angles
    high = ops.step(a - ca.atan2(b, 2 * sep["half_chord"]), ANGLE_WIDTH)
    to_left = (1 - low) * high * a_rot
    a_l2 = sep["A_L1"] - low * a_rot / 2 + to_left
    a_r2 = sep["A_R1"] - low * a_rot / 2 - (1 - low) * a_rot
    h_l2 = sqrt_pos(2 * a_l2 * tan_phi, ops, 1e-4)  # eq. 4
    h_r2 = sqrt_pos(2 * a_r2 * tan_phi, ops, 1e-4)
    return dict(A_rot=a_rot, A_rot_free=a_rot_free, A_L2=a_l2, A_R2=a_r2, A_aside=a_rot - to_left,
                h_L2=h_l2, h_R2=h_r2, high=high)


def peaks_within_piles(ops: Ops, normal: tuple, one_fixed, both_fixed, h_l2, h_r2) -> tuple:
    """Keep each final peak in [0, h_2] of its pile ("only inward flow": a pile can only shrink).

    ``normal`` = (d, h_L3, h_R3, u) solves the equations with both peaks free;
    ``one_fixed(c)`` returns (d, the other peak, u) with one peak held at c (the
    equation that placed the trench, eq. 7, dropped); ``both_fixed(c_L, c_R)``
    returns (d, c_L, c_R, u). Selects the case: both inside, the side that
    breaks its bound more held on it, or both held.
    """
    L = LENGTH_WIDTH

    def bound(h, h2):
        """(violation < 0 if h is outside [0, h2], the bound it broke)."""
        return ops.min(h, h2 - h, L), ops.where(h, h2, 0 * h, L)

    d_n, hl_n, hr_n, u_n = normal
    viol_r, c_r = bound(hr_n, h_r2)
    viol_l, c_l = bound(hl_n, h_l2)
    d_r, hl_r, u_r = one_fixed(c_r)  # right peak fixed
    d_l, hr_l, u_l = one_fixed(c_l)
    viol_rl, c_rl = bound(hl_r, h_l2)
    viol_lr, c_lr = bound(hr_l, h_r2)
    right = where_all(ops, viol_rl, (d_r, hl_r, c_r, u_r), both_fixed(c_rl, c_r), L)
    left = where_all(ops, viol_lr, (d_l, c_l, hr_l, u_l), both_fixed(c_l, c_lr), L)
    other = where_all(ops, viol_l - viol_r, right, left, L)  # the side that breaks its bound more
    return where_all(ops, ops.min(viol_r, viol_l, L), normal, other, L)


# -- phase 3: inward flow ---------------------------------------------------------

def inward_flow(soil, wheel, sinkage, a, sep: dict, rem: dict, ops: Ops) -> dict:
    """Piles flowing back into the trench: eqs. 5-7 in closed form, then the flat bottom.

    Unknowns: peaks h_L3, h_R3, depth d <= h0, flat-bottom width p3 >= 0
    (``u = p3 tan(phi)``). With P = (h_R2 + w T + h_L2) / 2 (eq. 6),
    Q = h_R2 + (w / 2 - y_d) T (eq. 7, y_d the deepest point), S = 2P - Q and
    A' the set-aside area:

    * pointed: 2 d^2 + 4 P d - (Q^2 + S^2 + 4 A' T) = 0 (eqs. 5-7), i.e.
      d = -P + sqrt(P^2 + (Q^2 + S^2) / 2 + 2 A' T), h_R3 = (Q - d) / 2,
      h_L3 = (S - d) / 2;
    * flat (pointed d > h0): d = h0 and, with the bottom pinned at fraction lam
      (mu = 1 - lam), k u^2 - 2 B u + C = 0, B = lam (S - h0) + mu (Q - h0) + 2 h0,
      C = (S - h0)^2 + (Q - h0)^2 - 4 h0^2 + 4 A' T, k = lam^2 + mu^2, the small
      root u = C / (B + sqrt(B^2 - k C)).

    Soil moves only down the steepest gradient ("only inward flow"), so a pile
    can only shrink: 0 <= h_3 <= h_2 on each side. Where eq. 7 would break that
    bound, the peak sits on the bound c and eq. 7 is dropped (an exhausted pile,
    c = 0, leaves soil on one side only): with P_c = P - c,
    d = (P_c^2 + A' T + c^2) / (2 P_c) (pointed) or
    (h + h0)^2 = h0^2 + 2 P h0 - A' T - (c + h0)^2 (flat). With both peaks on
    bounds eq. 6 is dropped too: d = sqrt(c_L^2 + c_R^2 + A' T) (pointed) or
    u = (c_L^2 + c_R^2 - h0^2 + A' T) / h0 (flat), and the trench is centred.

    Returns d, h_L3, h_R3, p3 [m], the bottom's left end y_b [m] and y_d [m].
    """
    T = tan(soil.friction_angle)
    b = wheel.width
    h0 = sinkage
    low = sep["low"]
    w = sep["w"]
    h_l2, h_r2 = rem["h_L2"], rem["h_R2"]
    at = rem["A_aside"] * T
    y_d = (1 - low) * b * ca.cos(a) / 2
    lam = 1 - low / 2
    mu = 1 - lam
    width = w + (h_l2 + h_r2) / T  # disturbed width, kept by eq. 6
    P = width * T / 2
    Q = h_r2 + (w / 2 - y_d) * T
    S = 2 * P - Q
    L = LENGTH_WIDTH

    def pointed_one_fixed(c):
        pc = ops.max(P - c, 1e-9, 1e-9)
        d = (pc * pc + at + c * c) / (2 * pc)
        return d, pc - d

    def flat_one_fixed(c):
        h = sqrt_pos(h0 * h0 + 2 * P * h0 - at - (c + h0) ** 2, ops, 1e-5) - h0
        return h, 2 * P - 2 * c - 2 * h0 - 2 * h

    def solve(normal, one_fixed, both_fixed):
        return peaks_within_piles(ops, normal, one_fixed, both_fixed, h_l2, h_r2)

    zero = 0 * P
    # pointed bottom (eqs. 5-7)
    d_n = -P + sqrt_pos(P * P + (Q * Q + S * S) / 2 + 2 * at, ops, 1e-6)
    pointed = solve(
        (d_n, (S - d_n) / 2, (Q - d_n) / 2, zero),
        lambda c: pointed_one_fixed(c) + (zero,),
        lambda cl, cr: (sqrt_pos(cl * cl + cr * cr + at, ops, 1e-5), cl, cr, zero),
    )
    # flat bottom at depth h0 (Fig. 4f)
    sa, qa = S - h0, Q - h0
    kk = lam * lam + mu * mu
    bb = lam * sa + mu * qa + 2 * h0
    cc = sa * sa + qa * qa - 4 * h0 * h0 + 4 * at
    h0_pos = ops.max(h0, 1e-6, 1e-7)  # guards divisions for a solver's trial sinkage <= 0
    u_n = cc / ops.max(bb + sqrt_pos(bb * bb - kk * cc, ops, 1e-5), h0_pos, L)
    flat = solve(
        (h0 + zero, (sa - lam * u_n) / 2, (qa - mu * u_n) / 2, u_n),
        lambda c: (h0 + zero,) + flat_one_fixed(c),
        lambda cl, cr: (h0 + zero, cl, cr, (cl * cl + cr * cr - h0 * h0 + at) / h0_pos),
    )
    d, h_l3, h_r3, u = where_all(ops, h0 - pointed[0], pointed, flat, L)
    # Anchor at the left edge (eq. 6 makes it the right edge too); a trench whose
    # width eq. 6 no longer fixes stays centred on the disturbed band.
    excess = (2 * h_l3 + 2 * h_r3 + 2 * d + u) / T - width
    y_left = -w / 2 - h_l2 / T
    y_b = y_left + (2 * h_l3 + d) / T - excess / 2
    return dict(d=d, h_L3=h_l3, h_R3=h_r3, p3=u / T, y_b=y_b, y_d=y_d, P=P, Q=Q)


# -- phase 4: transported pile deposition ------------------------------------------

def deposition(soil, wheel, a, sep: dict, rem: dict, flow: dict, ops: Ops) -> dict:
    """Set-aside grouser soil placed in the trench (Sec. II-B-4, Fig. 4g); see the module notes.

    Filled area F(m, B) = m p3 + m^2 / T - B^2 T / 4:
    stage 1 (step grows in height, B = m / T): m = (2T/3)(-p3 + sqrt(p3^2 + 3A/T));
    stage 2 (step widens, m = m1): B = 2 sqrt((m1 p3 + m1^2 / T - A) / T);
    stage 3 (flat bottom rises, B = 0): m = (T/2)(-p3 + sqrt(p3^2 + 4A/T)).
    The stage-1 cap m1 is 0 below 10 deg (so the fill is a raised flat bottom)
    and min((y_b + b cos(beta) / 2) T, d) otherwise.

    Returns the fill level ``m`` above the trench bottom and notch width ``B`` [m].
    """
    T = tan(soil.friction_angle)
    area = rem["A_aside"]
    d, p3, y_b = flow["d"], flow["p3"], flow["y_b"]
    L = LENGTH_WIDTH
    eps = 1e-5
    m_chord = ops.relu((y_b + wheel.width * ca.cos(a) / 2) * T, L)
    m1 = (1 - sep["low"]) * ops.min(m_chord, d, L)
    m_st1 = (2 * T / 3) * (-p3 + sqrt_pos(p3 * p3 + 3 * area / T, ops, eps))
    m_lv = (T / 2) * (-p3 + sqrt_pos(p3 * p3 + 4 * area / T, ops, eps))
    b_st2 = 2 * sqrt_pos((m1 * p3 + m1 * m1 / T - area) / T, ops, eps)
    widening = where_all(ops, m1 - m_lv, (m1, b_st2), (m_lv, 0 * m_lv), L)
    m, notch = where_all(ops, m1 - m_st1, (m_st1, m_st1 / T), widening, L)
    return dict(m=m, B=notch, m1=m1)

