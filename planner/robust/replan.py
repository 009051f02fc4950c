"""Closed-loop replanning against a simulated rover whose soil is not the one planned for.

    from planner.robust import replan, Noise
    result = replan(problem, truth_soil, every=5, noise=Noise(), seed=0)
    result.closed_loop["status"], result.open_loop["status"]

The simulated rover drives the plan on the *truth* soil through the exact models. After every
``every`` stations it measures, with the stated noise (seeded), the trenching wheel's sinkage
and forces (along the heading with bulldozing, lateral, vertical) and the trench depth it dug;
re-estimates a few soil fields (:data:`ESTIMATED`) by the calibration's fit
(:func:`planner.calibration.fit`) from all the measurements so far, regularised towards the
prior soil (the spec's); and re-solves the remaining stations warm from its last solution, the
stations driven fixed (their rows but the load equalities dropped), on one NLP built for every
estimate (:class:`planner.robust.RobustSolver` with the estimated fields as parameters). The
open-loop plan is the schedule solved for the prior soil, driven to the end on the same truth.
docs/robust.md, "Closed-loop replanning".
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from dynamics.params import DEG, Soil
from dynamics.wheel import evaluate_wheel
from planner.calibration import FIT_RANGES, FitSettings, Trials, fit
from planner.problem import Problem, Robust, Scenario
from planner.errors import UsageError
from planner.result import WarmStart, jsonable
from planner.robust.solver import RobustSolver, errors_and_margin, schedule_rows
from planner.schedule import solve as plain_solve
from planner.schedule.evaluation import evaluate, profile_errors
from planner.schedule.nlp import MIN_SINKAGE, Z_SCALE
from planner.schedule.solver import BACKOFF_GROUPS, BACKOFF_ROUNDS
from planner.schedule.verify import VerificationReport, verify
from planner.spec.robust import spread_interval
from planner.spec.soil import soil_mapping

_log = logging.getLogger(__name__)

#: The soil fields a replan estimates by default (spec keys) and their prior spreads (one standard
#: deviation, as ``robust.perturb`` writes spreads): about the testbed calibration's cross-validation
#: spread (docs/robust.md).
ESTIMATED = {"k_phi": ("rel", 0.3), "sinkage_exponent": ("abs", 0.1), "friction_angle_deg": ("abs", 2.0)}


@dataclass(frozen=True)
class Noise:
    """One standard deviation of the simulated measurements' Gaussian noise (0: exact measurements).

    ``sinkage`` [m] of the trenching wheel (its grouser tips), ``force`` [N] on each of its three
    forces, ``depth`` [m] of the trench dug. The fit weighs them by the same sigmas, at least
    :data:`FIT_FLOOR`'s.
    """

    sinkage: float = 0.5e-3
    force: float = 0.2
    depth: float = 0.5e-3

    def __post_init__(self) -> None:
        for k in ("sinkage", "force", "depth"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"noise.{k} = {v!r}: allowed a finite number >= 0")


#: Smallest sigmas the fit weighs the measurements by (a zero noise would divide by zero).
FIT_FLOOR = Noise(sinkage=0.1e-3, force=0.05, depth=0.1e-3)
#: An update is kept only if it lowers the fit's exact objective (a chi-square) by at least this:
#: a smaller decrease is what noise alone gives a parameter.
MIN_IMPROVEMENT = 1.0


@dataclass
class Segment:
    """What happened after one stretch of ``stations`` was driven: measured against predicted, the update, the plan.

    ``measured`` and ``predicted`` (on the estimate the stretch was planned with): per station
    ``sinkage`` [m, grouser tips], ``Fx``, ``Fy``, ``Fz`` [N], ``depth`` [m]. ``estimate``: the
    estimated fields after the update (spec keys and units) and ``updated`` whether the fit
    was kept. ``schedule``: the re-solved remaining stations (``s_t``, ``beta_t_deg``, ``s_d``),
    ``status`` of that re-solve, ``predicted_rms_error``: their worst RMS profile error on the
    new estimate [m].
    """

    stations: list[int]
    measured: dict[str, list[float]]
    predicted: dict[str, list[float]]
    estimate: dict[str, float]
    updated: bool
    fit_objective: float
    prior_objective: float
    schedule: dict[str, list[float]] = field(default_factory=dict)
    status: str = ""
    message: str = ""
    predicted_rms_error: float = math.nan


@dataclass
class ReplanResult:
    """A closed-loop run and the open-loop plan on the same truth soil (plain data, ``to_dict`` for replan.json)."""

    name: str
    every: int
    noise: dict[str, float]
    seed: int
    estimated: list[str]
    prior: dict[str, float]
    truth: dict[str, float]
    target_tolerance: float
    open_loop: dict
    closed_loop: dict
    segments: list[Segment]
    x: list[float]
    target_depth: list[float]
    y: list[float]
    target: list[list[float]]

    @property
    def success(self) -> bool:
        return self.closed_loop.get("status") == "success"

    def to_dict(self) -> dict:
        return jsonable(dataclasses.asdict(self) | {"success": self.success})

    def summary_line(self) -> str:
        o, c = self.open_loop, self.closed_loop
        return (f"{self.name}: closed loop {c['status']} (worst RMS error {c['rms_error'] * 1e3:.3g} mm, least "
                f"traction margin {c['least_traction_margin']:.3g} N); open loop {o['status']} "
                f"({o['rms_error'] * 1e3:.3g} mm, {o['least_traction_margin']:.3g} N); tolerance "
                f"{self.target_tolerance * 1e3:.3g} mm; {len(self.segments)} update(s) every {self.every} stations")


def _spec_values(soil: Soil, keys) -> dict[str, float]:
    m = soil_mapping(soil)
    return {k: float(m[k]) for k in keys}


def _fit_name(key: str) -> str:
    return "friction_angle" if key == "friction_angle_deg" else key


def prior_sigmas(prior: Soil, spreads: dict[str, tuple[str, float]]) -> tuple[tuple[str, float], ...]:
    """(fit name, sigma in SI) of each estimated spec key, from its spread around the prior soil."""
    out = []
    for k, spread in spreads.items():
        lo, hi = spread_interval(prior, k, spread)
        half = 0.5 * (hi - lo)
        out.append((_fit_name(k), half * DEG if k == "friction_angle_deg" else half))
    return tuple(out)


def outcome(problem: Problem, u: np.ndarray, report: VerificationReport | None = None) -> dict:
    """A schedule's outcome on ``problem``'s soil (exact models): status, errors, margins, depth."""
    rep = report if report is not None else verify(problem, *u)
    err, margin = errors_and_margin(problem, rep)
    tol = problem.target.rms_tolerance
    status = "verification-failed" if not rep.passed else "target-not-reached" if err > tol else "success"
    return {"status": status, "message": rep.message(), "rms_error": err, "least_traction_margin": margin,
            "errors": profile_errors(problem, rep.evaluation["z"]).tolist(),
            "traction_margin": (rep.evaluation["net_traction"] - problem.constraints.traction_margin).tolist(),
            "depth": rep.evaluation["depth"].tolist(), "achieved": rep.evaluation["z"].tolist(),
            "s_t": u[0].tolist(), "beta_t_deg": (u[1] / DEG).tolist(), "s_d": u[2].tolist()}


def _wheel_readings(problem: Problem, u: np.ndarray, ev: dict) -> dict[str, np.ndarray]:
    """The trenching wheel's sinkage (grouser tips), forces and the trench depth at each station of ``ev``."""
    w = problem.rover.wheel
    st = evaluate_wheel(problem.soil, w, slip_ratio=u[0], slip_angle=u[1], sinkage=ev["z_t"],
                        model=problem.solver.model)
    return {"sinkage": ev["z_t"] + w.grouser_height, "Fx": st["Fx"] - st["bulldozing"], "Fy": st["Fy"],
            "Fz": st["Fz"], "depth": ev["depth"]}


