"""Schedule solver: (s_t, beta_t, s_d) per station that digs the target trench without losing traction.

``ScheduleSolver.solve`` in five steps: the starts (:mod:`planner.schedule.starts`),
the NLP solves from them (:mod:`planner.schedule.nlp`), the exact-model back-off, the
sharpness continuation against the exact grid search
(:mod:`planner.schedule.grid_search`), and the classification of the outcome
(:mod:`planner.schedule.verify`, and :mod:`planner.schedule.diagnosis` when there is no
solution), after the schedule of a symmetric problem is given its canonical
sign (:func:`canonical_sign`). Formulation, starts, back-off, continuation and the measured
costs: docs/solver.md.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from dynamics.branching import SHARPNESS_MAX
from planner.problem import Problem
from planner.result import Result, SolverStats, WarmStart
from planner.schedule.diagnosis import failure, fine_grid, precheck, station_limits
from planner.schedule.evaluation import grid_evaluation, profile_errors, station_penalty
from planner.schedule.grid_search import grid_search
from planner.schedule.nlp import build_nlp, nlp_options, schedule_objective, structure_key
from planner.schedule.result_assembly import assemble_result
from planner.schedule.starts import STATION_MAX_ITER, anchor_problem, anchor_start, coarse_grid, grid_starts, initial_x
from planner.schedule.verify import VerificationReport, verify

_log = logging.getLogger(__name__)

#: Exact-model back-off rounds after the first solve.
BACKOFF_ROUNDS = 3
#: Groups the back-off can tighten in the NLP (the others it cannot fix).
BACKOFF_GROUPS = ("traction", "lateral", "torque", "sinkage")
#: Sharpness continuation: after the solve at ``solver.sharpness`` the NLP is re-solved warm at
#: twice the sharpness, again and again up to the largest sharpness a spec may ask for
#: (dynamics.branching.SHARPNESS_MAX: blends ~1 deg / 1000 wide).
MAX_SHARPNESS = SHARPNESS_MAX
#: The continuation stops at the first level that does not lower the best verified exact objective
#: by at least this fraction (or whose IPOPT run fails).
CONTINUATION_RTOL = 1e-3
#: A schedule and its mirror image (beta_t -> -beta_t) are taken to score the same when their exact
#: objectives agree to this fraction. A symmetric problem's two images differ by rounding only (testbed
#: 3e-15, ~1e-13 at most seen); the asymmetric shipped specs by factors (polyline 7.9, cable-trench 39),
#: and a mirror within 1e-9 would cost far less than IPOPT's own tolerance leaves undetermined (the
#: regression goldens compare objectives to 1e-6).
MIRROR_RTOL = 1e-9
#: Slip angles within this [rad] of zero carry no sign (rounding of an unbroken symmetry, e.g. k10-rear's
#: +-3e-15 deg); 1e-9 rad is far above rounding and far below anything a schedule resolves (1e-7 rad).
BETA_ZERO = 1e-9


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
        p = self.nlp.params(problem, tie_break=True)
        bnds = self.nlp.bounds(problem, {})
        s0 = float(problem.solver.sharpness)
        runs = []
        if warm_start is not None and warm_start.structure == self.key.tag and len(warm_start.x) == len(bnds[0]):
            # a warm start from a continuation level restarts at that level's NLP
            level = s0 if warm_start.sharpness is None else float(warm_start.sharpness)
            runs.append(_at(self.nlp.run(np.asarray(warm_start.x), self.nlp.params(problem, level), bnds, warm_start),
                            level))
        if not runs or not runs[-1]["ok"]:
            starts, anchored, anchor_runs, certificate = self._starts(problem, progress)
            runs += anchor_runs
            if certificate is not None:
                return self._infeasible(problem, certificate, runs, t0)
            runs += [_at(r, s0) for r in self._solve_from(problem, p, bnds, starts, anchored, progress, done=len(runs),
                                                          rough=s0 < MAX_SHARPNESS)]
        n_runs = len(runs)
        one_station = sum(r["iter"] for r in runs if not r.get("full", True))
        full = sum(r["iter"] for r in runs if r.get("full", True))
        best = _best([r for r in runs if r.get("full", True)])
        best, report, backoff_runs = self._back_off(problem, best)
        best, report, more_runs = self._continuation(problem, best, report, progress)
        best, report, polish_runs = self._polish(problem, best, report, p)
        more_runs = backoff_runs + more_runs + polish_runs
        u = self.nlp.layout.schedule(best["x"])
        exact_objective = schedule_objective(problem, *u, exact=True)["objective"]
        grid = grid_search(problem)
        source = "nlp"
        if best["ok"] and report.passed and grid.found and grid.objective < exact_objective:
            best, report, exact_objective, source, runs_g = self._grid_candidates(problem, grid, best, report,
                                                                                  exact_objective)
            more_runs += runs_g
            u = grid.u if source == "grid-search" else self.nlp.layout.schedule(best["x"])
        u, best, report, exact_objective = canonical_sign(problem, self.nlp.layout, u, best, report, exact_objective)
        refinement = sum(r["iter"] for r in more_runs)
        stats = SolverStats(iterations=one_station + full + refinement, return_status=best["status"],
                            wall_time=time.perf_counter() - t0, objective=best["f"],
                            multistart_runs=n_runs + len(more_runs), exact_objective=exact_objective,
                            grid_exact_objective=grid.objective,
                            sharpness=best["sharpness"] if source == "nlp" else math.nan, schedule_source=source,
                            iterations_one_station=one_station, iterations_full=full,
                            iterations_refinement=refinement)
        status, msg = _classify(problem, best, report, rounds=len(backoff_runs))
        status, msg = _target_reached(problem, status, msg, report)
        if source == "grid-search":
            msg += "; schedule from the exact grid search (better on the exact models than the NLP's)"
        warm = self.nlp.warm_start(best)
        warm.sharpness = best["sharpness"] if best["sharpness"] != s0 else None
        return assemble_result(problem, status, msg, u, report, stats, warm)

    def _continuation(self, problem: Problem, best: dict, report: VerificationReport, progress: bool):
        """Sharpness continuation: re-solve warm at doubling sharpness, keep the best verified schedule.

        The smooth model blends each regime switch of the trench model over
        ~1 deg / sharpness (dynamics.branching), so its optimum can sit on the
        wrong side of a switch the exact optimum lies against (the testbed: the
        10 deg low-angle case of the seed paper, Sec. II-B). Each level starts
        from the previous level's primal-dual point, so it moves the schedule
        only as far as the sharper blend asks. Every level is verified on the
        exact models; the schedule of least exact objective among the verified
        ones is returned. Stops at MAX_SHARPNESS, at a failed IPOPT run (a
        level gets at most planner.schedule.nlp.LEVEL_MAX_ITER iterations), or at the
        first level that does not improve the best verified exact objective by
        CONTINUATION_RTOL (relative).

        Returns (best run, its verification, the continuation's runs).
        """
        runs: list[dict] = []
        if not best["ok"]:
            return best, report, runs
        record = self._exact_objective(problem, best["x"]) if report.passed else math.inf
        current, level = best, best["sharpness"]
        bnds = self.nlp.bounds(problem, {})
        while level < MAX_SHARPNESS:
            level = min(2 * level, MAX_SHARPNESS)
            r = _at(self.nlp.run(current["x"], self.nlp.params(problem, level), bnds, self.nlp.warm_start(current),
                                 level=True), level)
            runs.append(r)
            if not r["ok"]:
                break
            rep = self._verify(problem, r["x"])
            jx = self._exact_objective(problem, r["x"]) if rep.passed else math.inf
            if progress:
                _log.info("  sharpness %g: %s iterations, exact objective %.6g", level, r["iter"], jx)
            improved = jx < record - CONTINUATION_RTOL * abs(record) if math.isfinite(record) else math.isfinite(jx)
            if jx < record:
                record, best, report = jx, r, rep
            if not improved:
                break
            current = r
        return best, report, runs

    def _polish(self, problem: Problem, best: dict, report: VerificationReport, p):
        """A stepping-stone run (the rough first run) that stayed the best: re-solved warm to ``solver.tol``.

        ``p``: the parameters it was solved with. The re-solve replaces it if IPOPT succeeds and the
        exact verification does not get worse (passed stays passed). Returns (run, verification, runs).
        """
        if not best.get("rough"):
            return best, report, []
        r = _at(self.nlp.run(best["x"], p, self.nlp.bounds(problem, {}), self.nlp.warm_start(best)), best["sharpness"])
        if r["ok"]:
            rep = self._verify(problem, r["x"])
            if rep.passed or not report.passed:
                return r, rep, [r]
        return best, report, [r]

    def _grid_candidates(self, problem: Problem, grid, best: dict, report: VerificationReport, exact_objective: float):
        """When the exact grid search beat the NLP: its schedule, and the NLP at MAX_SHARPNESS started there.

        The grid's schedule is a start in another basin (found on the exact models
        with the rate coupling), and the sharpest NLP refines it without leaving
        that basin. Returns the best verified of the three (the NLP's result, the
        refined and the raw grid schedule): (run, verification, exact objective,
        source, the refinement's runs).
        """
        x0 = initial_x(problem, self.nlp.layout, grid.u)
        bnds = self.nlp.bounds(problem, {})
        near = WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), self.key.tag)
        r = _at(self.nlp.run(x0, self.nlp.params(problem, MAX_SHARPNESS), bnds, near), MAX_SHARPNESS)
        source = "nlp"
        if r["ok"]:
            rep = self._verify(problem, r["x"])
            jx = self._exact_objective(problem, r["x"])
            if rep.passed and jx < exact_objective:
                best, report, exact_objective = r, rep, jx
        if grid.objective < exact_objective:
            grid_report = verify(problem, *grid.u)
            if grid_report.passed:
                best = dict(best, x=x0, lam_x=np.zeros(len(x0)), lam_g=np.zeros(len(bnds[2])), f=math.nan,
                            sharpness=float(problem.solver.sharpness))
                report, exact_objective, source = grid_report, grid.objective, "grid-search"
        return best, report, exact_objective, source, [r]

    def _exact_objective(self, problem: Problem, x) -> float:
        return schedule_objective(problem, *self.nlp.layout.schedule(x), exact=True)["objective"]

    # -- the steps -------------------------------------------------------------------
    def _starts(self, problem: Problem, progress: bool):
        """(starts, whether the first is the anchor start, the one-station runs, infeasibility certificate).

        The anchor start first; the coarse-grid schedules only if it fails. When no
        anchor station can be solved alone, the fine exact grid may certify
        infeasibility (:mod:`planner.schedule.diagnosis`): the certificate is then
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
                    progress: bool, done: int = 0, rough: bool = False) -> list[dict]:
        """Full NLP runs from the starts in turn, until one succeeds (``done``: runs before them, for progress).

        ``rough``: the run from the anchor start is a stepping stone that may stop early near a
        minimum (planner.schedule.nlp.ROUGH_TOL; a sharpness continuation follows, :meth:`_polish` finishes
        it if it stays the best).
        """
        runs = []
        for i, u in enumerate(starts):
            x0 = initial_x(problem, self.nlp.layout, u)
            if i == 0 and anchored:
                # The anchor start is near-optimal: start IPOPT close to the barrier's end
                # (warm-start mode, small mu) rather than pushing it into the interior.
                near = WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), self.key.tag)
                r = self.nlp.run(x0, p, bnds, near, rough=rough)
                if r["rough"] and not r["convex"]:
                    # stopped where the Hessian needed regularisation (a saddle or a plateau, not
                    # near a minimum): solve on from there to solver.tol
                    done_iter = r["iter"]
                    r = self.nlp.run(r["x"], p, bnds, self.nlp.warm_start(r))
                    r["iter"] += done_iter
                runs.append(r)
            else:
                runs.append(self.nlp.run(x0, p, bnds))
            runs[-1]["full"] = True
            if progress:
                _log.info("  start %d: %s f = %.6g", done + i + 1, runs[-1]["status"], runs[-1]["f"])
            if runs[-1]["ok"]:
                break
        return runs

    def _back_off(self, problem: Problem, best: dict) -> tuple[dict, VerificationReport, list[dict]]:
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
            level = best["sharpness"]
            r = _at(self.nlp.run(best["x"], self.nlp.params(problem, level), self.nlp.bounds(problem, backoff),
                                 self.nlp.warm_start(best)), level)
            runs.append(r)
            if not r["ok"]:
                break
            best = r
            report = self._verify(problem, best["x"])
        return best, report, runs

    def _infeasible(self, problem: Problem, certificate, runs: list[dict], t0: float) -> Result:
        limits, u = certificate
        stats = SolverStats(sum(r["iter"] for r in runs), runs[-1]["status"] if runs else "not-run",
                            time.perf_counter() - t0, math.nan, len(runs),
                            exact_objective=schedule_objective(problem, *u, exact=True)["objective"],
                            grid_exact_objective=grid_search(problem).objective, schedule_source="diagnosis",
                            iterations_one_station=sum(r["iter"] for r in runs if not r.get("full", True)),
                            iterations_full=sum(r["iter"] for r in runs if r.get("full", True)))
        return assemble_result(problem, "infeasible", "; ".join(limits), u, verify(problem, *u), stats)

    def _verify(self, problem, x) -> VerificationReport:
        return verify(problem, *self.nlp.layout.schedule(x))


