"""Closed-loop replanning against a simulated rover (planner.robust.replan, trenchplan replan)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from helpers import PROBLEMS, base_problem, run_cli
from planner.calibration import FitSettings, Trials, fit
from planner.errors import UsageError
from planner.robust.replan import Noise, outcome, replan
from planner.robust.replan_output import parse_estimate, parse_noise, replan_file
from planner.robust.solver import schedule_rows
from planner.schedule import solve
from planner.spec import load_problem

SPEC = PROBLEMS / "depth-ramp.yaml"


def test_noise_and_estimate_arguments():
    assert parse_noise(None) == Noise()
    assert parse_noise("0") == Noise(0.0, 0.0, 0.0)
    assert parse_noise("force=0.5,depth=0.001") == Noise(sinkage=Noise().sinkage, force=0.5, depth=0.001)
    assert parse_estimate("k_phi=20%,friction_angle_deg=1.5") == {"k_phi": ("rel", 0.2),
                                                                  "friction_angle_deg": ("abs", 1.5)}
    for bad in ("force=-1", "force=x", "speed=1", "force"):
        with pytest.raises(UsageError, match="--noise"):
            parse_noise(bad)
    for bad in ("k_phii=1", "k_phi=150%", "k_phi=0", "k_phi=x"):
        with pytest.raises(UsageError, match="--estimate"):
            parse_estimate(bad)


@pytest.mark.parametrize("args, says", [
    (["--every", "0"], "--every = 0"),
    (["--noise", "force=-1"], "--noise force = -1"),
    (["--estimate", "cohesion=150%"], "--estimate cohesion"),
    (["--truth-soil", "moon"], "moon"),
])
def test_bad_replan_arguments_exit_2_with_one_line_and_write_nothing(tmp_path, args, says):
    out = tmp_path / "out"
    full = ["replan", SPEC, "--out", out, "--truth-soil", "toyoura"] + args
    if "--truth-soil" in args:
        full = ["replan", SPEC, "--out", out] + args
    r = run_cli(*full)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and says in lines[0], r.stderr
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.slow
def test_a_regularised_fit_to_exact_measurements_recovers_the_soil():
    prior = presets.soil("toyoura")
    truth = prior.replace(k_phi=prior.k_phi * 1.4, sinkage_exponent=prior.sinkage_exponent + 0.1,
                          friction_angle=prior.friction_angle - 2 * DEG)
    problem = dataclasses.replace(base_problem(), soil=truth)
    u = np.vstack([np.linspace(0.3, 0.7, 4), np.linspace(0.0, 0.4, 4), np.full(4, 0.3)])
    from planner.robust.replan import _wheel_readings
    from planner.schedule.evaluation import evaluate

    m = _wheel_readings(problem, u, evaluate(problem, *u, exact=True))
    trials = Trials(slip_angle=u[1], slip_ratio=u[0], load=m["Fz"], Fx=m["Fx"], Fy=m["Fy"], sinkage=m["sinkage"],
                    depth=m["depth"])
    names = ("k_phi", "sinkage_exponent", "friction_angle")
    loose = FitSettings(sigma_force=0.05, sigma_sinkage=1e-4, sigma_depth=1e-4, starts=1, model="closed-form",
                        prior=(("k_phi", 0.5 * prior.k_phi), ("sinkage_exponent", 0.2), ("friction_angle", 4 * DEG)))
    res = fit(trials, problem.rover.wheel, prior, names, settings=loose)
    assert res.objective < 0.01 * res.base_objective
    # phi is pinned by the forces and the depth; k_phi and n trade off at one sinkage (k_phi z^n), so the
    # fit is judged by what it predicts there: the measurements, to well within their sigmas
    assert abs(res.soil.friction_angle - truth.friction_angle) < abs(prior.friction_angle - truth.friction_angle) / 10
    for key, sigma in (("Fx", 0.05), ("Fy", 0.05), ("sinkage", 1e-4), ("depth", 1e-4)):
        measured = trials.sinkage if key == "sinkage" else getattr(trials, key) if key != "depth" else trials.depth
        assert np.max(np.abs(res.prediction[key] - measured)) < sigma, key
    # a tight prior holds the estimate at the prior soil
    tight = dataclasses.replace(loose, prior=tuple((n, s * 1e-4) for n, s in loose.prior))
    held = fit(trials, problem.rover.wheel, prior, names, settings=tight)
    assert held.soil.k_phi == pytest.approx(prior.k_phi, rel=1e-3)


@pytest.mark.slow
def test_replan_without_noise_on_the_planned_soil_reproduces_the_open_loop_plan():
    p = load_problem(SPEC)
    r = replan(p, p.soil, every=7, noise=Noise(0.0, 0.0, 0.0))
    assert len(r.segments) == 3 and not any(s.updated for s in r.segments)
    assert all(s.status == "success" for s in r.segments[:-1])
    o, c = r.open_loop, r.closed_loop
    for k in ("s_t", "beta_t_deg"):  # re-solved warm to IPOPT's tol (1e-6): the schedule moves by ~1e-5
        np.testing.assert_allclose(c[k], o[k], atol=1e-4, err_msg=k)
    assert c["status"] == o["status"] == "success"
    assert c["rms_error"] == pytest.approx(o["rms_error"], abs=1e-6)
    # the open loop is the plain solve's schedule, judged on the (same) truth soil
    u = schedule_rows(solve(p))
    assert outcome(p, u)["rms_error"] == pytest.approx(o["rms_error"], abs=1e-9)


@pytest.mark.slow
def test_replan_example_meets_the_tolerance_the_open_loop_misses(tmp_path):
    """docs/robust.md's example: the plan for Toyoura driven on a soil moved by the calibration's spread."""
    result, paths = replan_file(PROBLEMS / "replan-ramp.yaml", str(PROBLEMS / "soils" / "toyoura-truth.yaml"),
                                tmp_path, every=3)
    o, c = result.open_loop, result.closed_loop
    assert o["status"] == "target-not-reached" and o["rms_error"] > result.target_tolerance
    assert c["status"] == "success" and c["rms_error"] <= result.target_tolerance
    assert c["least_traction_margin"] >= 0
    # the stations driven before the first update are the open loop's; every later one is closer to the target
    k = len(result.segments[0].stations)
    np.testing.assert_allclose(c["errors"][:k], o["errors"][:k], atol=1e-9)
    assert np.all(np.asarray(c["errors"][k:]) < np.asarray(o["errors"][k:]))
    # the estimate moves from the prior towards the truth in phi, which the forces and depths pin
    phi = [s.estimate["friction_angle_deg"] for s in result.segments]
    assert abs(phi[-1] - result.truth["friction_angle_deg"]) < abs(result.prior["friction_angle_deg"]
                                                                    - result.truth["friction_angle_deg"])
    data = json.loads(paths["replan.json"].read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert data["success"] is True and len(data["segments"]) == len(result.segments)
    assert {"replan_trench.png", "replan_estimate.png"} <= set(paths)
