"""Starting points of the schedule NLP: exact-grid scores, anchor stations solved alone, the initial x.

A coarse (s_t, beta_t, s_d) grid evaluated on the EXACT models scores every
station (:func:`planner.schedule.evaluation.station_score`); a few anchor stations (one
per distinct target, at most ``MAX_ANCHORS``) are solved alone as one-station
NLPs, the first from its best grid points (the multi-start against poor local
minima), the later ones warm from the previous anchor's solution, with a grid
seed only where another basin scores clearly better; every station starts
from the best anchor solution or the interpolation between anchors. The
coarse-grid schedules (:func:`grid_starts`) are the fallback. See
docs/solver.md ("Starts").
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from planner.schedule.evaluation import evaluate, grid_evaluation, station_score
from planner.schedule.nlp import NLP, SINKAGE_OUTPUTS, Layout
from planner.problem import Problem, Target

_log = logging.getLogger(__name__)

#: Largest number of anchor stations solved alone to start the full NLP.
MAX_ANCHORS = 5
#: Iteration limit of the one-station anchor NLPs (they converge in ~10-30 when feasible).
STATION_MAX_ITER = 150
#: A later anchor re-runs a grid seed of another basin only if the grid point scores this much (relative)
#: better on the exact models than the anchor's warm solution.
BASIN_MARGIN = 0.1


def _grid(iv, points, lo_cap=-np.inf, hi_cap=np.inf):
    """``points`` values across the interval ``iv`` (clipped to the caps)."""
    lo, hi = max(iv.lo, lo_cap), min(iv.hi, hi_cap)
    return np.unique(np.linspace(lo, hi, points)) if hi > lo else np.array([lo])


def coarse_grid(problem: Problem, n_s: int = 7, n_beta: int = 13, n_d: int = 5) -> np.ndarray:
    """Coarse (s_t, beta_t, s_d) grid inside the bounds, 3 x G."""
    c = problem.constraints
    s = _grid(c.slip_ratio_t, n_s, hi_cap=0.9)
    b = _grid(c.slip_angle_t, n_beta)
    d = _grid(c.slip_ratio_d, n_d, hi_cap=0.9)
    S, B, D = np.meshgrid(s, b, d, indexing="ij")
    return np.vstack([S.ravel(), B.ravel(), D.ravel()])


def grid_starts(problem: Problem, grid: np.ndarray, ev: dict, count: int) -> list[np.ndarray]:
    """Up to ``count`` starting schedules (3 x n each) from the exact grid evaluation.

    The first takes each station's best feasible grid point (least violation if
    none is feasible); the others hold the best distinct constant (s, beta, s_d).
    """
    score = station_score(problem, ev)
    starts = [grid[:, np.argmin(score, axis=1)]]
    total = np.argsort(score.sum(axis=0))
    seen = {tuple(np.round(starts[0][:, 0], 6))}
    for j in total:
        if len(starts) >= count:
            break
        pt = tuple(np.round(grid[:, j], 6))
        # distinct in (s_t, beta_t): s_d alone rarely changes the local minimum
        if any(abs(pt[0] - q[0]) < 1e-9 and abs(pt[1] - q[1]) < 1e-9 for q in seen):
            continue
        seen.add(pt)
        starts.append(np.repeat(grid[:, j:j + 1], problem.n_stations, axis=1))
    return starts


def _anchor_stations(problem: Problem) -> list[int]:
    """Stations solved alone to start the full NLP: one per distinct target, at most MAX_ANCHORS."""
    z = np.round(problem.target.z_array(), 9)
    first: dict[bytes, int] = {}
    for k, row in enumerate(z):
        first.setdefault(row.tobytes(), k)
    idx = sorted(first.values())
    if len(idx) > MAX_ANCHORS:
        idx = sorted(set(np.round(np.linspace(0, problem.n_stations - 1, MAX_ANCHORS)).astype(int).tolist()))
    return idx


def station_problem(problem: Problem, k: int) -> Problem:
    """Station ``k`` of ``problem`` alone (no rates, no smoothness): a one-station Problem."""
    t = problem.target
    return dataclasses.replace(problem, name=f"{problem.name}[{k}]", stations=(problem.stations[k],),
                               target=Target(y=t.y, z=(t.z[k],), weight=t.weight, kind=t.kind))


def anchor_problem(problem: Problem) -> Problem:
    """The one-station problem whose NLP structure the anchors are solved with (iterations capped)."""
    sp = station_problem(problem, 0)
    return dataclasses.replace(sp, solver=dataclasses.replace(sp.solver,
                                                              max_iter=min(sp.solver.max_iter, STATION_MAX_ITER)))


def _basin_spread(grid: np.ndarray) -> float:
    """Two steps of the grid's slip angles [rad] (a hair less): points this far apart lie in different basins."""
    betas = np.unique(np.round(grid[1], 12))
    return 2 * float(np.min(np.diff(betas))) - 1e-9 if betas.size > 1 else 0.0


