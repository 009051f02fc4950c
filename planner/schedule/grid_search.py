"""Exact grid search: the best schedule on a regular (s_t, beta_t, s_d) grid, by dynamic programming.

Every station picks one point of a regular grid inside the bounds; the
schedule of least objective J (docs/solver.md: profile mismatch, rate
smoothness, energy) that meets every station-local constraint (traction,
lateral, torque, sinkage) and every rate limit between stations is found
exactly over the grid by a dynamic programme along the trench. The solver
reports it as ``solver.grid_exact_objective`` (on the exact models) next to
its own schedule's ``solver.exact_objective``, and keeps it as a candidate, so
the returned schedule is never worse than the grid's best; the benchmark uses
the same search on the smooth models as its brute-force baseline.

The stations are coupled only through the smoothness term
w_smooth sum_i |u_i+1 - u_i|^2 / (dt_i T) and the box-shaped rate limits
|u_i+1 - u_i| <= rate dt_i, both separable over (s_t, beta_t, s_d). So the
min over the G previous grid points of ``cost(prev) + transition(prev, next)``
is three one-dimensional min-plus transforms, one axis after the other, and
each station costs G (n_s + n_beta + n_d) operations instead of G^2.

Slip angles are laid out in whole degrees (``np.radians`` of a degree grid),
so the seed paper's regime switches (10 and 80 deg, Sec. II-B) are grid
points, as a user writing the grid in degrees would have them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from planner.schedule.evaluation import grid_evaluation, station_objective, station_penalty
from planner.problem import Interval, Problem

#: (s_t, beta_t, s_d) points of the solver's exact grid search: 10 deg steps of the slip angle
#: over +-90 deg, ~0.14 of slip ratio (1425 points; the free-pivot stage makes ~0.5 s of it).
GRID_SEARCH = (15, 19, 5)
#: Largest slip ratio on the grid (a wheel at s = 1 spins in place) [-].
MAX_GRID_SLIP = 0.95


@dataclass(frozen=True)
class GridSchedule:
    """The best grid schedule: ``u`` (3 x n: s_t, beta_t [rad], s_d) and its objective J (inf: none feasible)."""

    u: np.ndarray
    objective: float
    points: int

    @property
    def found(self) -> bool:
        return bool(np.isfinite(self.objective))


def _axis(iv: Interval, points: int, hi_cap: float = np.inf, degrees: bool = False) -> np.ndarray:
    lo, hi = iv.lo, min(iv.hi, hi_cap)
    if not hi > lo or points < 2:
        return np.array([lo])
    if degrees:
        return np.radians(np.linspace(np.degrees(lo), np.degrees(hi), points))
    return np.linspace(lo, hi, points)


def grid_axes(problem: Problem, shape: tuple[int, int, int] = GRID_SEARCH) -> tuple[np.ndarray, ...]:
    """The (s_t, beta_t, s_d) values of the grid inside the problem's bounds."""
    c = problem.constraints
    return (_axis(c.slip_ratio_t, shape[0], MAX_GRID_SLIP), _axis(c.slip_angle_t, shape[1], degrees=True),
            _axis(c.slip_ratio_d, shape[2], MAX_GRID_SLIP))


def _min_plus(A: np.ndarray, values: np.ndarray, axis: int, weight: float, limit: float):
    """min_j A[.., j, ..] + weight (v_i - v_j)^2 over |v_i - v_j| <= limit along ``axis``: (result, argmin j)."""
    d = values[:, None] - values[None, :]                               # next i x previous j
    P = np.where(np.abs(d) <= limit + 1e-12, weight * d * d, np.inf)
    Am = np.moveaxis(A, axis, -1)                                       # ... x j
    total = Am[..., None, :] + P                                        # ... x i x j
    arg = np.argmin(total, axis=-1)
    best = np.take_along_axis(total, arg[..., None], -1)[..., 0]
    return np.moveaxis(best, -1, axis), np.moveaxis(arg, -1, axis)


@functools.lru_cache(maxsize=32)
def grid_search(problem: Problem, shape: tuple[int, int, int] = GRID_SEARCH, *, exact: bool = True) -> GridSchedule:
    """Best schedule on the grid ``shape`` (see module doc), on the exact (default) or smooth models.

    Cached per (problem, shape, exact): a warm re-solve of the same problem does not repeat it.
    """
    ax = grid_axes(problem, shape)
    S, B, D = np.meshgrid(*ax, indexing="ij")
    grid = np.vstack([S.ravel(), B.ravel(), D.ravel()])
    ev = grid_evaluation(problem, grid, exact=exact)
    n = problem.n_stations
    local = np.where(station_penalty(problem, ev)[None, :] <= 0, station_objective(problem, ev), np.inf)
    local = np.where(np.isfinite(local), local, np.inf).reshape((n,) + S.shape)
    c = problem.constraints
    limits = (c.rate_slip_ratio_t, c.rate_slip_angle_t, c.rate_slip_ratio_d)
    dt = np.diff(problem.t)
    total_time = float(dt.sum()) if n > 1 else 1.0
    cost, back = local[0], []
    for k in range(1, n):
        weight = problem.weights.smoothness / (dt[k - 1] * total_time)
        A, args = cost, {}
        for a in (2, 1, 0):
            A, args[a] = _min_plus(A, ax[a], a, weight, limits[a] * dt[k - 1])
        back.append(args)
        cost = A + local[k]
    idx = np.unravel_index(int(np.argmin(cost)), cost.shape)
    objective = float(cost[idx])
    path = [idx]
    for args in reversed(back):
        i_s, i_b, i_d = path[-1]
        # undo the transforms in reverse order: s_t was minimised last, s_d first
        j_s = args[0][i_s, i_b, i_d]
        j_b = args[1][j_s, i_b, i_d]
        j_d = args[2][j_s, j_b, i_d]
        path.append((j_s, j_b, j_d))
    path.reverse()
    u = np.array([[ax[0][p[0]], ax[1][p[1]], ax[2][p[2]]] for p in path]).T
    return GridSchedule(u, objective, grid.shape[1])


__all__ = ["GRID_SEARCH", "GridSchedule", "grid_axes", "grid_search"]
