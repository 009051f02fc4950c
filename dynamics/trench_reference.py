"""Phases 3-4 of the ``reference`` reading of the trench model (Pavlov & Johnson, ICRA 2019, Sec. II-B).

The ``reference`` reading reproduces the authors' own implementation of their
soil-flow model (robomechanics/3d-terramechanics, ``soil-flow-model/``, MIT
licence), whose profiles the paper compares with the LIDAR scans (Table II).
Its output on the paper's experimental grid (75 cases: h0 5/15/25 mm x beta
0/22.5/45/67.5/90 deg x s -1/-0.5/0/0.8/0.9, Table I wheel) is stored in
``tests/data/trench_reference_paper_grid.json``; ``tests/test_trench_reference.py``
asserts that this code reproduces every case (measured: within 1e-10 m in every
field and at every lateral position, the same shape class in all 75).

Phases 1-2 are :func:`dynamics.trench_flow.soil_separation` and
:func:`~dynamics.trench_flow.grouser_removal` with ``trench_model="reference"``
(parabolic side regions, the area rule of the even split, no spin floor).
Like :mod:`dynamics.trench_flow`, every function is written once against an
:class:`~dynamics.branching.Ops` (exact and smooth variants), for
``a = |beta|`` (wheel turned right); :mod:`dynamics.trench` mirrors beta < 0.
Frame and units as there: y [m] positive to the right of travel, 0 at the
footprint centre; z [m] up, 0 = undisturbed surface; ``T = tan(phi)``.

The implementation's choices, with the cases of the data that show them
(numbers: case index in the data file, h0 [mm] / beta [deg] / s):

* Layout from the left (issue 8): the outer toe of the initial left pile,
  y = -w/2 - h_L2 / T, stays put and the trench is built rightwards at the
  angle of repose; the right toe follows (it is w/2 + h_R2 / T wherever eq. 6
  holds).
* Pointed trench: eqs. 5-7 as printed, deepest point at y = b cos(beta) / 2
  (e.g. #55 25/22.5/-1: 23.097 mm), except below 10 deg where the trench is
  symmetric, deepest at y = 0 (#50 25/0/-1). Eq. 5 carries the set-aside A_rot.
* Pointed or flat is decided by eqs. 5-7 *as printed* even below 10 deg (deepest
  point at b cos(beta)/2): #25-29 (15/0/*) are flat although the symmetric
  pointed trench would be 14.2-15.7 mm deep in a 15 mm sinkage (#25: 14.19 mm),
  because the literal one is 16.1-17.8 mm deep; #50-54 (25/0/*, literal
  18.3-19.8 mm) stay pointed.
* Flat bottom (Fig. 4f): depth h0, each side's net area about the wheel's
  centre line y = 0 kept: the soil left of y = 0 (pile minus trench) is
  A_L2 - A_tot/2, right of it A_R2 - A_tot/2 (the wheel's projection is split
  at its centre), with the bottom's part counted signed, and eq. 6 (width)
  holds on each side through the fixed toes. Evidence: every flat case, e.g.
  #15 (5/67.5/-1, uneven split): the zero-net-area split of the profile lies
  at y = (A_L2 - A_tot/2) / h0 = 3.571 mm; #21-22 (5/90/-0.5, 0: A_rot moved
  to the left pile): at A_rot / h0 = 2.5, 5.0 mm; #49 (15/90/0.9): the
  bottom lies wholly right of y = 0 (signed part).
* A peak stays in [0, h_2] of its pile; a side whose peak is held loses its
  toe, and its bottom end follows from its area: #23-24 (5/90/0.8, 0.9) and
  #9, #14, #18-19 (h_R2 = 0): h_R3 = 0 and the right edge moves in
  (18.73 mm, not w/2 = 21.33 mm).
* A flat bottom of negative width p < 0 (the walls from the two peaks cross
  above h0) is kept as a bottom of width |p| at depth h0 - |p| T, between the
  walls from the peaks: #25-28 (15/0/*), e.g. #25 p = -2.890 mm from the side
  areas, data: a 2.890 mm bottom at 13.398 = 15 - 2.890 tan(29 deg) mm
  (area conserved: the crossed walls' bow-tie has the same signed area).
* Deposition below 10 deg and above 80 deg: the set-aside area raises the
  bottom level (flat at level m above the bottom: m p + m^2 / T = A), e.g.
  #1-3, #26-29, #51-54; when it fills the trench (A_rot >= A_tot, #4 5/0/0.9)
  the profile is flat ground, reported with depth 0 and bottom width w.
  Above 80 deg A_rot is on the left pile (high angle) and nothing is set aside:
  #20-24, #45-49, #70-74 have no step although q0 < p (below).
* Deposition from 10 to 80 deg (Fig. 4g) with the step's minimum width
  q0 = (b cos(beta) + p) / 2 (issue 8; p = 0 for a pointed trench), the step
  a shelf against the left wall at level m above the trench bottom whose face
  lies at the angle of repose; shelf area F(q, m) = q m - (q - p)_+^2 T / 4
  (the notch between the face and the right wall cut off when q > p):

  - flat trench: m = A / q0 (the height of a q0-wide parallelogram) and
    q from F(q, m) = A, i.e. q = q0 while the face's foot lies on the bottom
    (q0 <= p: #11-14, e.g. #11 q 35.620, m 0.351 mm; the bottom keeps its
    width p = 35.885 mm in the data's ``bottom_width``) and wider when the face
    meets the right wall (#8 5/22.5/0.8: q0 = 42.745, m = A/q0 = 2.924 exactly,
    q = 43.639 mm). If m <= the level-fill height m_lv (m p + m^2/T = A) the
    soil cannot stand as a step: level fill instead (#6-7, #31-34: e.g. #33
    m = 4.20 < m_lv = 5.42 mm: flat 9.580 mm deep).
  - pointed trench: q = q0 and m from F(q0, m) = A: m = A/q0 + q0 T / 4
    (#58-59 25/22.5/0.8, 0.9: m = 8.613 = 5.412 + 3.201 mm); a level fill of
    the V instead while A < q0^2 T / 4 (the fill narrower than q0: #56-57).
  - The step is counted even when it holds no soil: at high angles between 10
    and 80 deg A_rot went to the left pile, yet a zero-height step of width q0
    is reported where it fits (q0 <= p): #16-19 (5/67.5/s > -1) are "stepped"
    with step height 0, #15 (s = -1, A_rot = 0) is "flat", #36-44 (q0 > p) flat.

Not in the data (choices of ours, documented in docs/trench.md): a pointed
trench whose peak would leave [0, h_2] of its pile is recomputed as the flat
trench (whose side areas hold the peaks in range); the shelf rises at most to
the surface (m <= d), then widens (F(q, d) = A); the smooth variant's blends.
"""

