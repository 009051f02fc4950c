"""Target cross-sections of a trench, sampled on a lateral grid.

Frame as in :mod:`dynamics.trench`: ``y`` [m] positive to the right of
travel, 0 at the trenching wheel's footprint centre; ``z`` [m] up, 0 = the
undisturbed surface, so a trench of depth ``d`` has ``z = -d`` at its bottom.

A target is a height profile per station plus a per-grid-point weight of the
profile mismatch: 1 where the shape matters, ``outside_weight`` (default 0)
beyond it, so the piles the seed paper's soil-flow model puts beside the
trench (Sec. II-B, Fig. 4) are not penalised unless the user asks.

The builders here are plain numpy on purpose: a target is data the user
chose, not physics, and it enters the NLP as a parameter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dynamics.params import Wheel
from planner.problem import Target

#: Default number of lateral grid points (about 3 mm spacing on the K10 mini grid).
DEFAULT_GRID_POINTS = 61


def default_half_width(wheel: Wheel) -> float:
    """Half-width [m] of the default lateral grid for ``wheel``.

    At a slip angle of 90 deg the wheel disturbs up to its radius ``r`` to each
    side of the footprint centre (the contact chord is at most ``2 r``); the
    piles beside the trench add about a wheel width ``b`` (seed paper Fig. 6:
    piles a few cm wide for the K10 mini wheel). ``r + 0.8 b`` rounded up to
    5 mm gives 0.09 m for the K10 mini wheel (r 48 mm, b 50 mm).
    """
    return math.ceil((wheel.radius + 0.8 * wheel.width) / 0.005 - 1e-9) * 0.005


def lateral_grid(wheel: Wheel, half_width: float | None = None, points: int = DEFAULT_GRID_POINTS,
                 center: float = 0.0) -> np.ndarray:
    """Uniform lateral grid y [m] of ``points`` samples on [center - half_width, center + half_width]."""
    h = default_half_width(wheel) if half_width is None else float(half_width)
    if not h > 0 or points < 3:
        raise ValueError(f"lateral grid needs half_width > 0 and >= 3 points, got {h}, {points}")
    return np.linspace(center - h, center + h, int(points))


def depth_width_profile(y: np.ndarray, *, depth: float, width: float, bottom_width: float = 0.0,
                        center_y: float = 0.0) -> np.ndarray:
    """Symmetric trapezoid: ``depth`` [m] deep, ``width`` [m] wide at the surface, ``bottom_width`` [m] flat bottom.

    ``bottom_width = 0`` is the seed paper's pointed (V) trench; ``0 < bottom_width``
    a flat-bottomed one. Outside ``|y - center_y| <= width / 2`` the surface is undisturbed (z = 0).
    """
    u = np.abs(np.asarray(y, dtype=float) - center_y)
    half_top, half_bottom = 0.5 * width, 0.5 * bottom_width
    wall = (half_top - u) / max(half_top - half_bottom, 1e-12)
    return -depth * np.clip(wall, 0.0, 1.0)


def polyline_profile(y: np.ndarray, points: Sequence[Sequence[float]]) -> np.ndarray:
    """Piecewise-linear profile through ``points`` [(y, z), ...] [m]; 0 (undisturbed) outside their span."""
    pts = np.asarray(points, dtype=float)
    y = np.asarray(y, dtype=float)
    z = np.interp(y, pts[:, 0], pts[:, 1])
    return np.where((y < pts[0, 0]) | (y > pts[-1, 0]), 0.0, z)


def _span_weight(y: np.ndarray, lo: float, hi: float, outside_weight: float) -> np.ndarray:
    return np.where((y >= lo - 1e-12) & (y <= hi + 1e-12), 1.0, float(outside_weight))


def _target(y: np.ndarray, z_rows: Sequence[np.ndarray], weight: np.ndarray, kind: str) -> Target:
    return Target(
        y=tuple(float(v) for v in y),
        z=tuple(tuple(float(v) for v in row) for row in z_rows),
        weight=tuple(float(w) for w in weight),
        kind=kind,
    )


def depth_width_target(y: np.ndarray, stations: Sequence[float], *, depth: float, width: float,
                       bottom_width: float = 0.0, center_y: float = 0.0,
                       outside_weight: float = 0.0) -> Target:
    """The same trapezoid (see :func:`depth_width_profile`) at every station."""
    z = depth_width_profile(y, depth=depth, width=width, bottom_width=bottom_width, center_y=center_y)
    w = _span_weight(y, center_y - 0.5 * width, center_y + 0.5 * width, outside_weight)
    return _target(y, [z] * len(stations), w, "depth-width")


def polyline_target(y: np.ndarray, stations: Sequence[float], points: Sequence[Sequence[float]],
                    outside_weight: float = 0.0) -> Target:
    """The same polyline profile at every station; weight 1 on the polyline's span."""
    z = polyline_profile(y, points)
    w = _span_weight(y, points[0][0], points[-1][0], outside_weight)
    return _target(y, [z] * len(stations), w, "polyline")


