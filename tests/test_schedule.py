"""Schedule NLP: reaches reachable targets, keeps traction on the exact models, reports infeasibility."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from planner.spec import targets
from planner.schedule.evaluation import evaluate
from planner.problem import Constraints, Interval, Problem, SolverOptions, Target, Weights
from planner.schedule import ScheduleSolver, schedule_objective, solve
from planner.schedule.verify import verify

from helpers import X4, Y, base_problem

ROVER = presets.rover("k10-mini")
#: A schedule point the exact models can dig on Toyoura sand with traction to spare.
S_STAR, BETA_STAR, SD_STAR = 0.3, 20 * DEG, 0.6


def reachable_problem(**kw) -> Problem:
    """Target = the exact achieved profile at (S_STAR, BETA_STAR) at every station, full weight."""
    p = base_problem(**kw)
    n = p.n_stations
    ev = evaluate(p, [S_STAR] * n, [BETA_STAR] * n, [SD_STAR] * n)
    z = tuple(tuple(map(float, row)) for row in ev["z"])
    return dataclasses.replace(p, target=Target(y=tuple(Y), z=z, weight=tuple(np.ones(len(Y))), kind="polyline"))


@pytest.fixture(scope="module")
def reachable():
    p = reachable_problem()
    return p, solve(p)


@pytest.mark.slow
def test_reaches_a_target_the_exact_models_can_dig(reachable):
    p, r = reachable
    assert r.status == "success", r.message
    assert r.success and r.verification.worst_violation <= p.solver.verify_tol
    errors = r.column("profile_error")
    assert np.all(errors < 0.3e-3), errors                      # < 0.3 mm RMS on the exact model
    depth = r.column("depth")
    n = p.n_stations
    assert np.allclose(depth, evaluate(p, [S_STAR] * n, [BETA_STAR] * n, [SD_STAR] * n)["depth"], atol=0.3e-3)


@pytest.mark.slow
def test_traction_margin_and_bounds_hold_on_the_exact_models(reachable):
    p, r = reachable
    assert np.all(r.column("traction_margin") >= -p.solver.verify_tol)
    assert np.all(r.column("beta_t_deg") >= -1e-6) and np.all(r.column("beta_t_deg") <= 90 + 1e-6)
    u = np.vstack([r.column("s_t"), r.column("beta_t_deg") * DEG, r.column("s_d")])
    rep = verify(p, *u)
    assert rep.passed and rep.groups["traction"] == 0.0
    assert np.allclose(r.column("net_traction"), rep.evaluation["net_traction"])


def test_result_records_the_exact_evaluation_of_its_own_schedule(reachable):
    """What the JSON says about each station is the exact models at the schedule it lists."""
    p, r = reachable
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    st = d["stations"]
    u = np.array([[s["s_t"] for s in st], [s["beta_t_deg"] * DEG for s in st], [s["s_d"] for s in st]])
    ev = evaluate(p, *u, exact=True)
    assert np.shape(d["profiles"]["achieved"]) == (len(X4), len(Y))
    np.testing.assert_allclose(d["profiles"]["achieved"], ev["z"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["profiles"]["target"], p.target.z_array(), rtol=0, atol=0)
    np.testing.assert_allclose([s["sinkage"] for s in st], ev["z_t"], rtol=1e-12)
    np.testing.assert_allclose([s["depth"] for s in st], ev["depth"], rtol=1e-12)
    np.testing.assert_allclose([s["net_traction"] for s in st], ev["net_traction"], rtol=1e-12)
    # the recorded objective is the NLP's J of that schedule (smooth model at the sharpness of the
    # continuation level that produced it, sinkages at the loads); the exact one is J on the exact models
    s = d["solver"]
    at = dataclasses.replace(p, solver=dataclasses.replace(p.solver, sharpness=s["sharpness"]))
    assert s["objective"] == pytest.approx(schedule_objective(at, *u)["objective"], rel=1e-4, abs=1e-9)
    assert s["exact_objective"] == pytest.approx(schedule_objective(p, *u, exact=True)["objective"], rel=1e-9)
    assert s["schedule_source"] == "nlp" and s["exact_objective"] <= s["grid_exact_objective"]


def test_warm_start_reproduces_the_optimum_in_one_run(reachable):
    """One run at the warm start's continuation level, plus the next level, which finds nothing to gain."""
    p, r = reachable
    r2 = ScheduleSolver(p).solve(p, warm_start=r.warm_start)
    assert r2.status == "success"
    assert r2.solver.multistart_runs <= 2
    assert r2.solver.iterations <= r.solver.iterations
    assert r2.solver.exact_objective == pytest.approx(r.solver.exact_objective, rel=1e-5, abs=1e-8)


