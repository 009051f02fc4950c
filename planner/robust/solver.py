"""Robust schedule solver: one schedule verified on every soil scenario of ``problem.robust``.

:class:`RobustSolver` is a :class:`planner.schedule.ScheduleSolver` whose NLP is the robust
one (:mod:`planner.robust.nlp`) and whose verification is every scenario's, so the exact-model
back-off, the sharpness continuation and the polish are the single-pass solver's own. It starts
from the schedule the single-pass solver finds on the spec's soil alone (the "nominal"
schedule, also judged on every scenario for the report), then from the exact coarse grid.
There is no exact grid search here: its dynamic programme is separable over stations, the
worst scenario's objective is not. Success needs every scenario verified and within the
target tolerance. docs/robust.md.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
import time

import numpy as np

from dynamics.params import DEG
from planner.problem import Problem
from planner.result import Result, RobustSummary, ScenarioOutcome, SolverStats, WarmStart
from planner.robust.nlp import RobustKey, build_robust_nlp, robust_key
from planner.schedule.diagnosis import precheck
from planner.schedule.evaluation import grid_evaluation, profile_errors
from planner.schedule.nlp import Z_SCALE, Layout, nlp_options, schedule_objective
from planner.schedule.result_assembly import assemble_result
from planner.schedule.solver import ScheduleSolver, _at, _best, _classify
from planner.schedule.starts import coarse_grid, grid_starts, initial_x
from planner.schedule.verify import VerificationReport, verify

_log = logging.getLogger(__name__)


def scenario_problem(problem: Problem, j: int) -> Problem:
    """Scenario ``j`` of a robust problem as a single-soil problem (its soil, the rest the spec's)."""
    sc = problem.robust.scenarios[j]
    return dataclasses.replace(problem.nominal, soil=sc.soil, name=f"{problem.name}[{sc.name}]")


class RobustReport(VerificationReport):
    """Every scenario's exact verification; ``violations`` are scenarios x stations, ``evaluation`` the spec's soil's."""

    def __init__(self, names: list[str], reports: list[VerificationReport], nominal: VerificationReport):
        super().__init__(reports[0].tolerance, nominal.evaluation,
                         {g: np.vstack([r.violations[g] for r in reports]) for g in reports[0].violations})
        self.names, self.reports = names, reports

    def message(self) -> str:
        if self.passed:
            return (f"all constraint groups hold on the exact models on all {len(self.reports)} soils (worst "
                    f"violation {self.worst_violation:.3g} <= tolerance {self.tolerance:g})")
        j = int(np.argmax([r.worst_violation for r in self.reports]))
        failing = sum(not r.passed for r in self.reports)
        return f"soil {self.names[j]} ({failing} of {len(self.reports)} fail): {self.reports[j].message()}"


class RobustSolver(ScheduleSolver):
    """Reusable robust solver for one structure (the scenarios' soils are parameters: one build serves them all)."""

    def __init__(self, problem: Problem, soil_inputs: tuple[str, ...] | None = None):
        """``soil_inputs``: the soil fields that are NLP parameters (default: those the scenarios differ in);
        a solver built with more serves every problem whose scenarios differ only in them."""
        if problem.robust is None:
            raise ValueError("RobustSolver needs a problem with robust scenarios (problem.robust)")
        self.key: RobustKey = robust_key(problem, soil_inputs)
        self.nlp = build_robust_nlp(self.key, nlp_options(problem))
        self.plain = ScheduleSolver(problem.nominal)

    def solve(self, problem: Problem, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
        """Solve ``problem`` (same structure as the one this solver was built for) on all its scenarios."""
        if robust_key(problem, self.key.soil_inputs) != self.key:
            raise ValueError("problem structure differs from the one this RobustSolver was built for")
        t0 = time.perf_counter()
        pre = precheck(problem)
        if pre:
            return assemble_result(problem.nominal, "infeasible", pre, None, None,
                                   SolverStats(0, "not-run", 0.0, math.nan, 0))
        nominal = self.plain.solve(problem.nominal, progress=progress)
        u_nominal = schedule_rows(nominal)
        p = self.nlp.params(problem, tie_break=True)
        bnds = self.nlp.bounds(problem, {})
        s0 = float(problem.solver.sharpness)
        runs: list[dict] = []
        if warm_start is not None and warm_start.structure == self.key.tag and len(warm_start.x) == len(bnds[0]):
            level = s0 if warm_start.sharpness is None else float(warm_start.sharpness)
            runs.append(_at(self.nlp.run(np.asarray(warm_start.x), self.nlp.params(problem, level), bnds, warm_start),
                            level))
        if not runs or not runs[-1]["ok"]:
            runs += [_at(r, s0) for r in self._solve_starts(problem, p, bnds, u_nominal, progress)]
        best = _best(runs)
        best, report, backoff_runs = self._back_off(problem, best)
        best, report, more_runs = self._continuation(problem, best, report, progress)
        best, report, polish_runs = self._polish(problem, best, report, p)
        more_runs = backoff_runs + more_runs + polish_runs
        u = self.nlp.layout.schedule(best["x"])
        objectives = self._scenario_objectives(problem, u)
        exact_objective = _combine(problem, objectives)
        refinement = sum(r["iter"] for r in more_runs)
        full = sum(r["iter"] for r in runs)
        stats = SolverStats(iterations=full + refinement + nominal.solver.iterations, return_status=best["status"],
                            wall_time=time.perf_counter() - t0, objective=best["f"],
                            multistart_runs=len(runs) + len(more_runs), exact_objective=exact_objective,
                            grid_exact_objective=math.nan, sharpness=best["sharpness"], schedule_source="nlp",
                            iterations_one_station=nominal.solver.iterations, iterations_full=full,
                            iterations_refinement=refinement)
        status, msg = _classify(problem, best, report, rounds=len(backoff_runs))
        outcomes = self._outcomes(problem, u, report, objectives, u_nominal)
        if status == "success" and any(o.status == "target-not-reached" for o in outcomes):
            miss = [o for o in outcomes if o.status == "target-not-reached"]
            worst = max(miss, key=lambda o: o.rms_error)
            status = "target-not-reached"
            msg = (f"target: RMS profile error {worst.rms_error * 1e3:.3g} mm on soil {worst.name} > "
                   f"{problem.target.rms_tolerance * 1e3:.3g} mm ({len(miss)} of {len(outcomes)} soils miss it); "
                   f"the schedule holds every constraint on every soil")
        warm = self.nlp.warm_start(best)
        warm.sharpness = best["sharpness"] if best["sharpness"] != s0 else None
        result = assemble_result(problem, status, msg, u, report, stats, warm)
        result.robust = RobustSummary(
            objective=problem.robust.objective, scenarios=outcomes, soil_inputs=list(self.key.soil_inputs),
            nominal_schedule={} if u_nominal is None else
            {"s_t": u_nominal[0].tolist(), "beta_t_deg": (u_nominal[1] / DEG).tolist(), "s_d": u_nominal[2].tolist()})
        return result

    # -- the steps -------------------------------------------------------------------
    def _solve_starts(self, problem: Problem, p, bnds, u_nominal, progress: bool) -> list[dict]:
        """Runs from the nominal schedule (warm-start mode, as the anchor start), then the coarse-grid starts."""
        def fallback():  # the coarse-grid schedules, only if the nominal start fails
            grid = coarse_grid(problem)
            yield from grid_starts(problem.nominal, grid, grid_evaluation(problem.nominal, grid, exact=True),
                                   max(problem.solver.multistart, 1))

        starts = itertools.chain([] if u_nominal is None else [u_nominal], fallback())
        runs = []
        for i, u in enumerate(starts):
            x0 = self.initial_x(problem, u)
            near = (WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), self.key.tag)
                    if i == 0 and u_nominal is not None else None)
            runs.append(self.nlp.run(x0, p, bnds, near))
            if progress:
                _log.info("  robust start %d: %s f = %.6g", i + 1, runs[-1]["status"], runs[-1]["f"])
            if runs[-1]["ok"]:
                break
        return runs

    def initial_x(self, problem: Problem, u: np.ndarray) -> np.ndarray:
        """NLP start from a schedule u (3 x n): each scenario's sinkages from its loads (smooth model), tau its worst J."""
        lay = self.nlp.layout
        plain = Layout(lay.n, lay.ny, lay.free_pivot, lay.sinkage_mode)
        blocks = []
        for j in range(lay.scenarios):
            xj = initial_x(scenario_problem(problem, j), plain, u, self.key.soil_inputs).reshape(lay.n, plain.nv).T
            blocks.append(list(xj[3:] * Z_SCALE))
        x0 = lay.x(u, blocks)
        if lay.epigraph:
            x0[-1] = float(np.max(np.asarray(self.nlp.objectives(x0, self.nlp.params(problem, tie_break=True)))))
        return x0

    def _verify(self, problem: Problem, x) -> RobustReport:
        return robust_verify(problem, self.nlp.layout.schedule(x), self.key.soil_inputs)

    def _exact_objective(self, problem: Problem, x) -> float:
        return _combine(problem, self._scenario_objectives(problem, self.nlp.layout.schedule(x)))

    def _scenario_objectives(self, problem: Problem, u: np.ndarray) -> np.ndarray:
        return np.array([schedule_objective(scenario_problem(problem, j), *u, exact=True,
                                            soil_inputs=self.key.soil_inputs)["objective"]
                         for j in range(len(problem.robust.scenarios))])

    def _outcomes(self, problem: Problem, u, report: RobustReport, objectives, u_nominal) -> list[ScenarioOutcome]:
        out = []
        for j, (sc, rep) in enumerate(zip(problem.robust.scenarios, report.reports)):
            pj = scenario_problem(problem, j)
            err, margin = errors_and_margin(pj, rep)
            status = ("verification-failed" if not rep.passed else
                      "target-not-reached" if err > problem.target.rms_tolerance else "success")
            msg = rep.message() if status != "target-not-reached" else (
                f"RMS profile error {err * 1e3:.3g} mm > {problem.target.rms_tolerance * 1e3:.3g} mm")
            nominal = dict(nominal_status="", nominal_rms_error=math.nan, nominal_least_traction_margin=math.nan)
            if u_nominal is not None:
                nrep = verify(pj, *u_nominal, soil_inputs=self.key.soil_inputs)
                nerr, nmargin = errors_and_margin(pj, nrep)
                nominal = dict(nominal_status=("verification-failed" if not nrep.passed else "target-not-reached"
                                               if nerr > problem.target.rms_tolerance else "success"),
                               nominal_rms_error=nerr, nominal_least_traction_margin=nmargin)
            out.append(ScenarioOutcome(name=sc.name, changes=dict(sc.changes), status=status, message=msg,
                                       rms_error=err, least_traction_margin=margin,
                                       exact_objective=float(objectives[j]),
                                       depth=rep.evaluation["depth"].tolist(), achieved=rep.evaluation["z"].tolist(),
                                       **nominal))
        return out


