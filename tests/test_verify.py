"""Exact-model verification: agrees with the dynamics models and names violated groups."""

import math

import numpy as np
import pytest

from dynamics import presets
from dynamics import rover as rv
from dynamics.params import DEG
from dynamics.trench import evaluate_trench
from dynamics.wheel import evaluate_wheel
from planner.spec import targets
from planner.schedule.evaluation import evaluate
from planner.problem import Constraints, Interval, Problem
from planner.schedule.verify import verify

ROVER = presets.rover("k10-mini")
SOIL = presets.soil("toyoura")
Y = targets.lateral_grid(ROVER.wheel, points=41)
X = (0.0, 0.01, 0.02)
S_T = np.array([0.3, -0.5, 0.8])
BETA = np.array([20.0, 45.0, 70.0]) * DEG
S_D = np.array([0.6, 0.4, 0.8])


def problem(**kw) -> Problem:
    args = dict(name="v", soil=SOIL, rover=ROVER, trenching_wheel="front-right", stations=X, speed=0.03,
                target=targets.depth_width_target(Y, X, depth=0.01, width=0.06),
                constraints=Constraints(traction_margin=0.0))
    args.update(kw)
    return Problem(**args)


@pytest.fixture(scope="module")
def exact():
    return evaluate(problem(), S_T, BETA, S_D, exact=True)


def test_sinkages_come_from_the_exact_wheel_roots(exact):
    load = rv.static_loads(ROVER)["front-right"]
    w = evaluate_wheel(SOIL, ROVER.wheel, slip_ratio=S_T, slip_angle=BETA, load=np.full(3, load))
    assert np.allclose(exact["z_t"], w["sinkage"], rtol=1e-9, atol=1e-12)
    assert np.allclose(exact["torque_t"], w["torque"], rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(exact["res_t"])) < 1e-6 * load


def test_profiles_are_the_exact_trench_model(exact):
    t = evaluate_trench(SOIL, ROVER.wheel, sinkage=exact["z_t"], slip_ratio=S_T, slip_angle=BETA, y_grid=Y)
    assert np.allclose(exact["depth"], t["depth"], atol=1e-12)
    assert exact["z"].shape == t["z"].shape
    assert np.allclose(exact["z"], t["z"], atol=1e-12)


def test_net_traction_is_the_sum_of_the_wheels_pulls_in_the_travel_direction(exact):
    load = rv.static_loads(ROVER)
    t = evaluate_wheel(SOIL, ROVER.wheel, slip_ratio=S_T, slip_angle=BETA, load=np.full(3, load["front-right"]))
    d = evaluate_wheel(SOIL, ROVER.wheel, slip_ratio=S_D, slip_angle=np.zeros(3), load=np.full(3, load["rear-left"]))
    trench = t["Fx"] * np.cos(BETA) - t["Fy"] * np.sin(BETA) - t["bulldozing"] * np.cos(BETA)
    expected = trench + 3 * (d["Fx"] - d["bulldozing"])             # equal loads on the K10 mini
    assert np.allclose(exact["net_traction"], expected, rtol=1e-9, atol=1e-9)


def test_a_feasible_schedule_passes_and_reports_zero_violations(exact):
    ok = exact["net_traction"] >= 0
    assert ok.any()
    k = int(np.argmax(exact["net_traction"]))
    p = problem(stations=(0.0,), target=targets.depth_width_target(Y, (0.0,), depth=0.01, width=0.06))
    rep = verify(p, S_T[[k]], BETA[[k]], S_D[[k]])
    assert rep.passed and rep.worst_group == "" and rep.worst_violation < 1e-6
    assert "all constraint groups hold" in rep.message()


def test_a_traction_shortfall_is_reported_with_its_size_and_station(exact):
    margin = float(np.max(exact["net_traction"])) + 0.5
    rep = verify(problem(constraints=Constraints(traction_margin=margin)), S_T, BETA, S_D)
    assert not rep.passed and rep.worst_group == "traction"
    assert rep.violations["traction"] == pytest.approx(margin - exact["net_traction"])
    k = int(np.argmax(rep.violations["traction"]))
    assert rep.message().startswith("traction: violated by") and f"station {k}" in rep.message()


def test_bounds_and_rates_are_checked_relative_to_their_limits():
    c = Constraints(enforce_traction=False, slip_ratio_t=Interval(-0.6, 0.6), rate_slip_angle_t=30 * DEG)
    rep = verify(problem(constraints=c), S_T, BETA, S_D)
    assert rep.groups["bounds"] == pytest.approx((0.8 - 0.6) / 1.2)
    dt = np.diff(problem().t)
    assert rep.groups["rates"] == pytest.approx(np.max(np.abs(np.diff(BETA)) / dt - 30 * DEG) / (30 * DEG))
    assert rep.groups["traction"] == 0.0


def test_sinkage_and_torque_limits():
    c = Constraints(enforce_traction=False, max_sinkage=0.005, max_torque=0.05)
    rep = verify(problem(constraints=c), S_T, BETA, S_D)
    ev = rep.evaluation
    deepest = np.maximum.reduce([ev["z_t"], ev["z_df"], ev["z_dr"]])
    assert rep.groups["sinkage"] == pytest.approx(np.max(deepest) - 0.005)
    assert rep.groups["torque"] == pytest.approx(np.max(ev["max_torque"]) - 0.05)
    assert math.isfinite(rep.worst_violation)


def test_slip_sinkage_follows_the_wheel_models_load_convention():
    # Dissertation eq. 3.29: h0 carries the load at s = 0, the wheel runs at h0 + c4 s.
    soil = presets.soil("lunar")
    assert soil.slip_sinkage > 0
    p = problem(soil=soil, slip_sinkage=True)
    ev = evaluate(p, S_T, BETA, S_D, exact=True)
    load = rv.static_loads(ROVER)["front-right"]
    w = evaluate_wheel(soil, ROVER.wheel, slip_ratio=S_T, slip_angle=BETA, load=np.full(3, load), slip_sinkage=True)
    assert np.allclose(ev["z_t"], w["sinkage"], rtol=1e-9)
    assert np.all(ev["z_t"][S_T > 0] > ev["h0_t"][S_T > 0])
    assert np.max(np.abs(ev["res_t"])) < 1e-6 * load          # the static state carries the load
    assert verify(p, S_T, BETA, S_D).groups["load-balance"] < 1e-6


def test_a_free_pivot_would_move_the_rocker_moment_onto_the_trenching_wheel():
    # front trenching wheel: +M / L; rear: -M / L (M nose-down); its sinkage follows its load
    for position, sign in (("front-right", 1.0), ("rear-right", -1.0)):
        ev = evaluate(problem(trenching_wheel=position), S_T, BETA, S_D, exact=True)
        assert np.allclose(ev["load_shift_t"], sign * ev["rocker_moment"] / ROVER.wheelbase)
        deeper = ev["load_shift_t"] > 0
        assert np.all((ev["z_free_t"] > ev["z_t"]) == deeper)
