"""The shipped problems/*.yaml: every one loads, says what it shows, and the claims in their comments hold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from dynamics.trench import classify_shape, evaluate_trench
from planner.spec import load_spec

#: The single-pass specs (``task:`` specs are multi-pass tasks: tests/test_tasks.py).
PROBLEMS = sorted(p for p in (Path(__file__).resolve().parents[1] / "problems").glob("*.yaml")
                  if not p.read_text().count("\ntask:"))


def test_at_least_six_problems_ship():
    assert len(PROBLEMS) >= 6


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_problem_loads_and_starts_with_a_comment_saying_what_it_shows(path):
    assert path.read_text().lstrip().startswith("#")
    problem = load_spec(path).to_problem()
    assert problem.name == path.stem
    assert len(problem.description) > 80
    assert problem.target.z_array().shape == (problem.n_stations, len(problem.target.y))


def test_the_set_covers_the_issue_list():
    problems = {p.stem: load_spec(p).to_problem() for p in PROBLEMS}
    testbed = problems["testbed"]
    assert testbed.sinkage_mode == "fixed" and testbed.fixed_sinkage == pytest.approx(0.015)
    assert not testbed.constraints.enforce_traction
    assert np.max(-testbed.target.z_array()) == pytest.approx(0.012)
    assert testbed.soil.name == "icra2019" and testbed.trenching_wheel == "front-right"
    # front vs rear: the same problem but for the trenching wheel (the same side's rear / front), free pivots
    rear, front = problems["k10-rear"], problems["k10-front"]
    assert (rear.trenching_wheel, front.trenching_wheel) == ("rear-right", "front-right")
    assert rear.load_model == front.load_model == "free-pivot"
    for field in ("soil", "rover", "target", "constraints", "weights", "stations", "speed", "solver"):
        assert getattr(rear, field) == getattr(front, field), field
    # cable trench: one side kept clean (the left one), 13 mm deep
    cable = problems["cable-trench"]
    assert cable.target.kind == "one-side-left" and np.min(cable.target.z_array()) == pytest.approx(-0.013)
    # depth ramp: the target deepens along the trench from 6 to 12 mm
    ramp = problems["depth-ramp"]
    depth = -np.min(ramp.target.z_array(), axis=1)
    assert ramp.target.kind == "depth-ramp" and np.all(np.diff(depth) >= 0)
    assert depth[[0, -1]] == pytest.approx([0.006, 0.012])
    # infeasible: traction enforced on a 25 mm target (the solve's status is in test_regression_specs)
    bad = problems["infeasible"]
    assert bad.constraints.enforce_traction and np.min(bad.target.z_array()) == pytest.approx(-0.025)


@pytest.mark.parametrize("model", ["reference", "paper"])
def test_testbed_comment_a_12_mm_pointed_trench_is_out_of_reach_at_15_mm_sinkage(model):
    """The testbed spec asks for a flat bottom: at h0 = 15 mm pointed trenches are 14-15 mm deep (paper
    reading, locked wheel only) or absent (reference reading: eqs. 5-7 as printed always exceed h0)."""
    soil, wheel = presets.soil("icra2019"), presets.wheel("k10-mini")
    s, b = np.meshgrid(np.linspace(-1.0, 0.95, 40), np.linspace(-90.0, 90.0, 61), indexing="ij")
    r = evaluate_trench(soil, wheel, sinkage=np.full(s.size, 0.015), slip_ratio=s.ravel(),
                        slip_angle=b.ravel() * DEG, y_grid=tuple(np.linspace(-0.12, 0.12, 41)), trench_model=model)
    shapes = np.array([classify_shape(w, q) for w, q in zip(r["bottom_width"], r["step_width"])])
    pointed = shapes == "pointed"
    if model == "paper":
        assert pointed.any()
        assert np.min(r["depth"][pointed]) > 0.0135  # no pointed trench near 12 mm
        assert np.all(s.ravel()[pointed] < -0.9)  # only with a (nearly) locked wheel
    else:
        assert not pointed.any()
    flat12 = (shapes == "flat") & (np.abs(r["depth"] - 0.012) < 0.0005)
    assert flat12.any()  # while 12 mm flat bottoms exist
