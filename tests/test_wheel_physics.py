"""Physical properties of the wheel model: symmetry, monotonicity, limits, smoothness, derivatives."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from dynamics.bulldozing import frontal_bulldozing
from dynamics.branching import EXACT, Ops
from dynamics.errors import ParameterError
from dynamics.presets import SOILS, soil, wheel
from dynamics.wheel import (
    MODELS, WHEEL_OUTPUTS, evaluate_wheel, sinkage_from_load, wheel_function, wheel_state,
    wheel_state_from_load,
)

WHEEL = wheel("k10-mini")
SMOOTH = Ops.smooth(1.0)
VARIANTS = {"exact": EXACT, "smooth": SMOOTH}


def test_public_names():
    assert WHEEL_OUTPUTS == ("sinkage", "entry_angle", "exit_angle", "Fx", "Fy", "Fz", "torque", "bulldozing")
    assert MODELS == ("closed-form", "reference")


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("name", sorted(SOILS))
def test_mirror_in_slip_angle(name, variant, model):
    """beta -> -beta mirrors Fy and leaves every other output unchanged (from load)."""
    s, b = np.meshgrid([-0.8, 0.0, 0.3, 0.9], np.radians([10, 45, 90]))
    kw = dict(load=12.0, ops=VARIANTS[variant], model=model)
    plus = evaluate_wheel(SOILS[name], WHEEL, slip_ratio=s, slip_angle=b, **kw)
    minus = evaluate_wheel(SOILS[name], WHEEL, slip_ratio=s, slip_angle=-b, **kw)
    np.testing.assert_allclose(minus["Fy"], -plus["Fy"], rtol=1e-9, atol=1e-12)
    assert np.all(plus["Fy"] > 0)  # beta > 0: the wheel slides left, the soil pushes it right
    for k in ("sinkage", "Fx", "Fz", "torque", "bulldozing"):
        np.testing.assert_allclose(minus[k], plus[k], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("name", sorted(SOILS))
def test_no_lateral_force_without_slip_angle(name, variant):
    out = evaluate_wheel(SOILS[name], WHEEL, slip_ratio=np.linspace(-1, 0.9, 8), slip_angle=0.0,
                         sinkage=0.012, ops=VARIANTS[variant])
    assert np.all(out["Fy"] == 0.0)


#: Presets with a constant sinkage exponent: with n = n(s) the stress at a fixed sinkage changes with s
#: (a loosening law lowers it), so Fx and T at a fixed sinkage need not rise with s.
CONSTANT_EXPONENT = sorted(k for k, v in SOILS.items() if not v.exponent_varies)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", CONSTANT_EXPONENT)
def test_drawbar_pull_and_torque_rise_with_slip_at_fixed_peak_angle(name, model):
    """With theta_m fixed (c2 = 0) the shear at every angle grows with s, so Fx and T do.

    (With c2 > 0 the stress peak moves forward with s, which adds resistance:
    Fx and T can dip by a few per cent at high slip and large slip angle, an
    artefact of the theta_m fit, see docs/wheel.md.)
    """
    soil_ = SOILS[name].replace(c2=0.0)
    s = np.linspace(-1, 0.95, 40)
    for z in (0.004, 0.012, 0.03):
        for b in np.radians([0, 30, 60, 80]):
            out = evaluate_wheel(soil_, WHEEL, slip_ratio=s, slip_angle=b, sinkage=z, model=model)
            assert np.all(np.diff(out["Fx"]) > 0), (z, b)
            assert np.all(np.diff(out["torque"]) > 0), (z, b)


@pytest.mark.parametrize("name", CONSTANT_EXPONENT)
def test_drawbar_pull_and_torque_rise_with_slip_with_preset_peak_angle(name):
    s = np.linspace(-1, 0.95, 40)
    for z in (0.004, 0.012):
        out = evaluate_wheel(SOILS[name], WHEEL, slip_ratio=s, slip_angle=0.0, sinkage=z)
        assert np.all(np.diff(out["Fx"]) > 0), z
        assert np.all(np.diff(out["torque"])[s[1:] <= 0.4] > 0), z


def test_pure_sideslip_ignores_slip_ratio_when_braking():
    """beta = 90 deg: the heading speed is zero, j_x = R (theta_1 - theta) whatever s;
    braking keeps theta_m = c1 theta_1, so nothing depends on s <= 0."""
    out = evaluate_wheel(soil("toyoura"), WHEEL, slip_ratio=np.linspace(-1, 0, 6), slip_angle=math.pi / 2,
                         sinkage=0.01)
    for k in ("Fx", "Fz", "torque"):
        np.testing.assert_allclose(out[k], out[k][0], rtol=1e-9)


@pytest.mark.parametrize("name", sorted(SOILS))
def test_frontal_bulldozing_is_finite_non_negative_and_increasing(name):
    """Finite and >= 0 over the whole range (0, 2 r); increasing at least up to the axle."""
    s = SOILS[name]
    z = np.linspace(1e-4, 0.9999, 400) * WHEEL.diameter
    b = np.array([float(frontal_bulldozing(s, WHEEL, zi)) for zi in z])
    assert np.all(np.isfinite(b)) and np.all(b >= 0)
    assert np.all(np.diff(b)[z[1:] <= WHEEL.radius] > 0)


def test_frontal_bulldozing_tends_to_rankine_passive_pressure():
    """Eq. (3.32) at a -> 0 (shallow sinkage): Rankine's 1/2 gamma h^2 K_p + 2 c h sqrt(K_p), times b."""
    for s in SOILS.values():
        kp = math.tan(math.pi / 4 + s.friction_angle / 2) ** 2
        h = 1e-7 * WHEEL.radius
        rankine = WHEEL.width * (0.5 * s.weight_density * h * h * kp + 2 * s.cohesion * h * math.sqrt(kp))
        assert float(frontal_bulldozing(s, WHEEL, h)) == pytest.approx(rankine, rel=1e-3)