def test_the_nlp_is_built_once_per_structure():
    a = base_problem()
    b = base_problem(target=targets.depth_width_target(Y, X4, depth=0.006, width=0.06),
                     constraints=Constraints(traction_margin=1.0))
    c = base_problem(stations=X4[:3], target=targets.depth_width_target(Y, X4[:3], depth=0.01, width=0.06))
    assert ScheduleSolver(a).nlp is ScheduleSolver(b).nlp
    assert ScheduleSolver(a).nlp is not ScheduleSolver(c).nlp
    with pytest.raises(ValueError, match="structure"):
        ScheduleSolver(a).solve(c)


@pytest.mark.slow
def test_a_higher_traction_margin_never_lowers_the_objective():
    lo = solve(base_problem(constraints=Constraints(traction_margin=0.2, slip_angle_t=Interval(0, 90 * DEG))))
    hi = solve(base_problem(constraints=Constraints(traction_margin=2.0, slip_angle_t=Interval(0, 90 * DEG))))
    assert lo.success and hi.success, (lo.message, hi.message)
    # on the exact models (the continuation may return different sharpness levels); rel 1e-4: within
    # the continuation's stopping tolerance
    assert hi.solver.exact_objective >= lo.solver.exact_objective * (1 - 1e-4) - 1e-6
    assert np.all(hi.column("traction_margin") >= -1e-3)
    assert np.all(hi.column("net_traction") >= 2.0 - 1e-3)


@pytest.mark.slow
def test_rate_limits_hold_along_a_depth_ramp():
    x = tuple(np.linspace(0.0, 0.06, 7))
    limit = 30 * DEG                                                    # rad/s; dt = 0.33 s
    p = base_problem(stations=x, target=targets.depth_ramp_target(Y, x, depth_start=0.004, depth_end=0.013, width=0.06),
                     constraints=Constraints(traction_margin=0.5, slip_angle_t=Interval(0, 90 * DEG),
                                             rate_slip_angle_t=limit, rate_slip_ratio_t=0.5),
                     weights=Weights(profile=1.0, smoothness=1e-3))
    r = solve(p)
    assert r.status == "success", r.message
    dt = np.diff(p.t)
    assert np.all(np.abs(np.diff(r.column("beta_t_deg") * DEG)) / dt <= limit * (1 + 1e-6))
    assert np.all(np.abs(np.diff(r.column("s_t"))) / dt <= 0.5 * (1 + 1e-6))
    # the trench follows the ramp: deeper at the end than at the start
    assert r.column("depth")[-1] > r.column("depth")[0] + 2e-3


@pytest.mark.slow
def test_paper_soil_cannot_keep_traction_and_says_why():
    # Seed paper Table I soil under 10 N per wheel: every wheel's pull is negative (docs/wheel.md, Physics check).
    p = base_problem(soil=presets.soil("icra2019"), constraints=Constraints(traction_margin=0.0))
    r = solve(p)
    assert r.status == "infeasible" and not r.success
    assert r.message.startswith("traction: best achievable net traction -")
    assert "driving wheels can pull at most" in r.message and " N" in r.message


