"""The slip-dependent sinkage exponent and the sideways contact (docs/wheel.md, issue 13)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from dynamics.branching import EXACT, Ops
from dynamics.bulldozing import (bulldozing_along_travel, frontal_bulldozing, side_face_integral,
                                 side_wall_coefficients)
from dynamics.contact import contact, sinkage_exponent
from dynamics.errors import ParameterError
from dynamics.presets import SOILS, soil, wheel
from dynamics.rover import force_along_travel, lateral_force
from dynamics.wheel import MODELS, evaluate_wheel, wheel_function

WHEEL = wheel("k10-testbed")
SAND = soil("testbed-sand")
SIDEWAYS = soil("icra2019").replace(sideways_contact=True)


def test_constant_exponent_is_the_float_n0():
    assert sinkage_exponent(soil("icra2019"), ca.SX.sym("s"), ca.SX.sym("b"), EXACT) == 1.0


@pytest.mark.parametrize("s, beta, n", [(0.5, 0.0, 1.46 + 0.005), (-0.5, 0.0, 1.46 + 0.37), (0.0, 0.0, 1.46),
                                        (-1.0, 0.0, 1.46 + 0.74)])
def test_exponent_law(s, beta, n):
    assert float(sinkage_exponent(SAND, s, beta, EXACT)) == pytest.approx(n, abs=1e-12)
    lateral = SAND.replace(exponent_lateral=0.5)
    assert float(sinkage_exponent(lateral, 0.0, np.pi / 3, EXACT)) == pytest.approx(1.46 + 0.25, abs=1e-12)


def test_exponent_range_is_checked():
    with pytest.raises(ParameterError, match="largest sinkage exponent"):
        SAND.replace(sinkage_exponent=2.0, exponent_braking=1.0)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_braking_exponent_makes_the_wheel_sink_deeper(model):
    """A loosening law (n grows with |s|) carries less at a given depth: the sinkage from load grows."""
    base = SAND.replace(exponent_braking=0.0)
    z = [evaluate_wheel(base.replace(exponent_braking=n2), WHEEL, slip_ratio=-0.5, slip_angle=0.0, load=15.0,
                        model=model)["sinkage"] for n2 in (0.0, 0.1, 0.2, 0.3)]
    assert np.all(np.diff(np.ravel(z)) > 0)


@pytest.mark.parametrize("name", sorted(SOILS))
def test_sideways_contact_changes_nothing_without_slip_angle(name):
    s = np.linspace(-1, 0.9, 7)
    kw = dict(slip_ratio=s, slip_angle=0.0, sinkage=0.02, model="reference")
    off = evaluate_wheel(SOILS[name].replace(sideways_contact=False), WHEEL, **kw)
    on = evaluate_wheel(SOILS[name].replace(sideways_contact=True), WHEEL, **kw)
    for k in off:
        np.testing.assert_allclose(on[k], off[k], rtol=1e-12, atol=1e-12)


def test_sideways_contact_is_symmetric_at_ninety_degrees():
    """At beta = 90 deg the rear rim meets fresh soil: theta_2 = -theta_1, and no frontal wedge."""
    out = evaluate_wheel(SIDEWAYS, WHEEL, slip_ratio=0.3, slip_angle=np.pi / 2, sinkage=0.03, model="reference")
    assert float(out["exit_angle"]) == pytest.approx(-float(out["entry_angle"]), rel=1e-12)
    assert abs(float(out["bulldozing"])) < 1e-12 * float(frontal_bulldozing(SIDEWAYS, WHEEL, 0.03))
    # the rear contact grows with the slip angle
    th2 = [float(contact(SIDEWAYS, WHEEL, 0.03, 0.3, b, EXACT).theta_2) for b in np.radians([0, 30, 60, 90])]
    assert th2[0] == 0.0 and np.all(np.diff(th2) < 0)


def test_side_face_integral_matches_quadrature_and_grows_with_sinkage():
    d1, d2 = side_wall_coefficients(SIDEWAYS)
    r, prev = WHEEL.radius, 0.0
    for z in (0.005, 0.03, 0.058, 0.09, 0.11):
        c = contact(SIDEWAYS, WHEEL, z, 0.0, 0.5, EXACT)
        t1 = float(c.theta_1)
        th = np.linspace(-t1, t1, 40001)
        h = r * (np.cos(th) - np.cos(t1))
        f = d1 * (SIDEWAYS.cohesion * h + 0.5 * d2 * SIDEWAYS.weight_density * h * h) * r * np.cos(th)
        exact = float(side_face_integral(SIDEWAYS, WHEEL, c, -c.theta_1, c.theta_1))
        assert exact == pytest.approx(np.trapezoid(f, th), rel=1e-6)
        assert exact > prev  # the submerged face only grows, also beyond the axle
        prev = exact


def test_side_face_adds_lateral_force_at_high_slip_angle():
    kw = dict(slip_ratio=0.0, slip_angle=np.radians(80), sinkage=0.05, model="reference")
    on = evaluate_wheel(SIDEWAYS, WHEEL, **kw)
    off = evaluate_wheel(SIDEWAYS.replace(sideways_contact=False), WHEEL, **kw)
    assert float(on["Fy"]) > float(off["Fy"]) > 0


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("variant", ["exact", "smooth"])
def test_sideways_mirror_in_slip_angle(model, variant):
    ops = EXACT if variant == "exact" else Ops.smooth(1.0)
    s, b = np.meshgrid([-0.8, 0.0, 0.5], np.radians([10, 45, 90]))
    plus = evaluate_wheel(SAND, WHEEL, slip_ratio=s, slip_angle=b, load=15.0, ops=ops, model=model)
    minus = evaluate_wheel(SAND, WHEEL, slip_ratio=s, slip_angle=-b, load=15.0, ops=ops, model=model)
    np.testing.assert_allclose(minus["Fy"], -plus["Fy"], rtol=1e-9, atol=1e-12)
    assert np.all(plus["Fy"] > 0)
    for k in ("sinkage", "Fx", "Fz", "torque", "bulldozing", "exit_angle"):
        np.testing.assert_allclose(minus[k], plus[k], rtol=1e-9, atol=1e-12)


def test_smooth_variant_has_finite_derivatives_at_zero_slip_and_slip_angle():
    f = wheel_function(SAND, WHEEL, given="sinkage", ops=Ops.smooth(1.0))
    z, s, b = ca.SX.sym("z"), ca.SX.sym("s"), ca.SX.sym("b")
    out = f(z, s, b)
    jac = ca.Function("j", [z, s, b], [ca.jacobian(ca.vertcat(*out[3:6]), ca.vertcat(z, s, b))])
    for point in [(0.02, 0.0, 0.0), (0.03, -1.0, 0.0), (0.07, 0.0, np.pi / 2)]:
        assert np.all(np.isfinite(np.asarray(jac(*point))))


def test_closed_form_agrees_with_reference_on_the_testbed_wheel():
    """Fixed sinkage up to the axle (two fit pieces per region for these soils, docs/wheel.md)."""
    s, b = (a.ravel() for a in np.meshgrid([-1.0, -0.5, 0.0, 0.5, 0.9], np.radians([0, 30, 60, 90]), indexing="ij"))
    for soil_ in (SAND, soil("testbed-calibrated")):
        z = np.linspace(0.005, WHEEL.radius, 12)
        cf = evaluate_wheel(soil_, WHEEL, slip_ratio=s[:, None], slip_angle=b[:, None], sinkage=z[None, :])
        ref = evaluate_wheel(soil_, WHEEL, slip_ratio=s[:, None], slip_angle=b[:, None], sinkage=z[None, :],
                             model="reference")
        for k in ("Fx", "Fy", "Fz"):
            err = np.abs(cf[k] - ref[k])
            assert np.all(err <= np.maximum(0.01 * np.abs(ref[k]), 0.1)), (soil_.name, k, err.max())


@pytest.mark.parametrize("variant", ["exact", "smooth"])
def test_bulldozing_resists_the_travel(variant):
    """R_t = B cos(beta) + S |sin beta| against the travel: no component across the travel."""
    ops = EXACT if variant == "exact" else Ops.smooth(1.0)
    B, S = 2.0, 5.0
    for deg in (-90, -60, -20, 0, 20, 45, 75, 90):
        beta = np.radians(deg)
        heading, axle = (float(v) for v in bulldozing_along_travel(B, S, beta, ops))
        total = B * np.cos(beta) + S * abs(np.sin(beta))
        tol = 1e-12 if variant == "exact" else (1e-3 if abs(deg) >= 20 else 1e-2) * S
        assert np.hypot(heading, axle) == pytest.approx(total, abs=tol)
        assert heading * np.sin(beta) - axle * np.cos(beta) == pytest.approx(0.0, abs=1e-12)  # along travel
        assert heading >= 0 and axle * deg >= 0
    # in the rover's frame the bulldozing is all in the force along travel, none across it
    state = {"Fx": 0.0, "Fy": float(bulldozing_along_travel(B, S, 0.7, EXACT)[1]),
             "bulldozing": float(bulldozing_along_travel(B, S, 0.7, EXACT)[0])}
    assert float(lateral_force(state, 0.7)) == pytest.approx(0.0, abs=1e-12)
    assert -float(force_along_travel(state, 0.7)) == pytest.approx(B * np.cos(0.7) + S * np.sin(0.7), rel=1e-12)


@pytest.mark.parametrize("variant", ["exact", "smooth"])
def test_braking_exponent_acts_along_the_heading(variant):
    """n2 max(cos beta - rho, 0): -s at beta = 0, n2 cos(beta) locked, no braking term at 90 deg."""
    ops = EXACT if variant == "exact" else Ops.smooth(1000.0)
    tol = 1e-12 if variant == "exact" else 5e-5  # relu(0) of the smooth variant: n2 (0.02 / 1000) log 2
    base = SAND.replace(exponent_driving=0.0)
    n = lambda s, deg: float(sinkage_exponent(base, s, np.radians(deg), ops))  # noqa: E731
    for deg in (0, 30, 60):
        assert n(-1.0, deg) == pytest.approx(1.46 + 0.74 * np.cos(np.radians(deg)), abs=tol)
        assert n(-1.0, -deg) == n(-1.0, deg)  # even in beta
    assert n(-0.5, 0) == pytest.approx(1.46 + 0.37, abs=tol)
    for s in (-1.0, -0.5, 0.0, 0.5):
        assert n(s, 90) == pytest.approx(1.46, abs=tol)  # a wheel dragged sideways does not brake along its heading
    # continuous in beta up to 90 deg, and the braking term only shrinks as the travel turns sideways
    locked = [n(-1.0, deg) for deg in np.linspace(0, 90, 91)]
    assert np.all(np.diff(locked) <= 1e-12) and np.max(np.abs(np.diff(locked))) < 0.02


def test_lateral_softening_is_off_for_the_published_presets():
    from dynamics.stress import lateral_modulus_factor
    for name, soil_ in SOILS.items():
        if name.startswith("testbed"):
            continue
        assert soil_.modulus_lateral == 0 and lateral_modulus_factor(soil_, ca.SX.sym("b")) == 1.0


@pytest.mark.parametrize("model", MODELS)
def test_lateral_softening_scales_the_stress(model):
    """k exp(-a (1 - cos beta)): without cohesion every stress, so Fz at a fixed sinkage, scales by the factor."""
    frictional = SAND.replace(cohesion=0.0)
    s = np.array([-1.0, -0.5, 0.0, 0.5, 0.9])
    for deg in (0, 30, 60, 90, -60):
        beta = np.radians(deg)
        kw = dict(slip_ratio=s, slip_angle=beta, sinkage=0.03, model=model)
        plain = evaluate_wheel(frictional, WHEEL, **kw)
        soft = evaluate_wheel(frictional.replace(modulus_lateral=2.5), WHEEL, **kw)
        factor = np.exp(-2.5 * (1 - np.cos(beta)))
        np.testing.assert_allclose(soft["Fz"], factor * plain["Fz"], rtol=1e-10)
        np.testing.assert_allclose(soft["torque"], factor * plain["torque"], rtol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_lateral_softening_sinks_the_wheel_only_at_a_slip_angle(model):
    kw = dict(slip_ratio=0.0, load=15.0, model=model)
    z = lambda a, deg: float(evaluate_wheel(SAND.replace(modulus_lateral=a), WHEEL, slip_angle=np.radians(deg),  # noqa: E731
                                            **kw)["sinkage"])
    assert z(3.0, 0) == z(0.0, 0)
    for deg in (30, 60):
        depths = [z(a, deg) for a in (0.0, 1.0, 2.0, 3.0)]
        assert np.all(np.diff(depths) > 0)
        assert z(3.0, -deg) == pytest.approx(z(3.0, deg), rel=1e-12)


def test_crossing_time_limit_is_off_for_the_published_presets():
    for name, soil_ in SOILS.items():
        c = contact(soil_, WHEEL, 0.02, 0.3, 0.5, EXACT)
        assert c.crossing_length == (WHEEL.width if name.startswith("testbed") else 0.0), name


@pytest.mark.parametrize("switch", ["side_crossing", "shear_resultant"])
@pytest.mark.parametrize("model", MODELS)
def test_slip_angle_switches_change_nothing_without_slip_angle(model, switch):
    """The crossing-time limit, and the shear on the resultant displacement (j_y = 0 at beta = 0)."""
    kw = dict(slip_ratio=np.linspace(-1, 0.9, 7), slip_angle=0.0, sinkage=0.03, model=model)
    on = evaluate_wheel(SAND, WHEEL, **kw)
    off = evaluate_wheel(SAND.replace(**{switch: False}), WHEEL, **kw)
    for k in off:
        np.testing.assert_allclose(on[k], off[k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("variant", ["exact", "smooth"])
def test_rim_travel_is_the_lesser_of_rolling_and_crossing(variant):
    from dynamics.stress import rim_travel
    ops = EXACT if variant == "exact" else Ops.smooth(1.0)
    R = WHEEL.radius + WHEEL.grouser_height
    for s in (-1.0, -0.5, 0.0, 0.5, 0.9):
        for deg in (20, 45, 90):
            c = contact(SAND, WHEEL, 0.04, s, np.radians(deg), ops)
            theta = np.linspace(float(c.theta_2), float(c.theta_1), 9)
            rim = np.array([float(rim_travel(c, t)) for t in theta])
            rolling = R * (float(c.theta_1) - theta)
            crossing = float(c.spin_ratio) * WHEEL.width / float(c.abs_sin_slip_angle)
            assert np.all(rim <= np.minimum(rolling, crossing) * (1 + 1e-12) + 1e-15)
            assert np.all(rim >= 2 ** -0.25 * np.minimum(rolling, crossing) - 1e-15)  # the 4-norm minimum


@pytest.mark.parametrize("model", MODELS)
def test_a_wheel_dragged_sideways_shears_along_its_heading_only_as_it_spins(model):
    """At 90 deg the heading shear comes from r omega over the crossing time: none when locked, rising with spin."""
    s = np.array([-1.0, -0.7, -0.5, 0.0, 0.5, 0.9])
    kw = dict(slip_ratio=s, slip_angle=np.pi / 2, sinkage=0.05, model=model)
    # at 90 deg only the spin then depends on s; independent directions, so that the lateral shear is untouched
    sand = SAND.replace(c2=0.0, exponent_driving=0.0, shear_resultant=False)
    on = evaluate_wheel(sand, WHEEL, **kw)
    off = evaluate_wheel(sand.replace(side_crossing=False), WHEEL, **kw)
    # locked: no shear along the heading (up to the spin-ratio floor 1e-3: rho l = 0.05 mm of travel)
    assert abs(float(on["torque"][0])) < 0.01 * float(off["torque"][0])
    assert np.all(np.diff(on["Fx"]) > 0) and np.all(np.diff(on["torque"]) > 0)
    assert np.all(on["torque"] < off["torque"])  # classically the rim shears as if rolling, whatever the spin
    np.testing.assert_allclose(on["Fy"], off["Fy"], rtol=1e-12)  # the lateral kinematics is untouched


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["exact", "smooth"])
def test_heading_shear_is_the_mean_over_the_rims_width(variant):
    """Each element across the width is sheared by the rim for at most its own crossing time eta / (v |sin beta|)."""
    from dynamics.stress import heading_mobilisation, mobilised_fraction, rim_travel
    ops = EXACT if variant == "exact" else Ops.smooth(1.0)
    R = WHEEL.radius + WHEEL.grouser_height
    K = SAND.shear_modulus_x
    eta = (np.arange(200) + 0.5) / 200  # midpoint rule, fine
    for s in (-1.0, -0.5, 0.0, 0.5, 0.9):
        for deg in (0, 20, 45, 90):
            c = contact(SAND, WHEEL, 0.04, s, np.radians(deg), ops)
            for theta in np.linspace(float(c.theta_2), float(c.theta_1), 5):
                ground = R * np.cos(np.radians(deg)) * (np.sin(float(c.theta_1)) - np.sin(theta)) / float(c.spin_ratio)
                fine = np.mean([float(mobilised_fraction(float(rim_travel(c, theta, e * WHEEL.width)) - ground, K, ops))
                                for e in eta])
                mean = float(heading_mobilisation(c, theta, K, ops))
                assert abs(mean - fine) < 0.04, (s, deg, theta, mean, fine)  # 4 Gauss nodes (0.03 at worst, 20 deg)
                whole = float(mobilised_fraction(float(rim_travel(c, theta)) - ground, K, ops))
                if deg == 0:
                    assert mean == pytest.approx(whole, rel=1e-12, abs=1e-15)
                else:  # an element nearer the leading side has been under the rim for less time
                    assert mean <= whole + 1e-12