def _other_basins(sp: Problem, score: np.ndarray, grid: np.ndarray, warm: dict, lay: Layout, count: int,
                  spread: float) -> list[int]:
    """Grid points worth a cold one-station run besides the warm anchor solution ``warm``.

    Of the ``count`` best spread points (:func:`_top_points`), those whose slip
    angle lies at least ``spread`` from the warm solution's (another basin of the
    trench model's regimes) and whose exact score beats the warm solution's by
    more than BASIN_MARGIN (relative): the smooth optimum scores a little worse
    on the exact models than grid points next to a regime switch in its own
    basin, so "better at all" would keep nearly every seed.
    """
    top = _top_points(score, grid, count)
    if not warm["ok"]:
        return top
    u = lay.schedule(warm["x"])
    # scored as one-station problems, both (``score`` is the full problem's, in other units)
    sc_all = station_score(sp, grid_evaluation(sp, np.hstack([u, grid[:, top]]), exact=True))[0]
    sc, score = float(sc_all[0]), dict(zip(top, sc_all[1:]))
    return [j for j in top if abs(grid[1, j] - u[1, 0]) >= spread and score[j] < sc - BASIN_MARGIN * abs(sc)]


def _top_points(score: np.ndarray, grid: np.ndarray, count: int) -> list[int]:
    """Indices of the ``count`` best grid points, their slip angles at least two grid steps apart.

    Spread slip angles put the starts in different basins of the trench
    model's regimes (low, intermediate, high angle; seed paper Sec. II-B),
    where the best few points of one basin would all lead to the same local
    minimum. A point scoring exactly like the mirror image (beta -> -beta) of a
    chosen one (a symmetric target) counts as that one.
    """
    spread = _basin_spread(grid)
    out: list[int] = []
    for j in np.argsort(score):
        if len(out) >= count or not np.isfinite(score[j]):
            break
        if any(abs(grid[1, j] - grid[1, i]) < spread for i in out):
            continue
        if any(abs(grid[1, j] + grid[1, i]) < spread and abs(score[j] - score[i]) <= 1e-9 * abs(score[i])
               for i in out):
            continue
        out.append(int(j))
    if len(out) < count:  # fewer basins than starts: fill with the next best distinct points
        for j in np.argsort(score):
            if len(out) >= count or not np.isfinite(score[j]):
                break
            if all(abs(grid[0, j] - grid[0, i]) > 1e-9 or abs(grid[1, j] - grid[1, i]) > 1e-9 for i in out):
                out.append(int(j))
    return out