@pytest.mark.slow
def test_fixed_sinkage_testbed_digs_at_the_fixed_sinkage():
    # The paper's testbed: the carriage holds the wheel at 15 mm and drives it (no traction constraint).
    p = base_problem(soil=presets.soil("icra2019"), sinkage_mode="fixed", fixed_sinkage=0.015,
                     constraints=Constraints(enforce_traction=False, slip_angle_t=Interval(0, 90 * DEG)),
                     target=targets.depth_width_target(Y, X4, depth=0.012, width=0.07))
    r = solve(p)
    assert r.status == "success", r.message
    assert np.allclose(r.column("sinkage"), 0.015)
    assert np.all(r.column("depth") <= 0.015 + 1e-6)
    assert np.all(r.column("profile_error") < 4e-3)


def test_an_impossible_fixed_sinkage_is_infeasible_without_a_solve():
    p = base_problem(sinkage_mode="fixed", fixed_sinkage=0.02,
                     constraints=Constraints(enforce_traction=False, max_sinkage=0.01))
    r = solve(p)
    assert r.status == "infeasible" and r.message.startswith("sinkage:")
    assert r.solver.multistart_runs == 0


@pytest.mark.slow
def test_more_starts_never_worsen_the_objective():
    p = base_problem(target=targets.one_side_target(Y, X4, depth=0.01, width=0.05, pile_side="right"))
    one = solve(dataclasses.replace(p, solver=SolverOptions(multistart=1)))
    many = solve(dataclasses.replace(p, solver=SolverOptions(multistart=5)))
    assert one.success and many.success
    # on the exact models (the continuation may stop at different levels: within its tolerance)
    assert many.solver.exact_objective <= one.solver.exact_objective * (1 + 1e-4) + 1e-6


def test_a_partly_weighted_target_gives_the_full_grid_mismatch():
    p = base_problem()                                          # weight 0 outside the trench span
    assert 0 < np.count_nonzero(p.target.weight) < len(Y)
    u = np.array([[0.3] * 4, [0.5] * 4, [0.5] * 4])
    j = schedule_objective(p, *u)
    assert j["profile"] == pytest.approx(np.mean(evaluate(p, *u, exact=False)["profile_cost"]), rel=1e-9)


def test_schedule_objective_is_the_nlp_objective(reachable):
    p, r = reachable
    u = np.vstack([r.column("s_t"), r.column("beta_t_deg") * DEG, r.column("s_d")])
    at = dataclasses.replace(p, solver=dataclasses.replace(p.solver, sharpness=r.solver.sharpness))
    j = schedule_objective(at, *u)
    assert j["objective"] == pytest.approx(r.solver.objective, rel=1e-4, abs=1e-6)
    j = schedule_objective(p, *u)
    # the NLP samples only the weighted grid points: the same mismatch as the full grid
    assert j["profile"] == pytest.approx(np.mean(evaluate(p, *u, exact=False)["profile_cost"]), rel=1e-9)
    assert math.isfinite(schedule_objective(p, *u, exact=True)["objective"])


@pytest.mark.slow
def test_an_iteration_limit_is_reported_as_not_converged_not_as_a_result():
    r = solve(base_problem(solver=SolverOptions(multistart=1, max_iter=2)))
    assert r.status == "not-converged" and not r.success
    assert r.message.startswith("IPOPT returned Maximum_Iterations_Exceeded after 2 iterations of its last run "
                                "(solver.max_iter = 2); ")
    assert r.stations and np.all(np.isfinite(r.column("traction_margin")))


