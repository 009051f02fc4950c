"""The ``reference`` trench reading against the authors' implementation on the paper's 75-case grid (issue 8).

Data: tests/data/trench_reference_paper_grid.json (its "about" header names the source: the seed
paper's authors' soil-flow implementation). Every case must agree within 0.01 mm in depth, bottom
width, step width and height and both pile heights, in surface height at every lateral position,
and in shape class. The choices the data shows are written beside the equations in
dynamics/trench_reference.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from dynamics.params import DEG
from dynamics.presets import soil, wheel
from dynamics.trench import DEFAULT_TRENCH_MODEL, classify_shape, evaluate_trench, trench_profile

DATA = Path(__file__).resolve().parent / "data" / "trench_reference_paper_grid.json"
SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")
TOL = 1e-5  # 0.01 mm
FIELDS = ("depth", "bottom_width", "step_width", "step_height", "pile_left", "pile_right")


@pytest.fixture(scope="module")
def grid_data():
    return json.loads(DATA.read_text())


def _evaluate(cases, trench_model, y_grid):
    return evaluate_trench(SOIL, WHEEL, sinkage=[c["sinkage"] for c in cases],
                           slip_ratio=[c["slip_ratio"] for c in cases],
                           slip_angle=[c["slip_angle_deg"] * DEG for c in cases], y_grid=y_grid,
                           trench_model=trench_model)


def _errors(cases, res, y_grid):
    """Per case: the largest error [m] of each field and of the surface height on ``y_grid``; shape match."""
    out = []
    for i, c in enumerate(cases):
        e = {k: abs(float(res[k][i]) - c[k]) for k in FIELDS}
        e["surface"] = float(np.max(np.abs(res["z"][i] - np.interp(y_grid, c["y"], c["z"]))))
        e["shape"] = classify_shape(res["bottom_width"][i], res["step_width"][i]) == c["shape"]
        out.append(e)
    return out


def _lateral_positions(cases):
    """A 0.05 mm grid over every disturbed band plus every vertex of the data and its midpoints."""
    pts = [np.linspace(-0.13, 0.13, 5201)]
    for c in cases:
        y = np.asarray(c["y"][1:-1])  # the first and last points are far-field flat ground
        pts += [y, (y[1:] + y[:-1]) / 2]
    return np.unique(np.concatenate(pts))


def test_data_file_keeps_its_header_and_the_papers_grid(grid_data):
    assert "authors' public implementation" in grid_data["about"]
    p = grid_data["parameters"]
    assert (p["wheel_radius"], p["wheel_width"], p["grouser_height"], p["grouser_volume_fraction_zeta"]) == (
        WHEEL.radius, WHEEL.width, WHEEL.grouser_height, WHEEL.grouser_fill)
    assert p["friction_angle_deg"] == pytest.approx(SOIL.friction_angle / DEG, abs=1e-12)
    cases = grid_data["cases"]
    assert len(cases) == 75
    assert sorted({c["sinkage"] for c in cases}) == [0.005, 0.015, 0.025]
    assert sorted({c["slip_angle_deg"] for c in cases}) == [0.0, 22.5, 45.0, 67.5, 90.0]
    assert sorted({c["slip_ratio"] for c in cases}) == [-1.0, -0.5, 0.0, 0.8, 0.9]
    assert {c["shape"] for c in cases} == {"pointed", "flat", "stepped"}


def test_reference_reproduces_every_case(grid_data):
    """Issue 8, item 1: all 75 cases within 0.01 mm in every field and at every lateral position."""
    cases = grid_data["cases"]
    y = _lateral_positions(cases)
    errs = _errors(cases, _evaluate(cases, "reference", y), y)
    bad = [(i, {k: v for k, v in e.items() if k == "shape" and not v or k != "shape" and v > TOL})
           for i, e in enumerate(errs)]
    bad = [b for b in bad if b[1]]
    assert not bad, bad
    # measured when written: every field within 1e-10 m
    assert max(e[k] for e in errs for k in (*FIELDS, "surface")) <= 1e-9


def test_reference_totals_and_rotated_area(grid_data):
    """Eq. 1 with parabolic side regions (A_tot) and eq. 3 with omega = 0 for the locked wheel."""
    for c in grid_data["cases"][::7]:
        p = trench_profile(SOIL, WHEEL, c["sinkage"], c["slip_ratio"], c["slip_angle_deg"] * DEG)
        assert p.total_area == pytest.approx(c["total_area"], rel=1e-8)
    locked = trench_profile(SOIL, WHEEL, 0.005, -1.0, 67.5 * DEG)
    assert locked.rotated_area == 0.0 and locked.shape == "flat"  # no grouser soil: no (empty) step
    spun = trench_profile(SOIL, WHEEL, 0.005, -0.5, 67.5 * DEG)
    assert spun.shape == "stepped" and spun.step_height == 0.0  # the implementation's empty step


def test_the_paper_reading_does_not_reproduce_the_grid(grid_data):
    """The comparison discriminates: today's reading misses most cases (issue 8: profile agreement in
    15 of 75 and shape class in 56 of 75 by its measure)."""
    cases = grid_data["cases"]
    y = _lateral_positions(cases)
    errs = _errors(cases, _evaluate(cases, "paper", y), y)
    within = [all(e[k] <= TOL for k in (*FIELDS, "surface")) and e["shape"] for e in errs]
    assert sum(within) <= 20
    assert 45 <= sum(e["shape"] for e in errs) <= 65


def test_reference_is_the_default():
    assert DEFAULT_TRENCH_MODEL == "reference"
    a = trench_profile(SOIL, WHEEL, 0.015, 0.0, 45 * DEG)
    b = trench_profile(SOIL, WHEEL, 0.015, 0.0, 45 * DEG, trench_model="reference")
    assert np.array_equal(a.y, b.y) and np.array_equal(a.z, b.z)


# -- the choices beyond the data (dynamics/trench_reference.py, "Not in the data") -----------------


def test_the_shelf_rises_at_most_to_the_surface():
    """Extreme slip at an intermediate angle: the step reaches the surface, then widens (F(q, d) = A)."""
    p = trench_profile(SOIL, WHEEL, 0.0222, 0.989, 14.7 * DEG)
    assert p.shape == "stepped"
    assert np.max(p.z[(p.y > p.pile_left_y) & (p.y < p.pile_right_y)]) <= 1e-12
    assert abs(p.net_area) <= 1e-12 * p.total_area


def test_a_pointed_trench_with_a_peak_outside_its_pile_is_recomputed_flat():
    """Deep sinkage, almost all soil carried (beta ~ 0): eqs. 5-7 would give negative peaks."""
    p = trench_profile(SOIL, WHEEL, 0.0385, 0.987, 0.3 * DEG)
    assert p.shape == "flat"
    assert p.pile_left >= 0 and p.pile_right >= 0 and p.depth <= 0.0385
    assert abs(p.net_area) <= 1e-12 * p.total_area
    assert math.isclose(p.pile_left, p.pile_right, rel_tol=1e-6)