from __future__ import annotations

import math

import casadi as ca

from .branching import Ops, tan
from .trench_flow import AREA_WIDTH, LENGTH_WIDTH, sqrt_pos, where_all

#: Guards [m] of divisions by lengths that are positive inside the model's domain.
TINY_LENGTH = 1e-7


def ramp(x, ops: Ops):
    """max(x, 0); smooth: x H(x), C-infinity and 0 at 0 (a softplus would add width log 2 there)."""
    return ops.where(x, x, 0 * x, LENGTH_WIDTH)


def _pointed(P, Q, at, ops: Ops) -> tuple:
    """Eqs. 5-7 in closed form: (d, h_L3, h_R3) [m]; ``at`` = A_aside tan(phi) [m^2].

    With S = 2P - Q: 2 d^2 + 4 P d - (Q^2 + S^2 + 4 at) = 0, h_R3 = (Q - d)/2, h_L3 = (S - d)/2.
    """
    S = 2 * P - Q
    d = -P + sqrt_pos(P * P + (Q * Q + S * S) / 2 + 2 * at, ops, 1e-6)
    return d, (S - d) / 2, (Q - d) / 2


def pre_deposition(soil, wheel, sinkage, a, sep: dict, rem: dict, ops: Ops) -> dict:
    """Phase 3 (inward flow, eqs. 5-7, Fig. 4d-f) of the reference reading: the trench before deposition.

    Returns, for the pointed (``pt_*``) and the flat (``fl_*``) trench, the depth
    ``d``, the peaks ``hL``, ``hR`` and the bottom's ends ``yb_l``, ``yb_r`` [m]
    (equal for the pointed trench), and the pointed trench's margins [m], both
    >= 0 where it is the answer: ``pt_depth_margin`` = h0 - d of eqs. 5-7 as
    printed, ``pt_pile_margin`` = how far its peaks lie inside [0, h_2] of their
    piles (the data has no pointed trench outside; ours: the flat recomputation,
    whose side areas hold the peaks in range). Below 10 deg the centred trench is
    no deeper than the literal one (even piles), so depth <= h0 holds.
    """
    T = tan(soil.friction_angle)
    h0 = sinkage
    low = sep["low"]
    w, bc = sep["w"], wheel.width * ca.cos(a)
    h_l2, h_r2 = rem["h_L2"], rem["h_R2"]
    at = rem["A_aside"] * T
    y_toe_l = -w / 2 - h_l2 / T
    y_toe_r = w / 2 + h_r2 / T
    P = (h_r2 + w * T + h_l2) / 2  # eq. 6
    # pointed: eq. 7 as printed (deepest at b cos(beta)/2) decides; the trench is centred below 10 deg
    d_lit, _, _ = _pointed(P, h_r2 + (w - bc) / 2 * T, at, ops)
    y_d = (1 - low) * bc / 2
    d_pt, hl_pt, hr_pt = _pointed(P, h_r2 + (w / 2 - y_d) * T, at, ops)
    y_pt = y_toe_l + (2 * hl_pt + d_pt) / T
    L = LENGTH_WIDTH
    inside = ops.min(ops.min(hl_pt, h_l2 - hl_pt, L), ops.min(hr_pt, h_r2 - hr_pt, L), L)
    # flat at depth h0: each side's net area about y = 0 kept (pile - trench = A_2 - A_tot / 2)
    d = ops.max(h0, TINY_LENGTH, TINY_LENGTH)
    keep_l = rem["A_L2"] - sep["A_tot"] / 2
    keep_r = rem["A_R2"] - sep["A_tot"] / 2
    hl = sqrt_pos(d * d / 2 - T * d * y_toe_l + T * keep_l, ops, 1e-5) - d
    hr = sqrt_pos(d * d / 2 + T * d * y_toe_r + T * keep_r, ops, 1e-5) - d
    # exact: clip to [0, h_2]; smooth: the outer relu keeps the blended peaks >= 0 (y stays monotone)
    hl = ops.relu(ops.clip(hl, 0 * hl, h_l2, LENGTH_WIDTH), 1e-5)
    hr = ops.relu(ops.clip(hr, 0 * hr, h_r2, LENGTH_WIDTH), 1e-5)
    # bottom ends from the side areas (= toe + (2h + d)/T while the peak is free)
    yb_l = (keep_l - hl * hl / T + d * d / (2 * T)) / d
    yb_r = -(keep_r - hr * hr / T + d * d / (2 * T)) / d
    p = yb_r - yb_l
    # p < 0: a bottom |p| wide at h0 - |p| T between the walls from the peaks
    overlap = ramp(-p, ops)
    d_fl = h0 - overlap * T
    centre, half = (yb_l + yb_r) / 2, (p + 2 * overlap) / 2
    hl_pt, hr_pt = ops.relu(hl_pt, 1e-5), ops.relu(hr_pt, 1e-5)  # no effect where the pointed trench is chosen
    return dict(pt_d=d_pt, pt_hL=hl_pt, pt_hR=hr_pt, pt_yb_l=y_pt, pt_yb_r=y_pt,
                fl_d=d_fl, fl_hL=hl, fl_hR=hr, fl_yb_l=centre - half, fl_yb_r=centre + half,
                pt_depth_margin=h0 - d_lit, pt_pile_margin=inside)