def test_slip_sinkage_option():
    """Eq. (3.29): h = h0 + c4 s when driving; braking keeps h0 (lunar preset: c4 = 0.02 m)."""
    lunar = soil("lunar")
    s = np.array([-0.6, 0.0, 0.3, 0.9])
    out = evaluate_wheel(lunar, WHEEL, slip_ratio=s, slip_angle=0.2, sinkage=0.01, slip_sinkage=True)
    np.testing.assert_allclose(out["sinkage"], 0.01 + lunar.slip_sinkage * np.maximum(s, 0), atol=1e-15)
    base = evaluate_wheel(lunar, WHEEL, slip_ratio=0.0, slip_angle=0.2, load=10.0)
    dyn = evaluate_wheel(lunar, WHEEL, slip_ratio=s, slip_angle=0.2, load=10.0, slip_sinkage=True)
    np.testing.assert_allclose(dyn["sinkage"], base["sinkage"] + lunar.slip_sinkage * np.maximum(s, 0), rtol=1e-12)
    assert dyn["Fz"][3] > 10.5  # the deeper, slip-sunk wheel carries more than its static load


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_smooth_matches_exact_away_from_branch_points(model):
    # s = -0.35, not -0.3: the testbed soils' braking exponent switches at rho = cos(beta) (0.7 against
    # cos 45 deg = 0.707 would sit inside its blend)
    s, b, z = (a.ravel() for a in np.meshgrid([-0.7, -0.35, 0.3, 0.6, 0.9], np.radians([10, 45, 80]),
                                               [0.003, 0.01, 0.025], indexing="ij"))
    for name, s_ in SOILS.items():
        ex = evaluate_wheel(s_, WHEEL, slip_ratio=s, slip_angle=b, sinkage=z, model=model)
        sm = evaluate_wheel(s_, WHEEL, slip_ratio=s, slip_angle=b, sinkage=z, model=model, ops=SMOOTH)
        # the testbed soils' steep exponents (n up to 2.8) make Fx a small difference of large terms (-0.09 N
        # at 80 deg; +0.30 / +0.48 N for testbed-calibrated at s = 0.3, 10 deg, 25 mm before / after the grouser
        # thrust), where the smooth blends shift it by 0.015-0.025 N (falling as 1 / sharpness: 2.5e-4 N at 10)
        atol = 0.03 if s_.exponent_varies else 0.01
        for k in WHEEL_OUTPUTS:
            np.testing.assert_allclose(sm[k], ex[k], rtol=0.01, atol=atol, err_msg=f"{name} {k}")


