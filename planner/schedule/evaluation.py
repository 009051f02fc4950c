"""The station model evaluated on schedules and grids (exact or smooth), and its per-group violations.

Everything here evaluates the :mod:`planner.schedule.stage` Functions for one
:class:`planner.problem.Problem`, with every sinkage from its wheel load (the
evaluation stage; in "fixed" sinkage mode the trenching wheel stays at
``fixed_sinkage``). The schedule NLP (:mod:`planner.schedule.nlp`), the starts
(:mod:`planner.schedule.starts`), the exact verifier (:mod:`planner.schedule.verify`) and the
diagnosis (:mod:`planner.schedule.diagnosis`) all call these, not each other.

Naming: ``u`` is always a schedule, the rows (s_t, beta_t [rad], s_d) over
stations (3 x n) or over grid points (3 x G).
"""

from __future__ import annotations

import math

import numpy as np

from planner.problem import Problem
from planner.schedule.stage import (EVAL_EXTRA, StageKey, eval_stage, grid_weights, parametric_soil,
                                   profile_cost_matrix_function, soil_values, unpack)

#: Station-local constraint groups (the same at every station: the physics does not depend on the target).
STATION_GROUPS = ("traction", "lateral", "torque", "sinkage")
#: Weights of the station-local groups in :func:`station_penalty` [1/N, 1/N, 1/(N m), 1/m]:
#: a millimetre of sinkage or 0.1 N m of torque weighs like a newton of traction.
PENALTY_WEIGHTS = {"traction": 1.0, "lateral": 1.0, "torque": 10.0, "sinkage": 1e3}
#: Weight of the penalty against the objective in :func:`station_score` (feasibility first).
SCORE_PENALTY = 1e3


def weighted_points(problem: Problem) -> np.ndarray:
    """Indices of the lateral grid points with a positive target weight (all if none is).

    Points of zero weight add nothing to the profile mismatch, so the NLP
    samples the trench model only at these (same objective, smaller stage).
    """
    idx = np.flatnonzero(np.asarray(problem.target.weight, dtype=float) > 0)
    return idx if idx.size else np.arange(len(problem.target.y))


def stage_key(problem: Problem, *, exact: bool, model: str | None = None, weighted_only: bool = False,
              soil_inputs: tuple[str, ...] = ()) -> StageKey:
    """StageKey of ``problem`` for the exact or the NLP's smooth variant.

    ``weighted_only``: the lateral grid reduced to :func:`weighted_points` (the NLP's stage).
    ``soil_inputs``: soil fields that are inputs of the stage Functions (one build for every soil
    differing only in them; :attr:`planner.schedule.stage.StageKey.soil_inputs`).
    """
    y = np.asarray(problem.target.y, dtype=float)
    if weighted_only:
        y = y[weighted_points(problem)]
    return StageKey(
        soil=parametric_soil(problem.soil, soil_inputs), rover=problem.rover, trenching=problem.trenching_wheel,
        y=tuple(float(v) for v in y), model=model or problem.solver.model,
        sharpness=None if exact else float(problem.solver.sharpness), slip_sinkage=problem.slip_sinkage,
        load_model=problem.load_model, trench_model=problem.trench_model, soil_inputs=tuple(soil_inputs),
    )


