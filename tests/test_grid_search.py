"""Exact grid search (planner.schedule.grid_search) and the sharpness continuation against it (planner.schedule)."""

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from planner.spec import targets
from planner.schedule.evaluation import grid_evaluation, station_objective, station_penalty
from planner.schedule.grid_search import grid_axes, grid_search
from planner.schedule.nlp import schedule_objective
from planner.problem import Constraints, Interval, Problem, SolverOptions, Weights
from planner.schedule import solve
from planner.spec import load_problem
from planner.schedule.verify import verify

ROVER = presets.rover("k10-mini")
Y = targets.lateral_grid(ROVER.wheel, points=41)
X3 = (0.0, 0.01, 0.02)


def ramp_problem() -> Problem:
    """Three stations of a ramp with rate limits that bind on a coarse grid, and a real smoothness weight."""
    return Problem(name="g", soil=presets.soil("toyoura"), rover=ROVER, trenching_wheel="rear-left", stations=X3,
                   speed=0.03, target=targets.depth_ramp_target(Y, X3, depth_start=0.004, depth_end=0.012, width=0.06),
                   constraints=Constraints(traction_margin=0.5, slip_angle_t=Interval(0.0, 60 * DEG),
                                           rate_slip_ratio_t=1.5, rate_slip_angle_t=60 * DEG, rate_slip_ratio_d=3.0),
                   weights=Weights(smoothness=0.05, energy=1e-3))


@pytest.mark.slow
def test_the_dynamic_programme_finds_the_best_of_all_grid_schedules():
    """Against plain enumeration of every (point, point, point) schedule with its rate limits."""
    p, shape = ramp_problem(), (4, 3, 2)
    best = grid_search(p, shape, exact=True)
    ax = grid_axes(p, shape)
    grid = np.array(list(itertools.product(*ax))).T                    # same (s, beta, s_d) order as meshgrid ij
    ev = grid_evaluation(p, grid, exact=True)
    local = np.where(station_penalty(p, ev)[None, :] <= 0, station_objective(p, ev), np.inf)
    c, dt = p.constraints, np.diff(p.t)
    limit = np.array([c.rate_slip_ratio_t, c.rate_slip_angle_t, c.rate_slip_ratio_d])
    brute, feasible_transitions = np.inf, 0
    for path in itertools.product(range(grid.shape[1]), repeat=p.n_stations):
        u = grid[:, path]
        d = np.diff(u, axis=1)
        if np.any(np.abs(d) > limit[:, None] * dt + 1e-12):
            continue
        feasible_transitions += 1
        j = sum(local[k, i] for k, i in enumerate(path)) + p.weights.smoothness * np.sum(d * d / dt) / dt.sum()
        brute = min(brute, j)
    assert 0 < feasible_transitions < grid.shape[1] ** p.n_stations   # the rate limits bind somewhere
    assert np.isfinite(brute)
    assert best.objective == pytest.approx(brute, rel=1e-12)
    # the schedule it returns has that objective (the NLP's J on the exact models) and verifies
    assert schedule_objective(p, *best.u, exact=True)["objective"] == pytest.approx(best.objective, rel=1e-9)
    assert verify(p, *best.u).passed


def test_slip_angles_of_the_grid_are_whole_degrees_including_the_10_deg_switch():
    p = load_problem(str(Path(__file__).resolve().parents[1] / "problems" / "testbed.yaml"))
    beta = grid_axes(p)[1] / DEG
    np.testing.assert_allclose(beta, np.round(beta), atol=1e-9)
    assert 10.0 in np.round(beta, 9) and 80.0 in np.round(beta, 9)


def test_no_feasible_grid_point_gives_an_infinite_objective():
    p = dataclasses.replace(ramp_problem(), soil=presets.soil("icra2019"))   # cannot keep traction
    g = grid_search(p, (3, 3, 2))
    assert not g.found and g.objective == np.inf


@pytest.mark.slow
def test_the_continuation_lowers_the_exact_objective_of_the_polyline_spec(monkeypatch):
    """The shipped polyline spec (3 of its stations): its optimum lies against the 10 deg regime switch
    of the trench model (beta -> -10 deg); the smooth model at sharpness 1 stops short of it. The
    continuation climbs to a few hundred and lowers J on the exact models by ~5 %."""
    import planner.schedule.solver as schedule

    p = load_problem(str(Path(__file__).resolve().parents[1] / "problems" / "polyline.yaml"))
    p = dataclasses.replace(p, stations=p.stations[:3], target=dataclasses.replace(p.target, z=p.target.z[:3]))
    r = solve(p)
    s = r.solver
    assert r.success and s.schedule_source == "nlp"
    assert s.sharpness >= 64                                       # the continuation climbed
    assert s.exact_objective < s.grid_exact_objective
    # the schedule reported is the one scored: J on the exact models of the listed stations
    u = np.vstack([r.column("s_t"), r.column("beta_t_deg") * DEG, r.column("s_d")])
    assert schedule_objective(p, *u, exact=True)["objective"] == pytest.approx(s.exact_objective, rel=1e-9)
    monkeypatch.setattr(schedule, "MAX_SHARPNESS", p.solver.sharpness)   # no continuation
    base = solve(p).solver
    assert base.sharpness == p.solver.sharpness
    assert s.exact_objective < 0.97 * base.exact_objective


@pytest.mark.slow
def test_the_grid_schedule_is_returned_when_it_beats_the_nlp_on_the_exact_models():
    """The testbed under the paper reading: its exact optimum lies against the 10 deg switch, which the
    degree grid holds exactly (10.000 deg, 0.685 mm RMS); the NLP's continuation ends just short of it
    (9.996 deg) or in the 87 deg basin, so the grid's schedule is returned, verified, with its J."""
    p = load_problem(str(Path(__file__).resolve().parents[1] / "problems" / "testbed.yaml"))
    p = dataclasses.replace(p, trench_model="paper")
    r = solve(p)
    s = r.solver
    assert r.success and s.schedule_source == "grid-search"
    assert s.exact_objective == s.grid_exact_objective
    assert np.sqrt(s.exact_objective) < 0.69                        # RMS [mm]
    beta = r.column("beta_t_deg")
    np.testing.assert_allclose(np.abs(beta), 10.0, atol=1e-9)
    u = np.vstack([r.column("s_t"), beta * DEG, r.column("s_d")])
    assert verify(p, *u).passed
    assert schedule_objective(p, *u, exact=True)["objective"] == pytest.approx(s.exact_objective, rel=1e-9)
    assert "exact grid search" in r.message