def _jacobian_check(f: ca.Function, x0: np.ndarray, rtol: float) -> None:
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(*f(x[0], x[1], x[2]))
    jac = ca.Function("j", [x], [ca.jacobian(y, x)])
    val = ca.Function("v", [x], [y])
    analytic = np.array(jac(x0))
    h = 1e-6 * np.maximum(np.abs(x0), 1e-2)
    fd = np.column_stack([
        (np.array(val(x0 + h[i] * np.eye(3)[i])) - np.array(val(x0 - h[i] * np.eye(3)[i]))).ravel() / (2 * h[i])
        for i in range(3)
    ])
    assert np.all(np.isfinite(analytic))
    np.testing.assert_allclose(analytic, fd, rtol=rtol, atol=rtol * np.abs(fd).max())


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("given", ["sinkage", "load"])
def test_derivatives_match_finite_differences(model, given):
    """Smooth variant at branch points (s = 0, beta = 0) and elsewhere; exact at generic points."""
    x_given = 0.012 if given == "sinkage" else 15.0
    names = ("icra2019", "sandy-loam", "lunar") if (model, given) != ("reference", "load") else ("sandy-loam",)
    for name in names:
        smooth = wheel_function(SOILS[name], WHEEL, given=given, ops=SMOOTH, model=model)
        exact = wheel_function(SOILS[name], WHEEL, given=given, model=model)
        for s, b in ((0.0, 0.0), (0.0, 0.4), (-0.5, 0.0), (0.6, -0.9), (-1.0, 1.2)):
            _jacobian_check(smooth, np.array([x_given, s, b]), 1e-4)
        for s, b in ((0.3, 0.4), (-0.4, -0.7)):
            _jacobian_check(exact, np.array([x_given, s, b]), 1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("model, given", [("closed-form", "load"), ("reference", "sinkage")])
def test_smooth_variant_is_c2_across_branch_points(model, given):
    """Second derivatives of the smooth outputs are continuous across s = 0 and beta = 0:
    the jump of the Hessian over [x - d, x + d] shrinks with d (it would not for a kink)."""
    f = wheel_function(soil("dry-sand"), WHEEL, given=given, ops=SMOOTH, model=model)
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(*f(x[0], x[1], x[2]))
    hess = ca.Function("h", [x], [ca.vertcat(*[ca.hessian(y[i], x)[0] for i in range(y.numel())])])
    x_given = 15.0 if given == "load" else 0.012
    for base, axis in (((x_given, 0.0, 0.3), 1), ((x_given, 0.4, 0.0), 2)):
        jumps = []
        for d in (1e-4, 1e-5):
            step = d * np.eye(3)[axis]
            h_lo, h_hi = np.array(hess(np.array(base) - step)), np.array(hess(np.array(base) + step))
            assert np.all(np.isfinite(h_lo)) and np.all(np.isfinite(h_hi))
            jumps.append(np.abs(h_hi - h_lo).max())
        assert jumps[1] <= 0.2 * jumps[0] + 1e-12, (base, jumps)


def test_symbolic_inputs_make_sinkage_a_decision_variable():
    """The NLP use: sinkage symbolic, Fz(sinkage) = load as an equality, derivatives exist."""
    z, s, b = ca.SX.sym("z"), ca.SX.sym("s"), ca.SX.sym("b")
    out = wheel_state(soil("icra2019"), WHEEL, z, s, b, ops=SMOOTH)
    assert set(out) == set(WHEEL_OUTPUTS)
    g = ca.Function("g", [z, s, b], [out["Fz"] - 10.0, ca.gradient(out["Fz"], z)])
    z0 = float(sinkage_from_load(soil("icra2019"), WHEEL, 10.0, 0.2, 0.1, ops=SMOOTH))
    residual, slope = (float(v) for v in g(z0, 0.2, 0.1))
    assert abs(residual) < 1e-6 and slope > 0
    from_load = wheel_state_from_load(soil("icra2019"), WHEEL, ca.SX.sym("w"), s, b, ops=SMOOTH)
    assert all(isinstance(v, ca.SX) for v in from_load.values())


def test_wheel_function_is_cached_and_named():
    f = wheel_function(soil("icra2019"), WHEEL, given="load")
    assert f is wheel_function(soil("icra2019"), WHEEL, given="load")
    assert f.name_in() == ["load", "slip_ratio", "slip_angle"]
    assert f.name_out() == list(WHEEL_OUTPUTS)
    res = f(load=10.0, slip_ratio=0.5, slip_angle=0.0)
    assert float(res["Fz"]) == pytest.approx(10.0, rel=1e-6)


def test_evaluate_wheel_broadcasts():
    out = evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=np.linspace(-1, 0.9, 5)[:, None],
                         slip_angle=np.radians([0, 45, 90]), load=10.0)
    assert all(v.shape == (5, 3) for v in out.values())
    assert all(np.all(np.isfinite(v)) for v in out.values())
    single = evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=0.9, slip_angle=math.pi / 2, load=10.0)
    assert single["Fx"].shape == ()
    assert float(single["Fx"]) == pytest.approx(out["Fx"][4, 2], rel=1e-12)