def nlp_target(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(target z [ny' x n], weights [ny']) on the NLP's weighted grid points.

    The weights are the full grid's trapezoid weights (:func:`planner.schedule.stage.grid_weights`)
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


def _stage_inputs(problem: Problem, u: np.ndarray) -> np.ndarray:
    """The evaluation stage's input [s_t, beta_t, s_d, z_fixed] per column of the schedule ``u``."""
    zf = problem.fixed_sinkage if problem.sinkage_mode == "fixed" else 0.0
    return np.vstack([u, np.full(u.shape[1], zf)])


def evaluate(problem: Problem, s_t, beta_t, s_d, *, exact: bool = True, model: str | None = None,
             soil_inputs: tuple[str, ...] = ()) -> dict:
    """Evaluate a schedule station by station (sinkages from loads).

    Returns a dict of arrays over stations: every name of
    :data:`planner.schedule.stage.STAGE_OUTPUTS` and :data:`planner.schedule.stage.EVAL_EXTRA`
    plus ``z`` (achieved profiles, stations x grid [m]). ``soil_inputs``: evaluate with a stage
    taking these soil fields as inputs (:func:`stage_key`; the same numbers to rounding, one
    build for many soils).
    """
    key = stage_key(problem, exact=exact, model=model, soil_inputs=soil_inputs)
    n = problem.n_stations
    f = eval_stage(key, problem.sinkage_mode == "fixed").map(n)
    u = np.vstack([np.asarray(s_t, float), np.asarray(beta_t, float), np.asarray(s_d, float)])
    wq = grid_weights(problem.target.y, problem.target.weight)
    soil = [soil_values(problem.soil, key.soil_inputs)] if key.soil_inputs else []
    out, z, extra = f(_stage_inputs(problem, u), problem.target.z_array().T, wq, problem.speed, *soil)
    res = unpack(np.asarray(out))
    res.update(unpack(np.asarray(extra), EVAL_EXTRA))
    res["z"] = np.asarray(z).T
    return res


def grid_evaluation(problem: Problem, grid: np.ndarray, *, exact: bool = True) -> dict:
    """Station-independent physics of every grid point (sinkages from loads), 1 x G rows.

    The profile costs of every grid point against every station's target come
    from :func:`planner.schedule.stage.profile_cost_matrix_function`: ``cost`` is n x G.
    """
    key = stage_key(problem, exact=exact)
    G = grid.shape[1]
    ny = key.ny
    out, z, _extra = eval_stage(key, problem.sinkage_mode == "fixed").map(G)(
        _stage_inputs(problem, grid), np.zeros((ny, G)), np.zeros((ny, 1)), problem.speed)
    ev = unpack(np.asarray(out))
    z = np.asarray(z)                                                   # ny x G
    n = problem.n_stations
    wq = grid_weights(problem.target.y, problem.target.weight)
    tz = problem.target.z_array().T                                     # ny x n
    ev["cost"] = np.asarray(profile_cost_matrix_function(ny, G, n)(z, tz, wq))
    ev["z"] = z
    return ev


def profile_errors(problem: Problem, z) -> np.ndarray:
    """Weighted RMS of achieved - target height [m] per station, for achieved profiles ``z`` (stations x grid).

    The weights are the lateral grid's (:func:`planner.schedule.stage.grid_weights`), as in the objective.
    """
    wq = grid_weights(problem.target.y, problem.target.weight)
    dz = np.asarray(z, dtype=float) - problem.target.z_array()
    return np.sqrt(np.maximum((dz * dz) @ wq, 0.0))


def largest_torque(ev: dict) -> np.ndarray:
    """|torque| of the most loaded of the four wheels [N m], per station or grid point."""
    return np.maximum.reduce([np.abs(ev["torque_t"]), np.abs(ev["torque_df"]), np.abs(ev["torque_dr"]),
                              np.abs(ev["torque_p"])])


def deepest_sinkage(ev: dict) -> np.ndarray:
    """Sinkage of the deepest of the four wheels [m], per station or grid point."""
    return np.maximum.reduce([ev["z_t"], ev["z_df"], ev["z_dr"], ev["z_p"]])


def station_violations(problem: Problem, ev: dict) -> dict[str, np.ndarray]:
    """Violation of each station-local group (:data:`STATION_GROUPS`; 0 = met) per station or grid point.

    Units: traction and lateral [N], torque [N m], sinkage [m]. A group the
    problem does not constrain (traction not enforced, an infinite limit) is
    zero; an undefined state (NaN) stays NaN, for the caller to judge.
    """
    c = problem.constraints
    zeros = np.zeros_like(ev["net_traction"])
    v = {"traction": zeros, "lateral": zeros, "torque": zeros, "sinkage": zeros}
    if c.enforce_traction:
        v["traction"] = np.maximum(c.traction_margin - ev["net_traction"], 0.0)
        v["lateral"] = np.maximum(-ev["lateral_margin"], 0.0)
    if math.isfinite(c.max_torque):
        v["torque"] = np.maximum(largest_torque(ev) - c.max_torque, 0.0)
    if math.isfinite(c.max_sinkage):
        v["sinkage"] = np.maximum(deepest_sinkage(ev) - c.max_sinkage, 0.0)
    return v


def station_penalty(problem: Problem, ev: dict) -> np.ndarray:
    """Weighted sum of the station-local violations (:data:`PENALTY_WEIGHTS`; 0 = feasible; NaN -> inf)."""
    viol = station_violations(problem, ev)
    v = np.zeros_like(ev["net_traction"])
    for g in STATION_GROUPS:
        v = v + PENALTY_WEIGHTS[g] * viol[g]
    return np.where(np.isfinite(v), v, np.inf)


def station_objective(problem: Problem, ev: dict) -> np.ndarray:
    """Per-station objective without the rate coupling (profile and energy shares of J).

    For a grid evaluation (:func:`grid_evaluation`) every grid point at every
    station, n x G; for a schedule evaluation (:func:`evaluate`) station k at
    its own point, n.
    """
    w = problem.weights
    dxw = station_weights(problem)
    if "cost" in ev:
        profile, dxw, power = ev["cost"], dxw[:, None], ev["power"][None, :]
    else:
        profile, power = ev["profile_cost"], ev["power"]
    return w.profile * profile / problem.n_stations + w.energy * (dxw * power / problem.speed)


def station_score(problem: Problem, ev: dict) -> np.ndarray:
    """What the starts rank by: :func:`station_objective` + SCORE_PENALTY x :func:`station_penalty`."""
    return station_objective(problem, ev) + SCORE_PENALTY * station_penalty(problem, ev)


__all__ = ["STATION_GROUPS", "PENALTY_WEIGHTS", "SCORE_PENALTY", "weighted_points", "stage_key", "nlp_target",
           "station_weights", "evaluate", "grid_evaluation", "profile_errors", "largest_torque", "deepest_sinkage",
           "station_violations", "station_penalty", "station_objective", "station_score"]
