"""Trench cross-section model (seed paper Sec. II-B, eqs. 1-7): invariants, limits and the paper's shapes.

The invariants (area, slopes, depth, symmetry, mirror, batching) are asserted on both readings
(``reference`` and ``paper``); the regime, continuity and shape tests pin the ``paper`` reading
(the ``reference`` one is checked against its implementation's output in test_trench_reference.py).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynamics.errors import InputError, ParameterError
from dynamics.params import DEG
from dynamics.presets import soil, wheel
from dynamics.trench import (K, PROFILE_JSON_KEYS, TRENCH_FEATURES, TRENCH_MODELS, UnknownTrenchModel,
                             classify_shape, evaluate_trench, profile_on_grid, trench_function, trench_profile,
                             trench_section)

SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")
TAN_PHI = math.tan(SOIL.friction_angle)
GRID = tuple(np.linspace(-0.2, 0.2, 801))

inputs = st.tuples(
    st.floats(0.002, WHEEL.radius),  # sinkage [m]
    st.floats(-1.0, 0.99),  # slip ratio
    st.floats(-90.0, 90.0),  # slip angle [deg]
)


def high_angle_deg(h0: float) -> float:
    """tan(beta) = b / (2 sqrt(2 r h0 - h0^2)): the front and rear corners align."""
    return math.degrees(math.atan2(WHEEL.width, 2 * math.sqrt(2 * WHEEL.radius * h0 - h0 * h0)))


def profile(h0, s, beta_deg, trench_model="paper"):
    return trench_profile(SOIL, WHEEL, h0, s, beta_deg * DEG, trench_model=trench_model)


def paper(**kw):
    return evaluate_trench(SOIL, WHEEL, trench_model="paper", **kw)


def test_function_outputs_are_the_contract():
    f = trench_function(SOIL, WHEEL, (0.0, 0.01))
    assert f.name_in() == ["sinkage", "slip_ratio", "slip_angle"]
    assert f.name_out() == ["z", *TRENCH_FEATURES, "y_vertices", "z_vertices"]
    assert f.size_out("z") == (2, 1) and f.size_out("y_vertices") == (K, 1)
    h0, s, b = ca.SX.sym("h0"), ca.SX.sym("s"), ca.SX.sym("b")
    sec = trench_section(SOIL, WHEEL, h0, s, b)
    assert set(TRENCH_FEATURES) | {"y_vertices", "z_vertices"} <= set(sec)
    assert set(profile(0.015, 0.5, 45).to_dict()) == set(PROFILE_JSON_KEYS)


@pytest.mark.parametrize("model", TRENCH_MODELS)
@settings(max_examples=80, deadline=None)
@given(x=inputs)
def test_invariants_exact(model, x):
    """No compaction: net area 0; slopes <= repose; depth <= h0; ends on the surface."""
    h0, s, beta = x
    p = profile(h0, s, beta, model)
    assert abs(p.net_area) <= 1e-12 * p.total_area
    assert p.z[0] == pytest.approx(0, abs=1e-15) and p.z[-1] == pytest.approx(0, abs=1e-15)
    assert np.all(np.diff(p.y) >= -1e-12)
    slopes = np.diff(p.z) / np.diff(p.y)
    assert np.all(np.abs(slopes) <= TAN_PHI * (1 + 1e-9))
    assert -1e-12 <= p.depth <= h0 * (1 + 1e-12)
    assert p.depth == pytest.approx(-p.z.min(), abs=1e-12)
    assert min(p.pile_left, p.pile_right, p.bottom_width, p.step_width, p.step_height) >= -1e-12
    assert p.width == pytest.approx(p.y[-1] - p.y[0])


@pytest.mark.parametrize("model", TRENCH_MODELS)
def test_net_area_of_the_sampled_profile_is_zero(model):
    """profile_on_grid integrates to the same zero net area (independent of the polyline sum)."""
    res = evaluate_trench(SOIL, WHEEL, sinkage=[0.005, 0.015, 0.025], slip_ratio=[-0.5, 0.5, 0.9],
                          slip_angle=np.array([0.0, 22.5, 67.5]) * DEG, y_grid=GRID, trench_model=model)
    dy = GRID[1] - GRID[0]
    net = res["z"].sum(axis=1) * dy
    assert np.all(np.abs(net) <= 2e-3 * res["total_area"])
    assert np.all(res["z"].min(axis=1) == pytest.approx(-res["depth"], abs=2e-4))


def test_total_area_is_the_projected_wheel_area():
    """eq. 1 (paper reading) against a brute-force projection of the wheel's lower surface along the
    travel direction; the reference reading's parabolic side regions are within 6 % of it."""
    r, b = WHEEL.radius, WHEEL.width
    for h0, beta in [(0.01, 0.0), (0.015, 30.0), (0.02, 60.0), (0.012, 90.0)]:
        a = beta * DEG
        half = math.sqrt(2 * r * h0 - h0 * h0)
        t, u = np.meshgrid(np.linspace(-half, half, 801), np.linspace(-b / 2, b / 2, 801))
        y = t * math.sin(a) + u * math.cos(a)
        depth = h0 - r + np.sqrt(r * r - t * t)
        edges = np.linspace(y.min(), y.max(), 161)
        env = np.zeros(len(edges))
        np.maximum.at(env, np.clip(np.searchsorted(edges, y.ravel()), 0, len(edges) - 1), depth.ravel())
        area = env.sum() * (edges[1] - edges[0])
        assert profile(h0, 0.0, beta).total_area == pytest.approx(area, rel=0.02)
        assert profile(h0, 0.0, beta, "reference").total_area == pytest.approx(area, rel=0.06)
        w = b * math.cos(a) + 2 * math.sin(a) * half
        assert y.max() - y.min() == pytest.approx(w, rel=1e-9)