@pytest.mark.parametrize("kw, field", [
    (dict(slip_ratio=[0.0, 1.0], slip_angle=0.0, load=10.0), "slip_ratio"),
    (dict(slip_ratio=0.0, slip_angle=math.radians(91), load=10.0), "slip_angle"),
    (dict(slip_ratio=0.0, slip_angle=0.0, sinkage=[0.01, 0.096]), "sinkage"),
    (dict(slip_ratio=0.0, slip_angle=0.0, load=[10.0, np.nan]), "load"),
    (dict(slip_ratio=0.0, slip_angle=0.0, load=-1.0), "load"),
])
def test_evaluate_wheel_rejects_out_of_range_states(kw, field):
    with pytest.raises(ParameterError, match=field):
        evaluate_wheel(soil("icra2019"), WHEEL, **kw)


def test_evaluate_wheel_needs_exactly_one_of_sinkage_and_load():
    with pytest.raises(ValueError, match="exactly one"):
        evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=0.0, slip_angle=0.0)
    with pytest.raises(ValueError, match="exactly one"):
        evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=0.0, slip_angle=0.0, sinkage=0.01, load=10.0)
    with pytest.raises(ValueError, match="model"):
        evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=0.0, slip_angle=0.0, load=10.0, model="rigid")


def test_smooth_shear_law_keeps_the_initial_shear_modulus():
    """Janosi-Hanamoto d tau/d j at j = 0 is tau_max / K; the smooth law (Ops.odd) keeps it,
    stays odd, and is within w / (2 K) of the exact law everywhere (w = 0.01 K at sharpness 1)."""
    from dynamics.stress import SHEAR_WIDTH_FRACTION, mobilised_fraction

    K = 0.025
    j = ca.SX.sym("j")
    f = mobilised_fraction(j, K, SMOOTH)
    smooth = ca.Function("s", [j], [f, ca.jacobian(f, j)])
    exact = ca.Function("e", [j], [mobilised_fraction(j, K, EXACT)])
    assert float(smooth(0.0)[1]) == pytest.approx(1 / K, rel=SHEAR_WIDTH_FRACTION)
    grid = np.linspace(-5 * K, 5 * K, 401)
    values = np.array([float(smooth(x)[0]) for x in grid])
    np.testing.assert_allclose(values, -values[::-1], atol=1e-15)
    exact_values = np.array([float(exact(x)) for x in grid])
    assert np.max(np.abs(values - exact_values)) <= SHEAR_WIDTH_FRACTION / 2