def anchor_start(problem: Problem, grid: np.ndarray, ev: dict, station_nlp: NLP, progress: bool = False):
    """Multi-start at a few anchor stations alone, then a start for every station (3 x n, or None).

    Each anchor station is solved as a one-station NLP (``station_nlp``: one
    cached structure, a few milliseconds per run): the first from its
    ``multistart`` best exact-grid points; each later one warm from the
    previous anchor's primal-dual solution (the targets change gradually along
    a trench), plus a cold run from those of its ``multistart // 2`` best grid
    points that lie in another slip-angle basin and score clearly better on the
    exact models than the warm solution (:func:`_other_basins`: the guard
    against a basin change along the trench). Every station then starts from
    whichever anchor solution -- or their interpolation along the trench --
    scores best there on the exact models. Returns (start or None, the
    one-station runs).
    """
    score = station_score(problem, ev)
    anchors = _anchor_stations(problem)
    m = max(problem.solver.multistart, 1)
    runs, best = [], []
    lay = station_nlp.layout
    spread = _basin_spread(grid)
    for k in anchors:
        sp = station_problem(problem, k)
        p, bnds = station_nlp.params(sp, tie_break=True), station_nlp.bounds(sp, {})
        cand = []
        if best:
            # warm from the previous anchor's primal-dual point: the targets change gradually
            prev = best[-1][2]
            r = station_nlp.run(prev["x"], p, bnds, station_nlp.warm_start(prev))
            r["full"] = False
            runs.append(r)
            cand.append(r)
            seeds = [grid[:, j:j + 1] for j in _other_basins(sp, score[k], grid, r, lay, max(m // 2, 1), spread)]
        else:
            seeds = [grid[:, j:j + 1] for j in _top_points(score[k], grid, m)]
        for u in seeds:
            r = station_nlp.run(initial_x(sp, lay, u), p, bnds)
            r["full"] = False
            runs.append(r)
            cand.append(r)
        ok = [r for r in cand if r["ok"]]
        if ok:
            # Judge the candidates on the exact models: the smooth objective blurs the
            # regime switches, so the smooth best need not be the exact best.
            U_k = np.array([lay.schedule(r["x"])[:, 0] for r in ok]).T
            sc_k = station_score(sp, grid_evaluation(sp, U_k, exact=True))[0]
            i = int(np.argmin(sc_k))
            best.append((k, U_k[:, i], ok[i]))
    if progress:
        _log.info("  anchors %s: %d one-station runs", anchors, len(runs))
    if not best:
        return None, runs
    xs = problem.x[[k for k, _u, _r in best]]
    U = np.array([u for _, u, _r in best]).T                                # 3 x A
    sc_a = station_score(problem, grid_evaluation(problem, U, exact=True))   # n x A
    choice = U[:, np.argmin(sc_a, axis=1)]
    if len(best) > 1:
        interp = np.vstack([np.interp(problem.x, xs, U[i]) for i in range(3)])
        sc_i = station_score(problem, evaluate(problem, *interp, exact=True))  # n
        use = sc_i < np.min(sc_a, axis=1)
        choice[:, use] = interp[:, use]
    return choice, runs


def initial_x(problem: Problem, layout: Layout, u: np.ndarray, soil_inputs: tuple[str, ...] = ()) -> np.ndarray:
    """NLP start (scaled x) from a 3 x n schedule u: sinkages from the loads on the smooth model.

    ``soil_inputs``: as :func:`planner.schedule.evaluation.evaluate`.
    """
    ev = evaluate(problem, u[0], u[1], u[2], exact=False, soil_inputs=soil_inputs)
    r = problem.rover.wheel.radius
    z = {v: np.nan_to_num(ev[SINKAGE_OUTPUTS[v]], nan=0.3 * r) for v in layout.sinkages}
    if problem.sinkage_mode == "fixed":
        z["z_t"] = np.full(problem.n_stations, problem.fixed_sinkage)
    return layout.x(u, [z[v] for v in layout.sinkages])


__all__ = ["MAX_ANCHORS", "STATION_MAX_ITER", "coarse_grid", "grid_starts", "station_problem", "anchor_problem",
           "anchor_start", "initial_x"]