def _shelf(T, d, hl, hr, yb_l, yb_r, m, q, p, ops: Ops) -> dict:
    """Vertices (K = 8) of a trench with a shelf of width ``q`` at level ``m`` above its bottom.

    The shelf lies against the left wall, its face at the angle of repose; where
    q > p the face meets the right wall and cuts a V notch off the bottom.
    """
    # horizontal overlap of the face's foot with the right wall, at most the shelf's height allows
    notch = ops.where(2 * m / T - ramp(q - p, ops), ramp(q - p, ops), 2 * m / T, LENGTH_WIDTH)
    y_shelf_l = yb_l - m / T
    z_shelf, z_foot = -d + m, -d + notch * T / 2
    y = ca.vertcat(yb_l - (d + 2 * hl) / T, yb_l - (d + hl) / T, y_shelf_l, y_shelf_l + q,
                   yb_l + q - notch / 2, yb_r + notch / 2, yb_r + (d + hr) / T, yb_r + (d + 2 * hr) / T)
    z = ca.vertcat(0 * d, hl, z_shelf, z_shelf, z_foot, z_foot, hr, 0 * d)
    on_bottom = ops.step(p - q, LENGTH_WIDTH)  # the face's foot on the bottom: the bottom keeps its width p
    return dict(y=y, z=z, depth=-z_foot, bottom_width=on_bottom * p, step_height=z_shelf - z_foot)