def test_exact_shortfalls_are_backed_off_and_re_solved(monkeypatch):
    # Make the "exact" check demand 0.05 N more traction than the NLP: the solver must
    # tighten the stations it finds short and re-solve until the check passes.
    import planner.schedule.solver as sched  # where ScheduleSolver looks verify up

    def stricter(problem, *u, **kw):
        c = dataclasses.replace(problem.constraints, traction_margin=problem.constraints.traction_margin + 0.05)
        return verify(dataclasses.replace(problem, constraints=c), *u, **kw)

    monkeypatch.setattr(sched, "verify", stricter)
    # near the most this rover can pull on Toyoura sand (~6.6 N), so the margin is active
    p = base_problem(constraints=Constraints(traction_margin=6.4, slip_angle_t=Interval(0, 90 * DEG)))
    r = sched.solve(p)
    assert r.status == "success", r.message
    assert "back-off round" in r.message
    assert np.all(r.column("net_traction") >= 6.45 - 1e-3)


def test_multistart_reaches_the_low_angle_basin_of_the_testbed():
    """The coarse grid's best points (beta ~ +-90 deg, a too-deep 15 mm trench) are a poorer local
    minimum; what the solver returns (multi-start over the slip-angle regimes, sharpness continuation,
    exact grid search) is in the low-angle basin: |beta| <= 10 deg, a 12 mm flat trench, <= 0.69 mm RMS."""
    from planner.spec import load_problem

    problem = load_problem(str(Path(__file__).resolve().parents[1] / "problems" / "testbed.yaml"))
    assert problem.constraints.slip_angle_t.lo < -1.5 and problem.constraints.slip_angle_t.hi > 1.5
    result = solve(problem)
    assert result.success
    st = result.stations[0]
    assert abs(st.beta_t_deg) < 15.0
    assert abs(st.depth - 0.012) < 0.001
    assert st.profile_error < 0.00069
    assert result.solver.exact_objective <= result.solver.grid_exact_objective


def test_energy_tie_break_prices_energy_only_where_the_spec_does_not():
    """The first solve's energy price (planner.schedule.nlp.ENERGY_TIE_BREAK) never overrides a spec's own price."""
    from planner.schedule.nlp import ENERGY_TIE_BREAK

    p = base_problem()
    nlp = ScheduleSolver(p).nlp

    def energy_weight(q, tie_break):
        return float(nlp.layout.split(nlp.params(q, tie_break=tie_break))["weights"][2])

    assert p.weights.energy == 0.0
    assert energy_weight(p, False) == 0.0
    assert energy_weight(p, True) == ENERGY_TIE_BREAK
    priced = dataclasses.replace(p, weights=Weights(energy=1e-3))
    assert energy_weight(priced, True) == energy_weight(priced, False) == 1e-3


def test_a_later_anchor_runs_a_grid_seed_only_from_a_clearly_better_basin():
    """planner.schedule.starts._other_basins: the warm anchor solution keeps its basin unless a grid point of
    another slip-angle basin scores clearly better on the exact models (then that seed is re-run)."""
    from planner.schedule.evaluation import grid_evaluation, station_score
    from planner.schedule.starts import (BASIN_MARGIN, _basin_spread, _other_basins, _top_points, coarse_grid, initial_x,
                                station_problem)

    p = base_problem()
    sp = station_problem(p, 0)
    grid = coarse_grid(sp)
    score = station_score(sp, grid_evaluation(sp, grid, exact=True))[0]
    lay = ScheduleSolver(sp).nlp.layout
    spread = _basin_spread(grid)
    top = _top_points(score, grid, 2)
    best = top[0]

    def warm_at(j):
        return {"ok": True, "x": initial_x(sp, lay, grid[:, j:j + 1])}

    # sitting on the best grid point: no other basin beats it
    assert _other_basins(sp, score, grid, warm_at(best), lay, 2, spread) == []
    # sitting on a much worse point of another basin: the best point's basin is re-run
    far = [j for j in np.argsort(score)[::-1] if np.isfinite(score[j]) and abs(grid[1, j] - grid[1, best]) >= spread
           and score[j] > score[best] * (1 + 2 * BASIN_MARGIN) + 1e-3][0]
    assert best in _other_basins(sp, score, grid, warm_at(far), lay, 2, spread)
    # a failed warm run guards nothing: every seed is run
    assert _other_basins(sp, score, grid, {"ok": False}, lay, 2, spread) == top


