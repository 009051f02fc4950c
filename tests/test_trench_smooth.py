"""Smooth (C2) trench variant: deviation from the exact one, derivatives, convergence with sharpness.

Both readings (``reference``, ``paper``). The reference reading's exact model also jumps where its
trench turns from pointed to flat (an implementation choice; not a slip-angle boundary), so its
deviations are binned by that distance too (:func:`dynamics.trench.pointed_flat_margin`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from dynamics.branching import Ops
from dynamics.params import DEG
from dynamics.presets import soil, wheel
from dynamics.trench import (SMOOTH_DEPTH_EXCESS, TRENCH_FEATURES, TRENCH_MODELS, evaluate_trench,
                             pointed_flat_margin, slip_angle_switches, trench_section)
from dynamics.polyline import profile_on_grid

SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")
GRID = np.linspace(-0.2, 0.2, 801)
SMOOTH = Ops.smooth(1.0)


def boundary_distance_deg(h0, beta, model):
    """Distance of |beta| to the nearest slip-angle regime boundary (10, 80 deg, corners aligned; reference:
    also the even split by area)."""
    return np.min(np.abs(np.abs(beta) - slip_angle_switches(WHEEL, h0, model)), axis=0) / DEG


def mean_abs_dz(h0, s, beta, ops, model):
    """Mean |z_smooth - z_exact| [m] over the exact profile's disturbed width (Table I wheel)."""
    kw = dict(sinkage=h0, slip_ratio=s, slip_angle=beta, y_grid=GRID, trench_model=model)
    ex = evaluate_trench(SOIL, WHEEL, **kw)
    sm = evaluate_trench(SOIL, WHEEL, ops=ops, **kw)
    inside = (GRID >= ex["y_vertices"][:, :1]) & (GRID <= ex["y_vertices"][:, -1:])
    return (np.abs(sm["z"] - ex["z"]) * inside).sum(axis=1) / inside.sum(axis=1)


#: Bounds [m] on the mean |dz| by bin: (max, mean), from the measured values (docs/trench.md) with margin.
BOUNDS = {
    "paper": {"far": (0.3e-3, 0.02e-3), "near": (2.5e-3, 0.4e-3), "at": (6e-3, 2e-3)},
    "reference": {"far": (0.3e-3, 0.02e-3), "near": (2.5e-3, 0.4e-3), "at": (6e-3, 2e-3), "flat": (6e-3, 1e-3)},
}


@pytest.fixture(scope="module", params=TRENCH_MODELS)
def sample(request):
    model = request.param
    rng = np.random.default_rng(3)
    n = 1500
    h0 = rng.uniform(0.005, 0.025, n)
    s = rng.uniform(-1.0, 0.95, n)
    beta = rng.uniform(-90.0, 90.0, n) * DEG
    # distance to the pointed/flat jump [m] (the paper reading's switch there is continuous)
    margin = (pointed_flat_margin(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=beta) if model == "reference"
              else np.full(n, np.inf))
    return (model, h0, s, beta, boundary_distance_deg(h0, beta, model), margin,
            mean_abs_dz(h0, s, beta, SMOOTH, model))


@pytest.mark.slow
def test_deviation_away_from_regime_boundaries(sample):
    """Issue 3 item 3: <= 0.3 mm mean |dz| away from the switches (measured, both readings: mean 0.005,
    max 0.12 mm)."""
    model, *_, dist, margin, dev = sample
    far = (dist >= 3.0) & (margin >= 1e-3)
    assert far.sum() > 900
    top, mean = BOUNDS[model]["far"]
    assert dev[far].max() <= top and dev[far].mean() <= mean


@pytest.mark.slow
def test_deviation_near_regime_boundaries(sample):
    """Near a boundary the exact profile jumps (eq. 2 switches on); the blend deviates within bounds."""
    model, *_, dist, margin, dev = sample
    for name, sel in (("near", (dist >= 1.0) & (dist < 3.0) & (margin >= 1e-3)),
                      ("at", (dist < 1.0) & (margin >= 1e-3)), ("flat", margin < 1e-3)):
        if name in BOUNDS[model]:
            top, mean = BOUNDS[model][name]
            assert sel.sum() > 50 and dev[sel].max() <= top and dev[sel].mean() <= mean, name


@pytest.mark.slow
@pytest.mark.parametrize("model", TRENCH_MODELS)
def test_smooth_converges_to_exact_with_sharpness(model):
    h0, s = np.full(3, 0.015), np.array([0.5, 0.0, 0.9])
    beta = np.array([11.0, 36.5, 79.0]) * DEG  # 1 deg or less from a boundary
    devs = [mean_abs_dz(h0, s, beta, Ops.smooth(k), model).max() for k in (1.0, 4.0, 16.0)]
    assert devs[0] > devs[1] > devs[2]
    assert devs[2] <= 0.05e-3


#: Smooth reference reading: the vertices may step back by up to this [m] where unused branches blend
#: (measured 0.014 mm on the sample; profile_on_grid is exact for any vertex order).
BACKSTEP = {"paper": 1e-12, "reference": 0.05e-3}
#: Net area / A_tot of the smooth variant (measured: paper 1.3 %, reference 2.7 %, near the switches).
NET_AREA = {"paper": 0.02, "reference": 0.035}