def test_rotated_area_follows_eq3_and_its_bound():
    """A_rot = zeta h_g b r omega / v (spin ratio 1 / (1 - s) driving), bounded by the soil met."""
    unbounded = WHEEL.grouser_fill * WHEEL.grouser_height * WHEEL.width
    for s in (0.0, 0.5):
        assert profile(0.015, s, 45.0).rotated_area == pytest.approx(unbounded / (1 - s), rel=1e-9)
    assert profile(0.015, -0.5, 45.0).rotated_area == pytest.approx(unbounded * 0.5, rel=1e-9)
    low = profile(0.005, 0.99, 0.0)  # below 10 deg: bounded by A_tot, all soil carried
    assert low.rotated_area == pytest.approx(low.total_area, rel=1e-12)
    mid = profile(0.01, 0.99, 30.0)  # otherwise bounded by A_R1 = h0 b cos(beta) (eq. 2)
    assert mid.rotated_area == pytest.approx(0.01 * WHEEL.width * math.cos(30 * DEG), rel=1e-12)


@pytest.mark.parametrize("model", TRENCH_MODELS)
@pytest.mark.parametrize("h0,s", [(0.005, 0.0), (0.015, 0.9), (0.025, -1.0), (0.01, 0.5), (0.015, -1.0)])
def test_symmetric_at_zero_slip_angle(h0, s, model):
    z = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=0.0, y_grid=GRID, trench_model=model)["z"][0]
    assert np.max(np.abs(z - z[::-1])) <= 1e-12
    p = profile(h0, s, 0.0, model)
    assert p.pile_left == pytest.approx(p.pile_right, abs=1e-15)
    assert p.pile_left_y == pytest.approx(-p.pile_right_y, abs=1e-15)


@pytest.mark.parametrize("model", TRENCH_MODELS)
@pytest.mark.parametrize("beta", [5.0, 22.5, 45.0, 67.5, 85.0])
def test_negative_slip_angle_mirrors(beta, model):
    res = evaluate_trench(SOIL, WHEEL, sinkage=0.015, slip_ratio=0.5, slip_angle=[beta * DEG, -beta * DEG],
                          y_grid=GRID, trench_model=model)
    assert np.max(np.abs(res["z"][0] - res["z"][1][::-1])) <= 1e-12
    assert res["pile_left"][0] == pytest.approx(res["pile_right"][1], abs=1e-15)
    assert res["pile_left_y"][0] == pytest.approx(-res["pile_right_y"][1], abs=1e-15)


def _regimes(h0):
    hi = high_angle_deg(h0)
    return [(0.0, 9.5), (10.5, hi - 0.5), (hi + 0.5, 79.5), (80.5, 90.0)]


CONTINUOUS = ("depth", "net_area", "total_area", "rotated_area", "width", "pile_left", "pile_right",
              "step_height")


def jumps(f, x, tol):
    """Intervals of the sweep ``x`` where f (a dict of arrays) jumps: a difference much larger than
    both neighbours that keeps its size while the interval is zoomed in 4 times by 100 (a kink or a
    square-root onset shrinks at least tenfold; a discontinuity does not)."""
    res = f(x)
    found = []
    for k, t in tol.items():
        d = np.abs(np.diff(res[k]))
        nb = np.maximum(np.r_[d[1:], 0.0], np.r_[0.0, d[:-1]])
        for i in np.flatnonzero(d > 3 * nb + t):
            lo, hi, size = x[i], x[i + 1], d[i]
            for _ in range(4):
                xs = np.linspace(lo, hi, 101)
                fine = np.abs(np.diff(f(xs)[k]))
                j = int(np.argmax(fine))
                lo, hi, size = xs[j], xs[j + 1], fine[j]
            if size > 0.1 * d[i] and size > t:
                found.append((k, float(x[i]), float(d[i])))
    return found