def canonical_sign(problem: Problem, layout, u: np.ndarray, best: dict, report: VerificationReport,
                   exact_objective: float):
    """The schedule's mirror image (beta_t -> -beta_t) if it is an equal optimum of the other sign.

    A target symmetric about the trench axis, dug by a layout that does not break the symmetry, has
    two optima, beta and -beta, and rounding (so the machine) picks which one the solver reaches. The
    reported sign is made canonical: non-negative, judged by the sum of beta_t over the stations (the
    mean slip angle: stations at beta ~ 0 do not sway it), and where that is zero within BETA_ZERO per
    station by the first station whose |beta_t| exceeds BETA_ZERO; a schedule with no such station is
    its own mirror and is kept. Symmetry is checked, never assumed: the mirror must lie within the
    slip-angle bounds, score the same exact objective to MIRROR_RTOL and pass (or fail) the exact
    verification as the schedule does. Then the mirror is returned with its own verification and
    exact objective, and ``best`` with the mirrored primal-dual point for the warm start: the beta_t
    row of x, its bound multipliers and the multipliers of its rate rows (odd in beta_t) negated; the
    per-station rows (traction, lateral margin, torques, load residuals) are even in beta_t on a
    symmetric problem and keep theirs. One exact objective and one verification, only for a schedule
    of negative sign.

    Returns (u, best, report, exact_objective), the given ones when the mirror is not reported.
    """
    beta = np.asarray(u[1], dtype=float)
    key = np.concatenate([[beta.sum() / len(beta)], beta])
    signed = key[np.abs(key) > BETA_ZERO]
    c = problem.constraints.slip_angle_t
    if not (len(signed) and signed[0] < 0 and np.all((c.lo <= -beta) & (-beta <= c.hi))):
        return u, best, report, exact_objective
    mirror = np.vstack([u[0], -beta, u[2]])
    f = schedule_objective(problem, *mirror, exact=True)["objective"]
    if not abs(f - exact_objective) <= MIRROR_RTOL * abs(exact_objective):
        return u, best, report, exact_objective
    mirror_report = verify(problem, *mirror)
    if mirror_report.passed != report.passed:
        return u, best, report, exact_objective
    n = layout.n
    ix = layout.schedule(np.arange(len(best["x"])))[1]  # where beta_t sits in x (and lam_x)
    x, lam_x, lam_g = (np.array(best[k], dtype=float) for k in ("x", "lam_x", "lam_g"))
    x[ix], lam_x[ix] = -x[ix], -lam_x[ix]
    rate = len(layout.rows) * n + np.arange(3 * (n - 1)).reshape(n - 1, 3).T[1]  # beta_t rate rows in g
    lam_g[rate] = -lam_g[rate]
    return mirror, dict(best, x=x, lam_x=lam_x, lam_g=lam_g), mirror_report, f