def one_side_target(y: np.ndarray, stations: Sequence[float], *, depth: float, width: float,
                    pile_side: str, bottom_width: float = 0.0, center_y: float = 0.0,
                    clean_weight: float = 1.0) -> Target:
    """A cable trench with all the displaced soil on ``pile_side`` ("left" or "right").

    The trench itself has weight 1; the clean side, where the target is the
    undisturbed surface, has ``clean_weight`` (so a pile there is penalised);
    the pile side has weight 0 (any pile is accepted there).
    """
    if pile_side not in ("left", "right"):
        raise ValueError(f"pile_side = {pile_side!r}: allowed left, right")
    y = np.asarray(y, dtype=float)
    z = depth_width_profile(y, depth=depth, width=width, bottom_width=bottom_width, center_y=center_y)
    lo, hi = center_y - 0.5 * width, center_y + 0.5 * width
    inside = (y >= lo - 1e-12) & (y <= hi + 1e-12)
    clean = (y > hi) if pile_side == "left" else (y < lo)
    w = np.where(inside, 1.0, np.where(clean, float(clean_weight), 0.0))
    return _target(y, [z] * len(stations), w, f"one-side-{pile_side}")


def depth_ramp_target(y: np.ndarray, stations: Sequence[float], *, depth_start: float, depth_end: float,
                width: float, bottom_width: float = 0.0, center_y: float = 0.0,
                x_start: float | None = None, x_end: float | None = None,
                outside_weight: float = 0.0) -> Target:
    """A trapezoid whose depth varies linearly from ``depth_start`` at ``x_start`` to ``depth_end`` at ``x_end``.

    Depth is held constant before ``x_start`` and after ``x_end`` (defaults: the
    first and last station). Width and bottom width are constant.
    """
    x = np.asarray(stations, dtype=float)
    xa = x[0] if x_start is None else float(x_start)
    xb = x[-1] if x_end is None else float(x_end)
    if xb <= xa:
        raise ValueError(f"ramp needs x_end > x_start, got {xa}, {xb}")
    depths = np.interp(x, [xa, xb], [depth_start, depth_end])
    rows = [depth_width_profile(y, depth=d, width=width, bottom_width=bottom_width, center_y=center_y)
            for d in depths]
    w = _span_weight(np.asarray(y, dtype=float), center_y - 0.5 * width, center_y + 0.5 * width,
                     outside_weight)
    return _target(y, rows, w, "depth-ramp")


def pile_target(y: np.ndarray, stations: Sequence[float], *, band: tuple[float, float],
                heights: Sequence[float]) -> Target:
    """Soil to be laid on a lateral band: height ``heights[k]`` [m] above the surface on ``band`` = (lo, hi) [m].

    Weight 1 on the band, 0 elsewhere (the wheel's own cut and whatever else it
    piles are free): the target of a pass that builds up (a ramp) or refills (a
    backfill over a laid cable) the band beside the wheel. One row per station.
    """
    y = np.asarray(y, dtype=float)
    lo, hi = float(band[0]), float(band[1])
    if not hi > lo:
        raise ValueError(f"pile band needs hi > lo, got {lo}, {hi}")
    if len(heights) != len(stations):
        raise ValueError(f"pile target needs one height per station, got {len(heights)} for {len(stations)}")
    inside = (y >= lo - 1e-12) & (y <= hi + 1e-12)
    rows = [np.where(inside, float(hk), 0.0) for hk in heights]
    return _target(y, rows, inside.astype(float), "pile")


def target_depths(target: Target) -> np.ndarray:
    """Deepest point of the target per station [m, positive down], counting only weighted grid points."""
    z = target.z_array()
    w = np.asarray(target.weight) > 0
    return -np.min(np.where(w[None, :], z, np.inf), axis=1)


__all__ = [
    "DEFAULT_GRID_POINTS", "default_half_width", "lateral_grid", "depth_width_profile",
    "polyline_profile", "depth_width_target", "polyline_target", "one_side_target", "depth_ramp_target", "pile_target",
    "target_depths",
]