@pytest.mark.parametrize("h0", [0.006, 0.015, 0.024])
def test_continuous_within_each_regime(h0):
    """Sweeps in beta and in s inside each regime: no jumps (every internal switch is continuous)."""
    tol = {k: 1e-10 if "area" in k else 1e-6 for k in CONTINUOUS}
    for lo, hi in _regimes(h0):
        for s in (-0.9, 0.0, 0.6, 0.95):
            def f(beta):
                return paper(sinkage=h0, slip_ratio=s, slip_angle=beta * DEG, y_grid=())
            assert not jumps(f, np.linspace(lo, hi, 1000), tol), (lo, hi, s)

        def g(s):
            return paper(sinkage=h0, slip_ratio=s, slip_angle=0.5 * (lo + hi) * DEG, y_grid=())
        assert not jumps(g, np.linspace(-1.0, 0.99, 1000), tol), (lo, hi)


def test_jump_detector_sees_the_regime_switch():
    """The detector above is not blind: across 10 deg the piles jump (eq. 2 switches on)."""
    def f(beta):
        return paper(sinkage=0.015, slip_ratio=0.5, slip_angle=beta * DEG, y_grid=())
    assert [k for k, *_ in jumps(f, np.linspace(5.0, 15.0, 1000), {"pile_left": 1e-6})] == ["pile_left"]


def test_regime_switch_moves_the_deepest_point():
    """Below 10 deg the trench is symmetric; above, eq. 7 puts the deepest point at y = b cos(beta) / 2."""
    below, above = profile(0.02, 0.0, 9.0), profile(0.02, -1.0, 15.0)
    bottom = below.y[np.isclose(below.z, below.z.min(), atol=1e-12)]
    assert bottom.min() == pytest.approx(-bottom.max(), abs=1e-12)
    assert 0 < above.pile_left < 0.02 and 0 < above.pile_right  # eq. 7 holds: no pile on its bound
    # (the deepest point of the notch the tiny grouser step leaves lies just right of it)
    assert above.y[np.argmin(above.z)] == pytest.approx(WHEEL.width * math.cos(15 * DEG) / 2, abs=1e-3)


# -- shapes of the paper's Figs. 2, 4 and 6 -------------------------------------------------


def test_pointed_shape():
    """Fig. 2 left / Fig. 4e: deep sinkage, no soil set aside (high angle) -> pointed, shallower than h0."""
    p = profile(0.025, 0.0, 75.0)
    assert p.shape == "pointed"
    assert p.bottom_width == 0 and p.step_width == 0 and p.depth < 0.025
    assert profile(0.025, -1.0, 0.0).shape == "pointed"  # locked wheel at beta = 0: no grouser soil


def test_flat_shape_at_sinkage_depth():
    """Fig. 2 centre-left / Fig. 4f: the pointed depth would exceed h0, so the bottom is flat at h0."""
    p = profile(0.010, 0.0, 60.0)
    assert p.shape == "flat"
    assert p.depth == pytest.approx(0.010, abs=1e-12)
    assert p.bottom_width > 0.005
    bottom = p.y[np.isclose(p.z, -0.010, atol=1e-12)]
    # the flat bottom lies inside the wheel's deepest chord, right end at b cos(beta) / 2 (eq. 7)
    assert bottom.max() == pytest.approx(WHEEL.width * math.cos(60 * DEG) / 2, abs=1e-9)


def test_stepped_shape_at_intermediate_angle():
    """Fig. 2 centre-right / Fig. 6 (beta = 22.5 deg, h0 = 15 mm): a step built from A_rot (Fig. 4g)."""
    p = profile(0.015, 0.5, 22.5)
    assert p.shape == "stepped"
    assert p.step_width > 0.005 and p.step_height > 1e-3
    assert p.pile_left > p.pile_right  # the grouser soil was drawn from the right pile
    k = int(np.argmin(p.z))
    assert p.z[k - 1] == pytest.approx(p.z[k] + p.step_height, abs=1e-12)  # shelf above the notch


def test_filled_in_trench_at_zero_angle_high_slip():
    """Fig. 6: at beta = 0 a high slip ratio fills the trench in (a raised, wide flat bottom)."""
    low, high = profile(0.015, 0.0, 0.0), profile(0.015, 0.9, 0.0)
    assert high.shape == "flat"
    assert high.depth < 0.5 * low.depth
    assert high.bottom_width > 2 * low.bottom_width
    full = profile(0.005, 0.99, 0.0)  # every grain carried by the grousers: surface restored
    assert full.depth == pytest.approx(0.0, abs=1e-12) and np.all(np.abs(full.z) < 1e-12)