def robust_verify(problem: Problem, u: np.ndarray, soil_inputs: tuple[str, ...] = ()) -> RobustReport:
    """The schedule ``u`` (3 x n) on every scenario's soil and on the spec's, on the exact models.

    ``soil_inputs``: the soil fields the scenarios differ in, as stage inputs (one build for all soils).
    """
    reports = [verify(scenario_problem(problem, j), *u, soil_inputs=soil_inputs)
               for j in range(len(problem.robust.scenarios))]
    same = next((i for i, sc in enumerate(problem.robust.scenarios) if sc.soil == problem.soil), None)
    nominal = reports[same] if same is not None else verify(problem.nominal, *u, soil_inputs=soil_inputs)
    return RobustReport([sc.name for sc in problem.robust.scenarios], reports, nominal)


def errors_and_margin(problem: Problem, report: VerificationReport) -> tuple[float, float]:
    """(worst station's RMS profile error [m], least traction margin [N]) of an exact evaluation."""
    ev = report.evaluation
    err = profile_errors(problem, ev["z"])
    c = problem.constraints
    margin = ev["net_traction"] - (c.traction_margin if c.enforce_traction else 0.0)
    worst = float(np.max(err)) if np.all(np.isfinite(err)) else math.inf
    return worst, float(np.min(margin)) if np.all(np.isfinite(margin)) else -math.inf


def _combine(problem: Problem, objectives: np.ndarray) -> float:
    """The robust objective from the scenarios' exact objectives: their worst or their mean."""
    return float(np.max(objectives) if problem.robust.objective == "worst" else np.mean(objectives))


def schedule_rows(result: Result) -> np.ndarray | None:
    """The (s_t, beta_t [rad], s_d) rows of a result's schedule, or None if it has none."""
    if not result.stations:
        return None
    return np.vstack([result.column("s_t"), result.column("beta_t_deg") * DEG, result.column("s_d")])


def solve(problem: Problem, *, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
    """Solve a robust problem (``problem.robust`` set); the solver for its structure is built once and cached."""
    return RobustSolver(problem).solve(problem, warm_start=warm_start, progress=progress)


__all__ = ["RobustSolver", "RobustReport", "robust_verify", "scenario_problem", "errors_and_margin", "schedule_rows",
           "solve"]