@pytest.mark.parametrize("model", TRENCH_MODELS)
def test_smooth_depth_exceeds_h0_by_at_most_the_documented_amount(model):
    """Issue 11, item 11: h0 over the wheel's whole range (to 1 mm), three soils; the exact variant never."""
    rng = np.random.default_rng(11)
    n = 3000
    h0 = rng.uniform(0.001, WHEEL.radius, n)
    s, beta = rng.uniform(-1, 0.999, n), rng.uniform(-math.pi / 2, math.pi / 2, n)
    worst = 0.0
    for name in ("icra2019", "lunar", "toyoura"):
        kw = dict(sinkage=h0, slip_ratio=s, slip_angle=beta, y_grid=(), trench_model=model)
        smooth = evaluate_trench(soil(name), WHEEL, ops=SMOOTH, **kw)
        exact = evaluate_trench(soil(name), WHEEL, **kw)
        assert np.all(exact["depth"] <= h0 + 1e-12)
        worst = max(worst, float(np.max(smooth["depth"] - h0)))
    assert 0 < worst <= SMOOTH_DEPTH_EXCESS[model]  # the excess exists, and stays within what is documented


@pytest.mark.slow
def test_smooth_keeps_the_invariants(sample):
    model, h0, s, beta, *_ = sample
    res = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=beta, y_grid=(), ops=SMOOTH,
                          trench_model=model)
    assert np.all(np.isfinite(res["y_vertices"])) and np.all(np.isfinite(res["z_vertices"]))
    assert np.all(np.diff(res["y_vertices"], axis=1) >= -BACKSTEP[model])  # still a polyline
    assert np.max(np.abs(res["net_area"]) / res["total_area"]) <= NET_AREA[model]
    assert np.all(res["depth"] <= h0 + SMOOTH_DEPTH_EXCESS[model])
    dy, dz = np.diff(res["y_vertices"], axis=1), np.diff(res["z_vertices"], axis=1)
    assert np.all(np.abs(dz) <= math.tan(SOIL.friction_angle) * 1.001 * np.maximum(np.abs(dy), 1e-6))


@pytest.fixture(scope="module", params=TRENCH_MODELS)
def derivative_functions(request):
    x = ca.SX.sym("x", 3)  # sinkage, slip ratio, slip angle
    sec = trench_section(SOIL, WHEEL, x[0], x[1], x[2], ops=SMOOTH, trench_model=request.param)
    grid = ca.DM(np.linspace(-0.12, 0.12, 25))
    out = ca.vertcat(profile_on_grid(sec["y_vertices"], sec["z_vertices"], grid, ops=SMOOTH),
                     *[sec[k] for k in TRENCH_FEATURES])
    value = ca.Function("v", [x], [out])
    jac = ca.Function("j", [x], [ca.jacobian(out, x)])
    w = ca.SX.sym("w", out.numel())
    scalar = ca.dot(w, out)
    hess = ca.Function("h", [x, w], [ca.hessian(scalar, x)[0], ca.gradient(scalar, x)])
    return value, jac, hess, out.numel()


POINTS = [(0.012, 0.0, 45.0), (0.015, 0.5, 22.5), (0.008, 0.9, 5.0), (0.02, -0.5, 70.0),
          (0.015, 0.8, 10.0), (0.01, 0.3, 85.0), (0.015, 0.2, -30.0), (0.015, 0.6, 0.0)]


@pytest.mark.parametrize("point", POINTS)
def test_jacobian_matches_finite_differences(derivative_functions, point):
    value, jac, _, _ = derivative_functions
    x = np.array([point[0], point[1], point[2] * DEG])
    steps = np.array([1e-7, 1e-6, 1e-6])
    J = np.array(jac(x))
    for i in range(3):
        e = np.zeros(3)
        e[i] = steps[i]
        fd = (np.array(value(x + e)) - np.array(value(x - e))).ravel() / (2 * steps[i])
        scale = np.maximum(np.abs(fd), np.abs(J[:, i])) + 1e-6
        assert np.all(np.abs(J[:, i] - fd) <= 1e-3 * scale), (i, np.max(np.abs(J[:, i] - fd) / scale))


@pytest.mark.parametrize("point", POINTS)
def test_hessian_matches_finite_differences(derivative_functions, point):
    """C2: the exact Hessian agrees with differences of the exact gradient."""
    _, _, hess, n = derivative_functions
    rng = np.random.default_rng(1)
    w = rng.normal(size=n)
    x = np.array([point[0], point[1], point[2] * DEG])
    steps = np.array([1e-7, 1e-6, 1e-6])
    H = np.array(hess(x, w)[0])
    assert np.all(np.isfinite(H))
    for i in range(3):
        e = np.zeros(3)
        e[i] = steps[i]
        fd = (np.array(hess(x + e, w)[1]) - np.array(hess(x - e, w)[1])).ravel() / (2 * steps[i])
        scale = np.maximum(np.abs(fd), np.abs(H[:, i])) + 1e-3
        assert np.all(np.abs(H[:, i] - fd) <= 2e-3 * scale), (i, H[:, i], fd)


def test_depth_second_derivative_is_bounded_across_the_10_deg_switch(derivative_functions):
    """The smooth blend has finite curvature where the exact model jumps."""
    _, _, hess, n = derivative_functions
    w = np.zeros(n)
    w[25 + TRENCH_FEATURES.index("depth")] = 1.0
    curv = [float(hess(np.array([0.015, 0.5, b * DEG]), w)[0][2, 2]) for b in np.linspace(8, 12, 41)]
    assert np.all(np.isfinite(curv))


def test_smooth_is_finite_for_a_solvers_trial_points(derivative_functions):
    """IPOPT may step outside the valid box (sinkage <= 0 or > 2r, |beta| > 90 deg, s >= 1):
    values and derivatives stay finite there."""
    value, jac, _, _ = derivative_functions
    rng = np.random.default_rng(7)
    for _ in range(300):
        x = np.array([rng.uniform(-0.01, 0.1), rng.uniform(-1.2, 1.2), rng.uniform(-1.8, 1.8)])
        assert np.all(np.isfinite(np.array(value(x)))) and np.all(np.isfinite(np.array(jac(x)))), x