@pytest.mark.slow
def test_iterations_are_split_by_kind_of_run():
    """solver.iterations = one-station anchor runs + full NLP from the starts + refinement runs; a
    constant target's full run starts at its optimum, a ramp's does not; the split survives JSON."""
    from planner.result import Result

    x = tuple(np.linspace(0.0, 0.06, 7))
    flat = solve(base_problem(stations=x, target=targets.depth_width_target(Y, x, depth=0.01, width=0.06)))
    ramp = solve(base_problem(stations=x, target=targets.depth_ramp_target(Y, x, depth_start=0.004,
                                                                            depth_end=0.013, width=0.06)))
    for r in (flat, ramp):
        st = r.solver
        assert st.iterations == st.iterations_one_station + st.iterations_full + st.iterations_refinement
        assert st.iterations_one_station > 0 and st.iterations_full > 0
        back = Result.from_dict(json.loads(json.dumps(r.to_dict()))).solver
        assert (back.iterations_one_station, back.iterations_full, back.iterations_refinement) == (
            st.iterations_one_station, st.iterations_full, st.iterations_refinement)
    assert flat.solver.iterations_full <= 2 < ramp.solver.iterations_full


def _small_ramp() -> Problem:
    x = tuple(np.linspace(0.0, 0.06, 7))
    return base_problem(stations=x, target=targets.depth_ramp_target(Y, x, depth_start=0.004, depth_end=0.013,
                                                                     width=0.06))


def _without_rough_runs(monkeypatch):
    from planner.schedule.nlp import NLP

    run = NLP.run
    monkeypatch.setattr(NLP, "run", lambda self, *a, rough=False, **k: run(self, *a, **k))


@pytest.mark.slow
def test_the_rough_first_run_is_a_stepping_stone(monkeypatch):
    """The first full run stops early (planner.schedule.nlp.ROUGH_TOL) when a continuation follows, and the
    schedule returned is as good as without that stop: same exact objective to IPOPT's tolerance.
    (Where the early stop sits at a saddle -- k10-front -- the convexity guard solves on; the
    regression goldens hold that spec at 0.4344 against 0.4786 without the guard.)"""
    p = _small_ramp()
    rough = solve(p)
    _without_rough_runs(monkeypatch)
    full = solve(p)
    assert rough.success and full.success
    assert rough.solver.iterations_full < full.solver.iterations_full
    assert rough.solver.return_status == "Solve_Succeeded"
    assert rough.solver.exact_objective == pytest.approx(full.solver.exact_objective, rel=1e-6)


@pytest.mark.slow
def test_a_rough_run_that_stays_the_best_is_solved_to_tol(monkeypatch):
    """Without a continuation level to replace it, the stepping stone is re-solved warm to solver.tol:
    IPOPT's status is a full success and the objective the converged run's."""
    monkeypatch.setattr(ScheduleSolver, "_continuation",
                        lambda self, problem, best, report, progress: (best, report, []))
    p = _small_ramp()
    rough = solve(p)
    _without_rough_runs(monkeypatch)
    full = solve(p)
    assert rough.solver.return_status == full.solver.return_status == "Solve_Succeeded"
    assert rough.solver.iterations_refinement > 0 == full.solver.iterations_refinement
    assert rough.solver.objective == pytest.approx(full.solver.objective, rel=1e-6)
    assert rough.solver.exact_objective == pytest.approx(full.solver.exact_objective, rel=1e-6)


def test_the_convexity_guard_reads_ipopts_last_regularisation():
    from planner.schedule.nlp import _last_step_unregularised

    assert _last_step_unregularised({"iterations": {"regularization_size": [0.0, 100.0, 0.0]}})
    assert not _last_step_unregularised({"iterations": {"regularization_size": [0.0, 0.0, 364088.9]}})
    assert not _last_step_unregularised({})