def _at(run: dict, sharpness: float) -> dict:
    """Tag an NLP run with the sharpness of the NLP that made it."""
    run["sharpness"] = sharpness
    return run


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


def _target_reached(problem: Problem, status: str, message: str, report: VerificationReport) -> tuple[str, str]:
    """A verified schedule whose trench misses the target by more than ``target.tolerance`` is not a success.

    RMS profile error (exact model) at the worst station against the tolerance;
    every other status is kept.
    """
    if status != "success":
        return status, message
    err = profile_errors(problem, report.evaluation["z"])
    k = int(np.argmax(err))
    tol = problem.target.rms_tolerance
    if not err[k] > tol:
        return status, message
    which = ("target.tolerance" if problem.target.tolerance is not None
             else f"the default tolerance, a third of its {problem.target.relief[1]},")
    return "target-not-reached", (
        f"target: RMS profile error {err[k] * 1e3:.3g} mm at station {k} (x = {problem.x[k]:.3g} m) > {which} "
        f"{tol * 1e3:.3g} mm ({int(np.sum(err > tol))} of {len(err)} stations); the schedule itself holds every "
        f"constraint on the exact models")


def solve(problem: Problem, *, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
    """Solve one schedule problem (the solver for its structure is built once and cached)."""
    return ScheduleSolver(problem).solve(problem, warm_start=warm_start, progress=progress)


__all__ = ["ScheduleSolver", "solve", "canonical_sign", "MIRROR_RTOL", "BETA_ZERO", "BACKOFF_ROUNDS"]
