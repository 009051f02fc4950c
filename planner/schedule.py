"""Schedule solver: (s_t, beta_t, s_d) per station that digs the target trench without losing traction.

``ScheduleSolver.solve`` in four steps: the starts (:mod:`planner.starts`),
the NLP solves from them (:mod:`planner.nlp`), the exact-model back-off, and
the classification of the outcome (:mod:`planner.verify`, and
:mod:`planner.diagnosis` when there is no solution). Formulation, starts,
back-off and the measured costs: docs/solver.md.

Also re-exported here for scripts and notebooks: the objective re-evaluation
(:func:`schedule_objective`), the grid helpers of the starts and the
per-station scores (:mod:`planner.evaluation`).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from planner.diagnosis import failure, fine_grid, precheck, station_limits
from planner.evaluation import grid_evaluation, station_objective, station_penalty
from planner.nlp import (Z_SCALE, StructureKey, build_nlp, nlp_options, objective_terms_function, schedule_objective,
                         structure_key)
from planner.problem import Problem
from planner.result import Result, SolverStats, WarmStart
from planner.result_assembly import assemble_result
from planner.starts import STATION_MAX_ITER, anchor_problem, anchor_start, coarse_grid, grid_starts, initial_x
from planner.verify import VerificationReport, verify

#: Exact-model back-off rounds after the first solve.
BACKOFF_ROUNDS = 3
#: Groups the back-off can tighten in the NLP (the others it cannot fix).
BACKOFF_GROUPS = ("traction", "lateral", "torque", "sinkage")


class ScheduleSolver:
    """Reusable schedule solver for one problem structure (built once, solves many)."""

    def __init__(self, problem: Problem):
        self.key = structure_key(problem)
        self.nlp = build_nlp(self.key, nlp_options(problem))
        # The one-station NLP of the anchor multi-start belongs to the structure too.
        if problem.n_stations == 1 and problem.solver.max_iter <= STATION_MAX_ITER:
            self.station_nlp = self.nlp
        else:
            sp = anchor_problem(problem)
            self.station_nlp = build_nlp(structure_key(sp), nlp_options(sp))

    def solve(self, problem: Problem, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
        """Solve ``problem`` (same structure as the one this solver was built for)."""
        if structure_key(problem) != self.key:
            raise ValueError("problem structure differs from the one this ScheduleSolver was built for")
        t0 = time.perf_counter()
        pre = precheck(problem)
        if pre:
            return assemble_result(problem, "infeasible", pre, None, None, SolverStats(0, "not-run", 0.0, math.nan, 0))
        p = self.nlp.params(problem)
        bnds = self.nlp.bounds(problem, {})
        runs = []
        if warm_start is not None and warm_start.structure == self.key.tag and len(warm_start.x) == len(bnds[0]):
            runs.append(self.nlp.run(np.asarray(warm_start.x), p, bnds, warm_start))
        if not runs or not runs[-1]["ok"]:
            starts, anchored, anchor_runs, certificate = self._starts(problem, progress)
            runs += anchor_runs
            if certificate is not None:
                return self._infeasible(problem, certificate, runs, t0)
            runs += self._solve_from(problem, p, bnds, starts, anchored, progress, done=len(runs))
        iters, n_runs = sum(r["iter"] for r in runs), len(runs)
        best = _best([r for r in runs if r.get("full", True)])
        best, report, backoff_runs = self._back_off(problem, p, best)
        iters += sum(r["iter"] for r in backoff_runs)
        stats = SolverStats(iterations=iters, return_status=best["status"], wall_time=time.perf_counter() - t0,
                            objective=best["f"], multistart_runs=n_runs + len(backoff_runs))
        status, msg = _classify(problem, best, report, rounds=len(backoff_runs))
        return assemble_result(problem, status, msg, self.nlp.layout.schedule(best["x"]), report, stats,
                               self.nlp.warm_start(best))

    # -- the steps -------------------------------------------------------------------
    def _starts(self, problem: Problem, progress: bool):
        """(starts, whether the first is the anchor start, the one-station runs, infeasibility certificate).

        The anchor start first; the coarse-grid schedules only if it fails. When no
        anchor station can be solved alone, the fine exact grid may certify
        infeasibility (:mod:`planner.diagnosis`): the certificate is then
        (limits, the least violating constant schedule).
        """
        grid = coarse_grid(problem)
        ev = grid_evaluation(problem, grid, exact=True)
        u0, anchor_runs = anchor_start(problem, grid, ev, self.station_nlp, progress)
        if u0 is None:
            fine, ev_f = fine_grid(problem)
            limits = station_limits(problem, fine, ev_f)
            if limits:
                j = int(np.argmin(station_penalty(problem, ev_f)))
                return [], False, anchor_runs, (limits, np.repeat(fine[:, j:j + 1], problem.n_stations, axis=1))
        starts = ([u0] if u0 is not None else []) + grid_starts(problem, grid, ev, max(problem.solver.multistart, 1))
        return starts, u0 is not None, anchor_runs, None

    def _solve_from(self, problem: Problem, p, bnds, starts: list[np.ndarray], anchored: bool,
                    progress: bool, done: int = 0) -> list[dict]:
        """Full NLP runs from the starts in turn, until one succeeds (``done``: runs before them, for progress)."""
        runs = []
        for i, u in enumerate(starts):
            x0 = initial_x(problem, self.nlp.layout, u)
            if i == 0 and anchored:
                # The anchor start is near-optimal: start IPOPT close to the barrier's end
                # (warm-start mode, small mu) rather than pushing it into the interior.
                near = WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), self.key.tag)
                runs.append(self.nlp.run(x0, p, bnds, near))
            else:
                runs.append(self.nlp.run(x0, p, bnds))
            runs[-1]["full"] = True
            if progress:
                print(f"  start {done + i + 1}: {runs[-1]['status']} f = {runs[-1]['f']:.6g}", file=sys.stderr, flush=True)
            if runs[-1]["ok"]:
                break
        return runs

    def _back_off(self, problem: Problem, p, best: dict) -> tuple[dict, VerificationReport, list[dict]]:
        """Exact-model back-off: tighten what the exact models found short by it + 2 tol, re-solve warm.

        Returns the best run, its exact verification and the back-off runs.
        """
        report = self._verify(problem, best["x"])
        backoff: dict[str, np.ndarray] = {}
        runs: list[dict] = []
        while best["ok"] and not report.passed and len(runs) < BACKOFF_ROUNDS and _backoff_can_help(report):
            tol = report.tolerance
            for g in BACKOFF_GROUPS:
                extra = report.violations[g] + (2 * tol if g != "sinkage" else 2e-5) * (report.violations[g] > 0)
                backoff[g] = backoff.get(g, np.zeros(problem.n_stations)) + extra
            r = self.nlp.run(best["x"], p, self.nlp.bounds(problem, backoff), self.nlp.warm_start(best))
            runs.append(r)
            if not r["ok"]:
                break
            best = r
            report = self._verify(problem, best["x"])
        return best, report, runs

    def _infeasible(self, problem: Problem, certificate, runs: list[dict], t0: float) -> Result:
        limits, u = certificate
        stats = SolverStats(sum(r["iter"] for r in runs), runs[-1]["status"] if runs else "not-run",
                            time.perf_counter() - t0, math.nan, len(runs))
        return assemble_result(problem, "infeasible", "; ".join(limits), u, verify(problem, *u), stats)

    def _verify(self, problem, x) -> VerificationReport:
        return verify(problem, *self.nlp.layout.schedule(x))


def _best(runs: list[dict]) -> dict:
    """The successful run of least objective, else the run of least finite objective."""
    ok = [r for r in runs if r["ok"]]
    if ok:
        return min(ok, key=lambda r: r["f"])
    return min(runs, key=lambda r: r["f"] if np.isfinite(r["f"]) else np.inf)


def _backoff_can_help(report: VerificationReport) -> bool:
    g = report.groups
    return all(g[k] <= report.tolerance for k in g if k not in BACKOFF_GROUPS) and np.all(
        [np.all(np.isfinite(report.violations[k])) for k in BACKOFF_GROUPS])


def _classify(problem: Problem, best: dict, report: VerificationReport, rounds: int) -> tuple[str, str]:
    """(status, message) of the final run: verified, failed verification, or why IPOPT did not succeed."""
    if best["ok"] and report.passed:
        msg = report.message()
        return "success", msg + (f" after {rounds} back-off round(s)" if rounds else "")
    if best["ok"]:
        return "verification-failed", report.message()
    return failure(problem, best["status"], best["iter"], report)


def solve(problem: Problem, *, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
    """Solve one schedule problem (the solver for its structure is built once and cached)."""
    return ScheduleSolver(problem).solve(problem, warm_start=warm_start, progress=progress)


__all__ = ["ScheduleSolver", "solve", "WarmStart", "StructureKey", "structure_key", "coarse_grid",
           "grid_evaluation", "station_objective", "schedule_objective", "objective_terms_function", "station_penalty",
           "station_limits", "Z_SCALE", "BACKOFF_ROUNDS"]
