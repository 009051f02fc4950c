"""Exact and smooth branch primitives: the smooth ones converge to the exact ones and are C2."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dynamics.branching import Ops
from dynamics.kinematics import spin_ratio

X = ca.SX.sym("x")
EXACT = Ops.exact()


def fn(expr):
    return ca.Function("f", [X], [expr, ca.jacobian(expr, X), ca.hessian(expr, X)[0]])


PRIMS = {
    "relu": lambda o: o.relu(X, 0.1),
    "max": lambda o: o.max(X, 0.3, 0.1),
    "min": lambda o: o.min(X, 0.3, 0.1),
    "abs": lambda o: o.abs(X, 0.1),
    "clip": lambda o: o.clip(X, -0.5, 0.5, 0.1),
    "step": lambda o: o.step(X, 0.1),
    "where": lambda o: o.where(X, 2 * X, -X, 0.1),
    "norm": lambda o: o.norm([X, 0.5 * X, 0.0], 0.1),
}


@pytest.mark.parametrize("name", sorted(PRIMS))
def test_smooth_converges_to_exact_away_from_the_switch(name):
    xs = np.array([-2.0, -1.0, 1.0, 2.0])  # at least 5 blend widths from every switch
    exact = fn(PRIMS[name](EXACT))
    for k, tol in [(10.0, 2e-2), (100.0, 2e-3)]:
        smooth = fn(PRIMS[name](Ops.smooth(k)))
        err = max(abs(float(smooth(x)[0]) - float(exact(x)[0])) for x in xs)
        assert err < tol, (name, k, err)


@pytest.mark.parametrize("name", sorted(PRIMS))
@settings(max_examples=30, deadline=None)
@given(x=st.floats(-3, 3))
def test_smooth_has_finite_continuous_second_derivative(name, x):
    f = fn(PRIMS[name](Ops.smooth(1.0)))
    h = 1e-6
    v0, v1 = (np.array([float(a) for a in f(x + d)]) for d in (0.0, h))
    assert np.all(np.isfinite(v0))
    assert abs(v1[2] - v0[2]) < 1e-2  # Hessian continuous (bounded slope * h)


def test_relu_is_overflow_free_for_large_arguments():
    f = fn(Ops.smooth(1e3).relu(X, 1.0))
    assert float(f(1e3)[0]) == pytest.approx(1e3)
    assert float(f(-1e3)[0]) == pytest.approx(0.0, abs=1e-12)


def test_exact_step_derivative_ignores_condition_but_smooth_sees_it():
    d_exact = float(fn(EXACT.step(X, 0.1))(0.0)[1])
    d_smooth = float(fn(Ops.smooth(1.0).step(X, 0.1))(0.0)[1])
    assert d_exact == 0.0 and d_smooth == pytest.approx(5.0)


def test_sharpness_must_be_positive():
    with pytest.raises(ValueError, match="sharpness"):
        Ops.smooth(0.0)


@pytest.mark.parametrize("ops", [EXACT, Ops.smooth(5.0)])
def test_spin_ratio_convention(ops):
    f = ca.Function("rho", [X], [spin_ratio(X, ops)])
    # driving s = 1 - v/(r w): rho = 1/(1-s); braking s = r w/v - 1: rho = 1 + s
    assert float(f(0.5)) == pytest.approx(2.0, rel=1e-3)
    assert float(f(-0.5)) == pytest.approx(0.5, rel=1e-3)
    assert float(f(0.0)) == pytest.approx(1.0, rel=1e-3)
    assert 0 < float(f(-1.0)) <= 2e-3  # locked wheel: floored, finite


def test_spin_ratio_is_continuous_with_continuous_slope_at_zero():
    f = ca.Function("rho", [X], [spin_ratio(X, EXACT), ca.jacobian(spin_ratio(X, EXACT), X)])
    lo, hi = f(-1e-9), f(1e-9)
    assert float(lo[0]) == pytest.approx(float(hi[0]), abs=1e-8)
    assert float(lo[1]) == pytest.approx(float(hi[1]), abs=1e-6)