def _single(problem: Problem, soil: Soil) -> Problem:
    """``problem`` planned for ``soil``: a one-scenario robust problem (the solver's parametric NLP)."""
    return dataclasses.replace(problem.nominal, robust=Robust((Scenario("estimate", soil),), "mean"))


class _Replanner:
    """The re-solves of one replan: one parametric NLP, the driven stations fixed."""

    def __init__(self, problem: Problem, names: tuple[str, ...], level: float):
        """``level``: the sharpness of the smooth model the re-solves run at (the open-loop plan's last level)."""
        self.problem = problem
        self.solver = RobustSolver(_single(problem, problem.soil), soil_inputs=names)
        self.names = names
        self.level = level

    def bounds(self, planned: Problem, u: np.ndarray, driven: int, backoff: dict):
        """The NLP bounds with stations < ``driven`` fixed at ``u`` and their rows but the load equalities free."""
        nlp = self.solver.nlp
        lay = nlp.layout
        lbx, ubx, lbg, ubg = (np.array(b, dtype=float) for b in nlp.bounds(planned, backoff))
        for k in range(driven):
            i = k * lay.width
            lbx[i:i + 3] = ubx[i:i + 3] = u[:, k]
            lbx[i + 3:i + lay.width] = MIN_SINKAGE / Z_SCALE
            ubx[i + 3:i + lay.width] = 1.8 * planned.rover.wheel.radius / Z_SCALE
            for r, name in enumerate(lay.rows):
                if not name.startswith("res_"):
                    row = lay.row_index(0, k, r)
                    lbg[row], ubg[row] = -np.inf, np.inf
        return lbx, ubx, lbg, ubg

    def resolve(self, soil: Soil, u: np.ndarray, driven: int, warm: WarmStart):
        """The remaining stations re-planned for ``soil``: (schedule, run, verification on ``soil``, status, message)."""
        planned = _single(self.problem, soil)
        nlp = self.solver.nlp
        p = nlp.params(planned, self.level, tie_break=True)
        x0 = np.array(warm.x, dtype=float)
        for k in range(driven):
            x0[k * nlp.layout.width:k * nlp.layout.width + 3] = u[:, k]
        backoff: dict[str, np.ndarray] = {}
        best = None
        for _round in range(BACKOFF_ROUNDS + 1):
            r = nlp.run(x0, p, self.bounds(planned, u, driven, backoff), warm)
            if not r["ok"]:
                break
            u_new = nlp.layout.schedule(r["x"])
            rep = verify(planned.nominal, *u_new, soil_inputs=self.names)
            viol = {g: np.where(np.arange(u.shape[1]) < driven, 0.0, v) for g, v in rep.violations.items()}
            best = (u_new, r, rep, viol)
            worst = max(float(np.max(v)) for v in viol.values())
            if worst <= rep.tolerance:
                break
            for g in BACKOFF_GROUPS:
                extra = viol[g] + (2 * rep.tolerance if g != "sinkage" else 2e-5) * (viol[g] > 0)
                backoff[g] = backoff.get(g, np.zeros(u.shape[1])) + np.where(np.isfinite(extra), extra, 0.0)
            x0, warm = r["x"], nlp.warm_start(r)
        if best is None:
            return u, None, None, "kept", f"IPOPT returned {r['status']}: the remaining stations keep the plan"
        u_new, r, rep, viol = best
        worst = max(float(np.max(v)) for v in viol.values())
        ok = worst <= rep.tolerance
        return u_new, r, rep, ("success" if ok else "verification-failed"), (
            "the remaining stations hold every constraint on the estimate" if ok else
            f"the remaining stations miss a constraint on the estimate by {worst:.3g}")


