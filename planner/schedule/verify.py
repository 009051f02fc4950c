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

from dynamics.rover import static_loads
from planner.schedule.evaluation import evaluate, largest_torque, station_violations
from planner.problem import Interval, Problem
from planner.result import CONSTRAINT_GROUPS

_PRETTY = {"traction": "N", "lateral": "N", "load-balance": "N", "sinkage": "m", "torque": "N m",
           "bounds": "of the span", "rates": "of the limit"}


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


def verify(problem: Problem, s_t, beta_t, s_d, *, model: str | None = None,
           soil_inputs: tuple[str, ...] = ()) -> VerificationReport:
    """Check the schedule against the problem's constraints on the exact models.

    ``soil_inputs``: evaluate with these soil fields as stage inputs (the same numbers to rounding;
    one build serves every soil differing only in them: :func:`planner.schedule.evaluation.evaluate`).
    """
    s_t, beta_t, s_d = (np.asarray(a, float) for a in (s_t, beta_t, s_d))
    ev = evaluate(problem, s_t, beta_t, s_d, exact=True, model=model, soil_inputs=soil_inputs)
    c = problem.constraints
    n = problem.n_stations
    dt = np.diff(problem.t) if n > 1 else np.ones(0)
    local = station_violations(problem, ev)     # traction, lateral, torque, sinkage
    viol = {"traction": local["traction"], "lateral": local["lateral"]}
    viol["bounds"] = np.maximum.reduce([_interval_violation(s_t, c.slip_ratio_t),
                                        _interval_violation(beta_t, c.slip_angle_t),
                                        _interval_violation(s_d, c.slip_ratio_d)])
    viol["rates"] = np.maximum.reduce([_rate_violation(s_t, dt, c.rate_slip_ratio_t),
                                       _rate_violation(beta_t, dt, c.rate_slip_angle_t),
                                       _rate_violation(s_d, dt, c.rate_slip_ratio_d)])
    viol["sinkage"], viol["torque"] = local["sinkage"], local["torque"]
    # free pivots: the residual of the equilibrium loads (planner.schedule.stage.free_pivot_sinkages)
    res = [np.abs(ev["res_df"]), np.abs(ev["res_dr"]), np.abs(ev["res_p"])]
    if problem.sinkage_mode == "load":
        res.append(np.abs(ev["res_t"]))
    viol["load-balance"] = np.maximum.reduce(res)
    # NaN (a failed root or an undefined state) is a violation, not a pass.
    for g, v in viol.items():
        viol[g] = np.where(np.isfinite(v), v, np.inf)
    ev["max_torque"] = largest_torque(ev)
    ev["loads"] = static_loads(problem.rover)
    assert set(viol) == set(CONSTRAINT_GROUPS)
    return VerificationReport(problem.solver.verify_tol, ev, viol)


__all__ = ["verify", "VerificationReport"]
