"""Exact-model verification of a schedule.

The NLP optimises the SMOOTH variant of the wheel and trench models. Here the
schedule (s_t, beta_t, s_d per station) is re-evaluated on the EXACT variant
(``Ops.exact()``: the branches as the papers write them) of the same wheel
model family (``problem.solver.model`` unless overridden), with every sinkage
recomputed from its wheel load by the wheel model's exact ``sinkage_from_load``
root (in "fixed" sinkage mode the trenching wheel stays at ``fixed_sinkage``).
From that evaluation: the achieved profiles, the traction margin per station,
the torques and sinkages, and the worst violation of each constraint group.

Violation units per group (0 = satisfied): traction, lateral, load-balance
[N]; sinkage [m]; torque [N m]; bounds [fraction of the bound's span]; rates
[fraction of the rate limit]. "load-balance" is the residual |Fz - load| of
the exact sinkage roots (a failed root shows up here); with free pivots
(``problem.load_model``) the loads are the rockers' moment equilibrium, found
by Newton steps on each rocker's load transfer on the exact models, and the residual includes
what that iteration leaves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.problem import Interval, Problem
from planner.result import CONSTRAINT_GROUPS
from planner.stage import EVAL_EXTRA, StageKey, eval_stage, grid_weights, unpack

_PRETTY = {"traction": "N", "lateral": "N", "load-balance": "N", "sinkage": "m", "torque": "N m",
           "bounds": "of the span", "rates": "of the limit"}


def weighted_points(problem: Problem) -> np.ndarray:
    """Indices of the lateral grid points with a positive target weight (all if none is).

    Points of zero weight add nothing to the profile mismatch, so the NLP
    samples the trench model only at these (same objective, smaller stage).
    """
    idx = np.flatnonzero(np.asarray(problem.target.weight, dtype=float) > 0)
    return idx if idx.size else np.arange(len(problem.target.y))


def stage_key(problem: Problem, *, exact: bool, model: str | None = None, weighted_only: bool = False) -> StageKey:
    """StageKey of ``problem`` for the exact or the NLP's smooth variant.

    ``weighted_only``: the lateral grid reduced to :func:`weighted_points` (the NLP's stage).
    """
    y = np.asarray(problem.target.y, dtype=float)
    if weighted_only:
        y = y[weighted_points(problem)]
    return StageKey(
        soil=problem.soil, rover=problem.rover, trenching=problem.trenching_wheel,
        y=tuple(float(v) for v in y), model=model or problem.solver.model,
        sharpness=None if exact else float(problem.solver.sharpness), slip_sinkage=problem.slip_sinkage,
        load_model=problem.load_model,
    )


def nlp_target(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(target z [ny' x n], weights [ny']) on the NLP's weighted grid points.

    The weights are the full grid's trapezoid weights (:func:`planner.stage.grid_weights`)
    restricted to those points, so the mismatch equals the full grid's.
    """
    idx = weighted_points(problem)
    wq = grid_weights(problem.target.y, problem.target.weight)
    return problem.target.z_array().T[idx], wq[idx]


def station_weights(problem: Problem) -> np.ndarray:
    """Along-track quadrature weights dx_k [m] (trapezoid; 1 m for a single station)."""
    x = problem.x
    if x.size == 1:
        return np.ones(1)
    w = np.zeros_like(x)
    w[1:] += 0.5 * np.diff(x)
    w[:-1] += 0.5 * np.diff(x)
    return w


def evaluate(problem: Problem, s_t, beta_t, s_d, *, exact: bool = True, model: str | None = None) -> dict:
    """Evaluate a schedule station by station (sinkages from loads).

    Returns a dict of arrays over stations: every name of
    :data:`planner.stage.STAGE_OUTPUTS` and :data:`planner.stage.EVAL_EXTRA`
    plus ``z`` (achieved profiles, stations x grid [m]).
    """
    key = stage_key(problem, exact=exact, model=model)
    fixed = problem.sinkage_mode == "fixed"
    n = problem.n_stations
    f = eval_stage(key, fixed).map(n)
    zf = problem.fixed_sinkage if fixed else 0.0
    u = np.vstack([np.asarray(s_t, float), np.asarray(beta_t, float), np.asarray(s_d, float),
                   np.full(n, zf)])
    wq = grid_weights(problem.target.y, problem.target.weight)
    out, z, extra = f(u, problem.target.z_array().T, wq, problem.speed)
    res = unpack(np.asarray(out))
    res.update(unpack(np.asarray(extra), EVAL_EXTRA))
    res["z"] = np.asarray(z).T
    return res


def _interval_violation(x: np.ndarray, iv: Interval) -> np.ndarray:
    span = max(iv.hi - iv.lo, 1e-12)
    return np.maximum(np.maximum(iv.lo - x, x - iv.hi), 0.0) / span


def _rate_violation(x: np.ndarray, dt: np.ndarray, limit: float) -> np.ndarray:
    """Per-station (the later station of each interval) relative excess of |dx/dt| over ``limit``."""
    v = np.zeros_like(x)
    if x.size > 1 and math.isfinite(limit):
        rate = np.abs(np.diff(x)) / dt
        v[1:] = np.maximum(rate - limit, 0.0) / max(limit, 1e-12)
    return v


@dataclass
class VerificationReport:
    """Exact evaluation plus per-station, per-group violations (see module doc for units)."""

    tolerance: float
    evaluation: dict
    violations: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def groups(self) -> dict[str, float]:
        return {g: float(np.max(v, initial=0.0)) for g, v in self.violations.items()}

    @property
    def worst_group(self) -> str:
        g = self.groups
        bad = {k: v for k, v in g.items() if v > self.tolerance}
        return max(bad, key=bad.get) if bad else ""

    @property
    def worst_violation(self) -> float:
        return max(self.groups.values(), default=0.0)

    @property
    def passed(self) -> bool:
        return all(v <= self.tolerance for v in self.groups.values())

    def message(self) -> str:
        """One line: the worst violated group, by how much, where -- or that all groups pass."""
        if self.passed:
            return (f"all constraint groups hold on the exact models (worst violation "
                    f"{self.worst_violation:.3g} <= tolerance {self.tolerance:g})")
        g = self.worst_group
        k = int(np.argmax(self.violations[g]))
        return (f"{g}: violated by {self.groups[g]:.3g} {_PRETTY[g]} at station {k} on the exact "
                f"models (tolerance {self.tolerance:g})")


def verify(problem: Problem, s_t, beta_t, s_d, *, model: str | None = None) -> VerificationReport:
    """Check the schedule against the problem's constraints on the exact models."""
    s_t, beta_t, s_d = (np.asarray(a, float) for a in (s_t, beta_t, s_d))
    ev = evaluate(problem, s_t, beta_t, s_d, exact=True, model=model)
    c = problem.constraints
    n = problem.n_stations
    zeros = np.zeros(n)
    dt = np.diff(problem.t) if n > 1 else np.ones(0)
    loads = _loads(problem)
    viol: dict[str, np.ndarray] = {}
    if c.enforce_traction:
        viol["traction"] = np.maximum(c.traction_margin - ev["net_traction"], 0.0)
        viol["lateral"] = np.maximum(-ev["lateral_margin"], 0.0)
    else:
        viol["traction"] = zeros
        viol["lateral"] = zeros
    viol["bounds"] = np.maximum.reduce([_interval_violation(s_t, c.slip_ratio_t),
                                        _interval_violation(beta_t, c.slip_angle_t),
                                        _interval_violation(s_d, c.slip_ratio_d)])
    viol["rates"] = np.maximum.reduce([_rate_violation(s_t, dt, c.rate_slip_ratio_t),
                                       _rate_violation(beta_t, dt, c.rate_slip_angle_t),
                                       _rate_violation(s_d, dt, c.rate_slip_ratio_d)])
    deepest = np.maximum.reduce([ev["z_t"], ev["z_df"], ev["z_dr"], ev["z_p"]])
    viol["sinkage"] = np.maximum(deepest - c.max_sinkage, 0.0) if math.isfinite(c.max_sinkage) else zeros
    torque = np.maximum.reduce([np.abs(ev["torque_t"]), np.abs(ev["torque_df"]), np.abs(ev["torque_dr"]),
                                np.abs(ev["torque_p"])])
    viol["torque"] = np.maximum(torque - c.max_torque, 0.0) if math.isfinite(c.max_torque) else zeros
    # free pivots: the residual of the equilibrium loads (planner.stage.free_pivot_sinkages)
    res = [np.abs(ev["res_df"]), np.abs(ev["res_dr"]), np.abs(ev["res_p"])]
    if problem.sinkage_mode == "load":
        res.append(np.abs(ev["res_t"]))
    viol["load-balance"] = np.maximum.reduce(res)
    # NaN (a failed root or an undefined state) is a violation, not a pass.
    for g, v in viol.items():
        viol[g] = np.where(np.isfinite(v), v, np.inf)
    ev["max_torque"] = torque
    ev["loads"] = loads
    assert set(viol) == set(CONSTRAINT_GROUPS)
    return VerificationReport(problem.solver.verify_tol, ev, viol)


def _loads(problem: Problem) -> dict:
    from dynamics.rover import static_loads

    return static_loads(problem.rover)


__all__ = ["weighted_points", "nlp_target", "stage_key", "station_weights", "evaluate", "verify", "VerificationReport"]