def _estimate(prior: Soil, problem: Problem, trials: Trials, names: tuple[str, ...], sigmas, noise: Noise,
              seed: int):
    """The calibration's fit of ``names`` to the measurements, regularised towards ``prior``: (soil, kept, J, J_prior)."""
    settings = FitSettings(sigma_force=max(noise.force, FIT_FLOOR.force),
                           sigma_sinkage=max(noise.sinkage, FIT_FLOOR.sinkage),
                           sigma_depth=max(noise.depth, FIT_FLOOR.depth), starts=1, seed=seed,
                           model=problem.solver.model, prior=sigmas, trench_model=problem.trench_model)
    res = fit(trials, problem.rover.wheel, prior, names, settings=settings, name=prior.name, source=prior.source)
    kept = res.objective <= res.base_objective - MIN_IMPROVEMENT
    return (res.soil if kept else prior), kept, res.objective, res.base_objective


def replan(problem: Problem, truth_soil: Soil, *, every: int = 5, noise: Noise = Noise(), seed: int = 0,
           estimate: dict[str, tuple[str, float]] | None = None, progress: bool = False) -> ReplanResult:
    """Drive ``problem``'s plan on ``truth_soil``, re-estimating and re-planning after every ``every`` stations.

    ``estimate``: the spec keys estimated and their prior spreads ((kind, value) as ``robust.perturb``:
    ``("rel", 0.3)`` 30 %, ``("abs", 2.0)`` in the key's unit; default :data:`ESTIMATED`); the prior
    soil is ``problem.soil``. ``noise``: the measurements' noise, drawn from ``seed``. Returns the
    closed-loop and the open-loop outcome on the truth, and every segment (module doc).
    """
    if every < 1:
        raise UsageError(f"every = {every}: allowed an integer >= 1")
    problem = problem.nominal
    spreads = dict(ESTIMATED if estimate is None else estimate)
    names = tuple(_fit_name(k) for k in spreads)
    for n in names:
        if n not in FIT_RANGES:
            raise UsageError(f"estimate: {n} cannot be estimated; allowed {', '.join(FIT_RANGES)}")
    sigmas = prior_sigmas(problem.soil, spreads)
    truth = dataclasses.replace(problem, soil=truth_soil, name=f"{problem.name}[truth]")
    rng = np.random.default_rng(seed)
    n = problem.n_stations
    opened = plain_solve(problem, progress=progress)
    u_open = schedule_rows(opened)
    base = dict(name=problem.name, every=every, noise=dataclasses.asdict(noise), seed=seed, estimated=list(spreads),
                prior=_spec_values(problem.soil, spreads), truth=_spec_values(truth_soil, spreads),
                target_tolerance=problem.target.rms_tolerance, x=problem.x.tolist(),
                target_depth=np.maximum(-problem.target.z_array().min(axis=1), 0.0).tolist(),
                y=list(map(float, problem.target.y)), target=problem.target.z_array().tolist())
    if u_open is None:
        failed = {"status": opened.status, "message": opened.message, "rms_error": math.inf,
                  "least_traction_margin": -math.inf}
        return ReplanResult(**base, open_loop=failed, closed_loop=dict(failed), segments=[])
    warm = opened.warm_start
    replanner = _Replanner(problem, names, problem.solver.sharpness if warm.sharpness is None else warm.sharpness)
    # the single-soil NLP's point is the one-scenario NLP's (the same layout of x and g)
    warm = WarmStart(warm.x, warm.lam_x, warm.lam_g, replanner.solver.key.tag)
    u, soil, segments = u_open.copy(), problem.soil, []
    rows: dict[str, list[float]] = {k: [] for k in ("slip_ratio", "slip_angle", "sinkage", "Fx", "Fy", "Fz", "depth")}
    sigma = {"sinkage": noise.sinkage, "Fx": noise.force, "Fy": noise.force, "Fz": noise.force, "depth": noise.depth}
    for k0 in range(0, n, every):
        k1 = min(k0 + every, n)
        driven = u[:, k0:k1]
        ev = evaluate(truth, *u, exact=True)
        sl = {k: v[k0:k1] for k, v in ev.items() if isinstance(v, np.ndarray) and v.shape[:1] == (n,)}
        meas = {k: v + sigma[k] * rng.standard_normal(k1 - k0) for k, v in _wheel_readings(truth, driven, sl).items()}
        planned = dataclasses.replace(problem, soil=soil)
        ev_p = evaluate(planned, *u, exact=True, soil_inputs=names)
        pred = _wheel_readings(planned, driven, {k: v[k0:k1] for k, v in ev_p.items()
                                                  if isinstance(v, np.ndarray) and v.shape[:1] == (n,)})
        rows["slip_ratio"] += driven[0].tolist()
        rows["slip_angle"] += driven[1].tolist()
        for k in ("sinkage", "Fx", "Fy", "Fz", "depth"):
            rows[k] += meas[k].tolist()
        seg = Segment(stations=list(range(k0, k1)), measured={k: v.tolist() for k, v in meas.items()},
                      predicted={k: v.tolist() for k, v in pred.items()}, estimate={}, updated=False,
                      fit_objective=math.nan, prior_objective=math.nan)
        segments.append(seg)
        if k1 == n:
            seg.estimate = _spec_values(soil, spreads)
            break
        trials = Trials(slip_angle=np.array(rows["slip_angle"]), slip_ratio=np.array(rows["slip_ratio"]),
                        load=np.array(rows["Fz"]), Fx=np.array(rows["Fx"]), Fy=np.array(rows["Fy"]),
                        sinkage=np.array(rows["sinkage"]), depth=np.array(rows["depth"]),
                        source="replan measurements")
        soil, seg.updated, seg.fit_objective, seg.prior_objective = _estimate(problem.soil, problem, trials, names,
                                                                              sigmas, noise, seed)
        seg.estimate = _spec_values(soil, spreads)
        u_new, r, rep, seg.status, seg.message = replanner.resolve(soil, u, k1, warm)
        if r is not None:
            u = u_new
            warm = replanner.solver.nlp.warm_start(r)
            seg.predicted_rms_error = float(np.max(profile_errors(problem, rep.evaluation["z"])[k1:]))
        seg.schedule = {"s_t": u[0, k1:].tolist(), "beta_t_deg": (u[1, k1:] / DEG).tolist(), "s_d": u[2, k1:].tolist()}
        if progress:
            _log.info("  after station %d: %s; %s", k1 - 1, seg.estimate, seg.status)
    return ReplanResult(**base, open_loop=outcome(truth, u_open), closed_loop=outcome(truth, u), segments=segments)


__all__ = ["ESTIMATED", "Noise", "FIT_FLOOR", "MIN_IMPROVEMENT", "Segment", "ReplanResult", "prior_sigmas", "outcome",
           "replan"]
