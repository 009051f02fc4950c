"""The shipped problems/*.yaml: every one loads, says what it shows, and the claims in their comments hold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from dynamics.trench import classify_shape, evaluate_trench
from planner.spec import load_spec

PROBLEMS = sorted((Path(__file__).resolve().parents[1] / "problems").glob("*.yaml"))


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
    assert problems["k10-rear"].trenching_wheel.startswith("rear")
    assert problems["k10-front"].trenching_wheel.startswith("front")
    assert problems["cable-trench"].target.kind.startswith("one-side")
    assert problems["depth-ramp"].target.kind == "ramp"
    assert problems["infeasible"].constraints.enforce_traction


def test_testbed_comment_a_12_mm_pointed_trench_is_out_of_reach_at_15_mm_sinkage():
    """The testbed spec asks for a flat bottom because pointed ones at h0 = 15 mm are 14-15 mm deep."""
    soil, wheel = presets.soil("icra2019"), presets.wheel("k10-mini")
    s, b = np.meshgrid(np.linspace(-1.0, 0.95, 40), np.linspace(-90.0, 90.0, 61), indexing="ij")
    r = evaluate_trench(soil, wheel, sinkage=np.full(s.size, 0.015), slip_ratio=s.ravel(),
                        slip_angle=b.ravel() * DEG, y_grid=tuple(np.linspace(-0.12, 0.12, 41)))
    shapes = np.array([classify_shape(w, q) for w, q in zip(r["bottom_width"], r["step_width"])])
    pointed = shapes == "pointed"
    assert pointed.any()
    assert np.min(r["depth"][pointed]) > 0.0135  # no pointed trench near 12 mm
    assert np.all(s.ravel()[pointed] < -0.9)  # only with a (nearly) locked wheel
    flat12 = (shapes == "flat") & (np.abs(r["depth"] - 0.012) < 0.0005)
    assert flat12.any()  # while 12 mm flat bottoms exist
