"""Target builders: the shapes, weights and the along-track variation the specs ask for."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynamics import presets
from planner.spec import targets as tg
from planner.spec import parse_spec

Y = np.linspace(-0.09, 0.09, 181)
X = np.linspace(0.0, 1.0, 11)


@settings(max_examples=40, deadline=None)
@given(depth=st.floats(1e-3, 0.05), width=st.floats(0.01, 0.15), frac=st.floats(0.0, 0.9),
       c=st.floats(-0.02, 0.02))
def test_trapezoid_depth_width_and_cross_section_area(depth, width, frac, c):
    bottom = frac * width
    z = tg.depth_width_profile(Y, depth=depth, width=width, bottom_width=bottom, center_y=c)
    assert z.max() <= 0.0 and z.min() >= -depth - 1e-15
    assert np.all(z[np.abs(Y - c) > width / 2] == 0.0)  # undisturbed outside the top width
    # trapezoid area (top + bottom) / 2 * depth, on a fine grid
    yf = np.linspace(-0.2, 0.2, 40001)
    zf = tg.depth_width_profile(yf, depth=depth, width=width, bottom_width=bottom, center_y=c)
    area = -np.trapezoid(zf, yf)
    assert area == pytest.approx(0.5 * (width + bottom) * depth, rel=2e-3)
    # mirror symmetry about the centre line
    zm = tg.depth_width_profile(2 * c - yf, depth=depth, width=width, bottom_width=bottom, center_y=c)
    assert np.allclose(zf, zm)


def test_pointed_vs_flat_bottom():
    pointed = tg.depth_width_profile(Y, depth=0.012, width=0.06)
    flat = tg.depth_width_profile(Y, depth=0.012, width=0.06, bottom_width=0.02)
    assert np.sum(np.isclose(pointed, -0.012)) == 1  # a single deepest point: a V
    assert np.sum(np.isclose(flat, -0.012)) > 10  # 20 mm of flat bottom at 1 mm spacing


def test_polyline_interpolates_and_is_zero_outside():
    pts = [[-0.03, 0.0], [0.0, -0.01], [0.02, -0.01], [0.03, 0.004]]
    z = tg.polyline_profile(Y, pts)
    assert z[np.argmin(np.abs(Y - 0.01))] == pytest.approx(-0.01)
    assert z[np.argmin(np.abs(Y + 0.015))] == pytest.approx(-0.005)
    assert np.all(z[(Y < -0.03) | (Y > 0.03)] == 0.0)
    t = tg.polyline_target(Y, X, pts)
    w = np.asarray(t.weight)
    assert np.all(w[(Y >= -0.03) & (Y <= 0.03)] == 1.0) and np.all(w[Y > 0.031] == 0.0)


@pytest.mark.parametrize("side", ["left", "right"])
def test_one_side_target_penalises_piles_only_on_the_clean_side(side):
    t = tg.one_side_target(Y, X, depth=0.01, width=0.04, pile_side=side, clean_weight=0.5)
    w = np.asarray(t.weight)
    left, right = Y < -0.02 - 1e-9, Y > 0.02 + 1e-9
    pile, clean = (left, right) if side == "left" else (right, left)
    assert np.all(w[pile] == 0.0) and np.all(w[clean] == 0.5)
    assert np.all(w[~(left | right)] == 1.0)
    assert np.all(t.z_array()[:, clean] == 0.0)  # the clean side must stay undisturbed
    with pytest.raises(ValueError, match="pile_side"):
        tg.one_side_target(Y, X, depth=0.01, width=0.04, pile_side="up")


def test_ramp_depth_varies_linearly_and_holds_beyond_its_ends():
    t = tg.depth_ramp_target(Y, X, depth_start=0.005, depth_end=0.015, width=0.06, x_start=0.2, x_end=0.8)
    d = tg.target_depths(t)
    assert d[0] == pytest.approx(0.005) and d[1] == pytest.approx(0.005)  # held before x_start
    assert d[-1] == pytest.approx(0.015) and d[-2] == pytest.approx(0.015)
    assert d[5] == pytest.approx(0.010)  # midway at x = 0.5 m
    assert np.all(np.diff(d) >= -1e-15)
    assert len(t.z) == len(X) and t.kind == "depth-ramp"


def test_default_half_width_follows_the_wheel():
    k10 = presets.wheel("k10-mini")
    assert tg.default_half_width(k10) == pytest.approx(0.09)
    big = k10.replace(radius=0.1, width=0.1)
    assert tg.default_half_width(big) > tg.default_half_width(k10)


def test_every_target_kind_through_a_spec():
    common = {"soil": "lunar", "rover": "k10-mini", "trenching_wheel": "front-left",
              "trench": {"length": 0.5, "stations": 5, "speed": 0.02}}
    kinds = {
        "depth-width": {"kind": "depth-width", "depth": 0.01, "width": 0.05},
        "polyline": {"kind": "polyline", "points": [[-0.02, 0], [0, -0.01], [0.02, 0]]},
        "one-side-right": {"kind": "one-side", "depth": 0.01, "width": 0.04, "pile_side": "right"},
        "depth-ramp": {"kind": "depth-ramp", "depth_start": 0.004, "depth_end": 0.012, "width": 0.05},
    }
    for kind, target in kinds.items():
        p = parse_spec({**common, "target": target}, "t.yaml").to_problem()
        assert p.target.kind == kind
        assert p.target.z_array().shape == (5, 61)
        assert tg.target_depths(p.target).max() == pytest.approx(
            target.get("depth", target.get("depth_end", 0.01)))


def test_pile_target_raises_only_its_band():
    y = np.linspace(-0.09, 0.09, 61)
    t = tg.pile_target(y, [0.0, 0.1, 0.2], band=(0.03, 0.06), heights=[0.0, 0.005, 0.01])
    z, w = t.z_array(), np.asarray(t.weight)
    inside = (y >= 0.03 - 1e-12) & (y <= 0.06 + 1e-12)
    assert t.kind == "pile" and np.array_equal(w > 0, inside)
    np.testing.assert_allclose(z[:, inside].max(axis=1), [0.0, 0.005, 0.01])
    assert np.all(z[:, ~inside] == 0)
    with pytest.raises(ValueError, match="hi > lo"):
        tg.pile_target(y, [0.0], band=(0.06, 0.03), heights=[0.01])


def test_default_tolerance_is_a_third_of_the_depth_or_of_a_piles_height():
    y = np.linspace(-0.1, 0.1, 41)
    trench = tg.depth_width_target(y, [0.0, 0.1], depth=0.012, width=0.05)
    assert trench.relief == (pytest.approx(0.012), "depth")
    assert trench.rms_tolerance == pytest.approx(0.004)
    pile = tg.pile_target(y, [0.0, 0.1], band=(0.03, 0.08), heights=[0.006, 0.015])
    assert pile.depth == 0.0  # a pile target has no depth: its tolerance must not be 0
    assert pile.relief == (pytest.approx(0.015), "height")
    assert pile.rms_tolerance == pytest.approx(0.005)