def _level(T, d, hl, hr, yb_l, yb_r, m, p) -> dict:
    """Vertices (K = 8) of a trench whose bottom is raised by ``m`` (a level fill)."""
    y_l, y_r = yb_l - m / T, yb_r + m / T
    y = ca.vertcat(yb_l - (d + 2 * hl) / T, yb_l - (d + hl) / T, y_l, y_r, y_r, y_r,
                   yb_r + (d + hr) / T, yb_r + (d + 2 * hr) / T)
    z = ca.vertcat(0 * d, hl, -d + m, -d + m, -d + m, -d + m, hr, 0 * d)
    return dict(y=y, z=z, depth=d - m, bottom_width=p + 2 * m / T, step_height=0 * d)


_KEYS = ("y", "z", "depth", "bottom_width", "step_height")


def _choose(ops: Ops, x, a: dict, b: dict, width: float) -> dict:
    """``a`` where x >= 0 else ``b``, key by key."""
    return dict(zip(_KEYS, where_all(ops, x, tuple(a[k] for k in _KEYS), tuple(b[k] for k in _KEYS), width)))


def deposition_reference(soil, wheel, sinkage, a, sep: dict, rem: dict, pre: dict, ops: Ops) -> dict:
    """Phase 4 (transported pile deposition, Fig. 4g) of the reference reading; the finished section.

    See the module notes for the rules and their evidence. Returns ``y``, ``z``
    (K = 8 vertices: left toe, left peak, shelf or bottom left end, its right end,
    the face's foot, the notch's or bottom's right end, right peak, right toe),
    ``depth``, ``bottom_width``, ``step_width``, ``step_height``, ``pile_left``,
    ``pile_right`` [m].
    """
    T = tan(soil.friction_angle)
    L = LENGTH_WIDTH
    bc = wheel.width * ca.cos(a)
    area = rem["A_aside"]
    between = 1 - ops.max(sep["low"], sep["wide"], 0.01)  # 10 to 80 deg: the step of Fig. 4g
    has_rot = ops.step(rem["A_rot"] - 1e-15, AREA_WIDTH)  # a step is reported only if the grousers carry soil

    def level_height(p, d):
        """m p + m^2 / T = A, at most the trench depth."""
        return ops.min((T / 2) * (sqrt_pos(p * p + 4 * area / T, ops, 1e-5) - p), d, L)

    # flat trench: m = A / q0 (at most the surface), q from F(q, m) = A
    d, hl, hr, yb_l, yb_r = (pre[k] for k in ("fl_d", "fl_hL", "fl_hR", "fl_yb_l", "fl_yb_r"))
    p = yb_r - yb_l
    q0 = ops.max((bc + p) / 2, TINY_LENGTH, TINY_LENGTH)
    m_par = area / q0
    m_st = ops.where(d - m_par, m_par, d, L)
    q_par = ops.where(d - m_par, q0, area / d, L)  # the parallelogram's width at level m_st
    rest = area - p * m_st  # F beyond the bottom's part (> 0 where q > p; the branch is unused elsewhere)
    x = 2 * rest / ops.max(m_st + sqrt_pos(m_st * m_st - T * rest, ops, 1e-5), TINY_LENGTH, TINY_LENGTH)
    # at most the level fill's width at m (no real root: the shelf does not stand, the branch is unused;
    # the bound keeps the smooth blend with the level fill sane)
    x = ops.where(2 * m_st / T - x, x, 2 * m_st / T, L)
    q_st = ops.where(p - q_par, q_par, p + x, L)
    m_lv = level_height(p, d)
    stands = m_st - m_lv  # > 0: the shelf stands above the level fill
    flat_sec = _choose(ops, -stands, _level(T, d, hl, hr, yb_l, yb_r, m_lv, p),
                       _shelf(T, d, hl, hr, yb_l, yb_r, m_st, q_st, p, ops), L)
    # reported as a step also where it holds no soil but fits on the bottom (the module notes: #16-19)
    is_step = ops.max(1 - ops.step(-stands, L), ops.step(p - q0, L) * has_rot, 0.01)
    flat_sec["step_width"] = between * is_step * q_st
    # pointed trench (p = 0): q = q0 and F(q0, m) = A, at most to the surface
    dp, hlp, hrp, ybp = (pre[k] for k in ("pt_d", "pt_hL", "pt_hR", "pt_yb_l"))
    zero = 0 * dp
    q0p = ops.max(bc / 2, TINY_LENGTH, TINY_LENGTH)
    m_v = area / q0p + q0p * T / 4
    q_cap = 2 * area / ops.max(dp + sqrt_pos(dp * dp - T * area, ops, 1e-5), TINY_LENGTH, TINY_LENGTH)
    shelf_v = _shelf(T, dp, hlp, hrp, ybp, ybp, ops.where(dp - m_v, m_v, dp, L), ops.where(dp - m_v, q0p, q_cap, L),
                     zero, ops)
    stands_v = area - q0p * q0p * T / 4  # >= 0: the V is filled wider than q0
    pointed_sec = _choose(ops, stands_v, shelf_v, _level(T, dp, hlp, hrp, ybp, ybp, level_height(zero, dp), zero),
                          AREA_WIDTH)
    pointed_sec["step_width"] = between * ops.step(stands_v, AREA_WIDTH) * ops.where(dp - m_v, q0p, q_cap, L)
    # away from 10-80 deg only the level fill
    sym_flat = _level(T, d, hl, hr, yb_l, yb_r, m_lv, p)
    sym_pt = _level(T, dp, hlp, hrp, ybp, ybp, level_height(zero, dp), zero)
    for sec, sym in ((flat_sec, sym_flat), (pointed_sec, sym_pt)):
        for k in _KEYS:
            sec[k] = between * sec[k] + (1 - between) * sym[k]
    keys = _KEYS + ("step_width",)
    flat_all = tuple(flat_sec[k] for k in keys) + (hl, hr)
    pointed_all = tuple(pointed_sec[k] for k in keys) + (hlp, hrp)
    chosen = where_all(ops, pre["pt_depth_margin"],
                       where_all(ops, pre["pt_pile_margin"], pointed_all, flat_all, L), flat_all, L)
    out = dict(zip(keys + ("pile_left", "pile_right"), chosen))
    # the whole trench filled (A_rot >= A_tot below 10 deg): flat ground, reported bottom width w
    full = sep["low"] * ops.step(rem["A_rot_free"] - sep["A_tot"] * (1 - 1e-9), AREA_WIDTH)
    out["bottom_width"] = full * sep["w"] + (1 - full) * out["bottom_width"]
    out["depth"] = (1 - full) * out["depth"]
    return out