def test_step_that_reaches_the_far_wall_is_a_flat_bottom():
    p = profile(0.010, 0.95, 30.0)
    assert p.shape == "flat" and p.step_width == 0
    assert 0 < p.depth < 0.010 and p.bottom_width > 0.01


def test_exhausted_pile_leaves_soil_on_one_side():
    """High angle, high slip: the grousers take the whole right pile to the left (Sec. IV, cable trench)."""
    p = profile(0.015, 0.95, 85.0)
    assert p.pile_right == 0.0 and p.pile_left > 0.01
    assert profile(0.015, 0.95, -85.0).pile_left == 0.0


def test_deposition_only_below_the_high_angle():
    """Above tan(beta) = b / (2 sqrt(2 r h0 - h0^2)) the grouser soil joins the left pile: no step."""
    h0 = 0.015
    hi = high_angle_deg(h0)
    below, above = profile(h0, 0.5, hi - 2), profile(h0, 0.5, hi + 2)
    assert below.step_height > 0 and above.step_height == 0
    assert above.pile_left > below.pile_left


def test_classify_shape():
    assert classify_shape(0.0, 0.0) == "pointed"
    assert classify_shape(0.01, 0.0) == "flat"
    assert classify_shape(0.0, 0.01) == "stepped"
    assert classify_shape(0.01, 0.02) == "stepped"
    assert classify_shape(1e-5, 0.0) == "pointed"


@pytest.mark.parametrize("model", TRENCH_MODELS)
def test_batched_matches_single(model):
    h0 = np.array([0.005, 0.012, 0.02])
    s = np.array([-0.5, 0.0, 0.8])
    b = np.array([-30.0, 45.0, 15.0]) * DEG
    res = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=b, y_grid=GRID, trench_model=model)
    assert res["z"].shape == (3, len(GRID)) and res["y_vertices"].shape == (3, K)
    for i in range(3):
        p = trench_profile(SOIL, WHEEL, h0[i], s[i], b[i], trench_model=model)
        assert res["depth"][i] == pytest.approx(p.depth, abs=1e-15)
        zi = np.interp(GRID, p.y, p.z, left=0.0, right=0.0)
        assert np.max(np.abs(res["z"][i] - zi)) <= 1e-9


def test_profile_on_grid_is_linear_interpolation():
    yv = ca.DM([-0.02, -0.01, -0.01, 0.0, 0.03])
    zv = ca.DM([0.0, 0.004, 0.004, -0.006, 0.0])
    y = np.linspace(-0.05, 0.05, 201)
    z = np.array(profile_on_grid(yv, zv, ca.DM(y))).ravel()
    assert np.max(np.abs(z - np.interp(y, np.array(yv).ravel(), np.array(zv).ravel(), left=0, right=0))) < 1e-12


@pytest.mark.parametrize("kw,field", [
    (dict(sinkage=-0.01, slip_ratio=0.0, slip_angle=0.0), "sinkage"),
    (dict(sinkage=0.06, slip_ratio=0.0, slip_angle=0.0), "sinkage"),
    (dict(sinkage=0.01, slip_ratio=1.5, slip_angle=0.0), "slip_ratio"),
    (dict(sinkage=0.01, slip_ratio=0.0, slip_angle=2.0), "slip_angle"),
])
def test_bad_input_names_the_field(kw, field):
    """One line naming the field (ParameterError is an InputError: exit 2 in the CLI)."""
    with pytest.raises(ParameterError, match=field):
        trench_profile(SOIL, WHEEL, **kw)
    with pytest.raises(ParameterError, match=field):
        evaluate_trench(SOIL, WHEEL, y_grid=(0.0,), **{k: [0.01 if k == "sinkage" else 0.0, v]
                                                        for k, v in kw.items()})


def test_unknown_trench_model_is_one_input_error():
    for call in (lambda: trench_profile(SOIL, WHEEL, 0.01, 0.0, 0.0, trench_model="text"),
                 lambda: evaluate_trench(SOIL, WHEEL, sinkage=0.01, slip_ratio=0.0, slip_angle=0.0, y_grid=(),
                                         trench_model="text"),
                 lambda: trench_function(SOIL, WHEEL, (), trench_model="text")):
        with pytest.raises(UnknownTrenchModel, match=r"^trench_model = 'text' is unknown: allowed reference, paper$"):
            call()
    assert issubclass(UnknownTrenchModel, InputError)
