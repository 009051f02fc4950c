"""A :class:`planner.result.Result` from a problem, a schedule and its exact verification.

Every per-station number comes from the verifier's EXACT evaluation
(:class:`planner.schedule.verify.VerificationReport`), not from the smooth model the NLP optimised.
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.params import DEG
from dynamics.trench import classify_shape
from planner.schedule.evaluation import profile_errors
from planner.problem import Problem
from planner.result import Profiles, Result, SolverStats, Station, Verification, WarmStart
from planner.schedule.verify import VerificationReport


def assemble_result(problem: Problem, status: str, message: str, u: np.ndarray | None,
                    report: VerificationReport | None, stats: SolverStats, warm: WarmStart | None = None) -> Result:
    """The Result of a solve that ended with ``status``; ``u`` the schedule (3 x n) or None if there is none."""
    n = problem.n_stations
    y = list(map(float, problem.target.y))
    target = problem.target.z_array().tolist()
    stations: list[Station] = []
    achieved: list[list[float]] = []
    if report is not None and u is not None:
        ev = report.evaluation
        errors = profile_errors(problem, ev["z"])
        c = problem.constraints
        for k in range(n):
            margin = ev["net_traction"][k] - (c.traction_margin if c.enforce_traction else 0.0)
            stations.append(Station(
                x=float(problem.x[k]), t=float(problem.t[k]), s_t=float(u[0, k]), beta_t_deg=float(u[1, k] / DEG),
                s_d=float(u[2, k]), sinkage=float(ev["z_t"][k]), depth=float(ev["depth"][k]),
                shape=_shape(ev["bottom_width"][k], ev["step_width"][k]),
                traction_margin=float(margin), torque=float(ev["max_torque"][k]),
                profile_error=float(errors[k]),
                rocker_moment=float(ev["rocker_moment"][k]),
                load_shift=float(ev["load_shift_t"][k]), sinkage_free_pivot=float(ev["z_free_t"][k]),
                sinkage_driving=float(max(ev["z_df"][k], ev["z_dr"][k], ev["z_p"][k])),
                net_traction=float(ev["net_traction"][k]), lateral_margin=float(ev["lateral_margin"][k])))
        achieved = ev["z"].tolist()
        ver = Verification(report.tolerance, report.worst_violation, report.worst_group, report.groups)
    else:
        ver = Verification(problem.solver.verify_tol, math.inf, "", {})
    return Result(
        name=problem.name, status=status, message=message, solver=stats, verification=ver,
        soil=problem.soil.to_dict(), wheel=problem.rover.wheel.to_dict(),
        rover={k: v for k, v in problem.rover.to_dict().items() if k != "wheel"},
        trenching_wheel=problem.trenching_wheel, stations=stations,
        profiles=Profiles(y=y, target=target, achieved=achieved), problem=_plain(problem.to_dict()),
        warm_start=warm, trench_model=problem.trench_model)


def _shape(bottom_width: float, step_width: float) -> str:
    if not (np.isfinite(bottom_width) and np.isfinite(step_width)):
        return "unknown"
    return classify_shape(float(bottom_width), float(step_width))


def _plain(obj):
    """Tuples as lists, recursively (the JSON form)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


__all__ = ["assemble_result"]
