"""A wheel without grousers (docs/wheel.md, "Terms that need grousers"): every grouser term vanishes
continuously as the grouser height goes to 0, in both variants, and nothing else depends on it."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

import dynamics.contact as contact_module
from dynamics.branching import EXACT, Ops
from dynamics.contact import (GROUSER_ENGAGEMENT_HEIGHT, contact, grouser_engagement, grouser_thrust_fraction,
                              shear_radius)
from dynamics.presets import SOILS, WHEELS, soil, wheel
from dynamics.stress import grouser_stress_factor
from dynamics.trench import evaluate_trench
from dynamics.wheel import MODELS, WHEEL_OUTPUTS, evaluate_wheel, wheel_function
from planner.cli import main
from planner.spec.soil import write_soil_file

SAND = soil("testbed-calibrated")  # the grouser thrust at the top of its range, chi = 1
GROUSERED = wheel("k10-testbed")
SMOOTH = wheel("k10-testbed-smooth")
VARIANTS = {"exact": EXACT, "smooth": Ops.smooth(1.0)}

#: Driving, rolling, braking and locked, from straight ahead to sideways, under 20 N.
S, B = (a.ravel() for a in np.meshgrid([-1.0, -0.5, 0.0, 0.5, 0.9], np.radians([0.0, 15.0, 30.0, 60.0, 85.0])))
LOAD = 20.0
#: The trench's states: the paper's grid of sinkages, slips and slip angles.
TRENCH = dict(zip(("sinkage", "slip_ratio", "slip_angle"), (a.ravel() for a in np.meshgrid(
    [0.005, 0.015, 0.025], [-1.0, -0.5, 0.0, 0.5, 0.9], np.radians([0.0, 5.0, 22.5, 45.0, 67.5, 85.0, 90.0])))))


def _wheel(soil_, wheel_, ops, model="closed-form", **kw):
    return evaluate_wheel(soil_, wheel_, slip_ratio=S, slip_angle=B, load=LOAD, ops=ops, model=model, **kw)


def _trench(wheel_, ops, trench_model):
    return evaluate_trench(SAND, wheel_, ops=ops, trench_model=trench_model, y_grid=np.linspace(-0.06, 0.06, 25),
                           **TRENCH)


def _assert_same(a: dict, b: dict, tol=0.0):
    for k in a:
        np.testing.assert_allclose(a[k], b[k], rtol=tol, atol=tol, err_msg=k)


def test_the_smooth_testbed_wheel_is_the_testbed_wheel_without_grousers():
    assert (SMOOTH.radius, SMOOTH.width) == (GROUSERED.radius, GROUSERED.width) == (0.058, 0.050)
    assert (SMOOTH.grouser_height, SMOOTH.grouser_tip_ratio, SMOOTH.grouser_fill) == (0.0, 1.0, 0.0)
    assert "3d-terramechanics" in SMOOTH.source


def test_engagement_goes_from_nothing_on_a_smooth_rim_to_full_through_the_shear_band():
    h_s = GROUSER_ENGAGEMENT_HEIGHT

    def e(h):
        return grouser_engagement(SMOOTH.replace(grouser_height=h))

    assert e(0.0) == 0.0
    for h in (h_s, 1.2 * h_s, 0.005, 0.02):
        assert e(h) == 1.0
    # every shipped grousered wheel is fully engaged: its thrust fraction is the soil's own chi
    for w in WHEELS.values():
        assert grouser_engagement(w) == (1.0 if w.grouser_height > 0 else 0.0), w.name
        if w.grouser_height > 0:
            assert grouser_thrust_fraction(SAND, w) is SAND.grouser_thrust_fraction
    # continuous at 0 (slope 3 / h_s), monotone, and C2 where it saturates
    hs = np.linspace(0.0, 2 * h_s, 2001)
    values = np.array([e(h) for h in hs])
    assert np.all(np.diff(values) >= 0)
    assert e(1e-9) == pytest.approx(3e-9 / h_s, rel=1e-6)
    d = 1e-6 * h_s
    below = [(e(h_s - d) - e(h_s - 2 * d)) / d, (e(h_s) - 2 * e(h_s - d) + e(h_s - 2 * d)) / d ** 2]
    assert abs(below[0]) < 1e-4 and abs(below[1]) < 10 / h_s  # -> 0 with d (C2 join to the constant 1)


@pytest.mark.parametrize("variant", VARIANTS)
def test_each_grouser_term_is_off_at_zero_height(variant):
    ops = VARIANTS[variant]
    for mu in (0.0, 0.1, 1.0):
        w = GROUSERED.replace(grouser_height=0.0, grouser_tip_ratio=mu)
        assert shear_radius(w) == w.radius  # shear at the rim
        assert grouser_stress_factor(SAND, w) == 1.0  # no tips: the rim's stress
        c = contact(SAND, w, 0.02, 0.5, 0.5, ops)
        assert c.shear_radius == w.radius
        assert c.thrust_fraction == 0.0 and isinstance(c.thrust_fraction, float)  # no grouser thrust
        # also while chi is a symbol being fitted: it drops out of the stresses
        fitted = SAND.with_symbols(grouser_thrust_fraction=ca.SX.sym("chi"))
        assert contact(fitted, w, 0.02, 0.5, 0.5, ops).thrust_fraction == 0.0
    for trench_model in ("reference", "paper"):  # no soil carried by grousers (eq. 3), whatever the fill
        out = _trench(GROUSERED.replace(grouser_height=0.0, grouser_fill=1.0), ops, trench_model)
        assert np.all(out["rotated_area"] == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("model", MODELS)
def test_on_a_smooth_rim_the_grouser_parameters_change_nothing(variant, model):
    """The done-when: the soil's grouser thrust, the tip ratio and the fill act only through grousers."""
    ops = VARIANTS[variant]
    base = _wheel(SAND.replace(grouser_thrust_fraction=0.0), SMOOTH, ops, model)
    _assert_same(_wheel(SAND, SMOOTH, ops, model), base)
    _assert_same(_wheel(SAND, SMOOTH.replace(grouser_tip_ratio=0.1, grouser_fill=0.2), ops, model), base)
    # while on the grousered wheel the thrust is there (so this test can fail): more pull at 60 deg
    g1, g0 = (_wheel(SAND.replace(grouser_thrust_fraction=chi), GROUSERED, ops, model) for chi in (1.0, 0.0))
    at60 = np.isclose(B, np.radians(60.0)) & (S == 0.5)
    assert np.all(g1["Fx"][at60] > g0["Fx"][at60] + 0.3)


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
def test_the_grousered_wheel_goes_continuously_to_the_smooth_one(variant):
    """Wheel forces converge linearly in h_g (every term is C1 there); the trench profile as sqrt(h_g)
    (the fill height of the grousers' soil, A_rot ~ h_g, in the trench's notch)."""
    ops = VARIANTS[variant]
    base = _wheel(SAND, SMOOTH, ops)
    errors = []
    for h in (1e-4, 1e-6, 1e-8):
        out = _wheel(SAND, GROUSERED.replace(grouser_height=h), ops)
        errors.append(max(np.max(np.abs(out[k] - base[k])) for k in ("Fx", "Fy", "torque", "sinkage")))
    assert errors[0] < 1.5 and errors[1] < 0.02 * errors[0] and errors[2] < 0.02 * errors[1]
    for trench_model in ("reference", "paper"):
        base = _trench(SMOOTH, ops, trench_model)
        gaps = []
        for h in (1e-5, 1e-7, 1e-9):
            out = _trench(GROUSERED.replace(grouser_height=h), ops, trench_model)
            gaps.append(max(np.max(np.abs(out[k] - base[k])) for k in ("z", "z_vertices", "depth", "net_area")))
        assert gaps[2] < 2e-5 and gaps[2] < 0.2 * gaps[1] < 0.04 * gaps[0], (trench_model, gaps)


@pytest.fixture
def rim_shear(monkeypatch):
    """Shear at the rim r instead of r + h_g, on freshly built functions."""
    wheel_function.cache_clear()
    monkeypatch.setattr(contact_module, "shear_radius", lambda w: w.radius)
    yield
    monkeypatch.undo()
    wheel_function.cache_clear()


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("model", MODELS)
def test_a_grousered_wheel_differs_from_a_smooth_one_only_through_the_grouser_terms(variant, model, rim_shear):
    """With the shear at the rim, no tips (mu 0), no thrust (chi 0) and no fill (zeta 0) a 5 mm grousered
    wheel is the smooth wheel to the last bit: the grouser height acts nowhere else."""
    ops = VARIANTS[variant]
    off = GROUSERED.replace(grouser_tip_ratio=0.0, grouser_fill=0.0, name="grousers-off")
    sand = SAND.replace(grouser_thrust_fraction=0.0)
    _assert_same(_wheel(sand, off, ops, model), _wheel(sand, SMOOTH, ops, model))
    for trench_model in ("reference", "paper"):
        _assert_same(_trench(off, ops, trench_model), _trench(SMOOTH, ops, trench_model))


def test_cli_smooth_wheel_has_no_grouser_thrust(tmp_path, capsys):
    """`trenchplan wheel --wheel k10-testbed-smooth --soil testbed-calibrated --load 20 --slip 0.5` equals the same
    call with the soil's grouser thrust at 0 (soil file), straight ahead and at slip angles."""
    no_thrust = write_soil_file(tmp_path / "chi0.yaml", SAND.replace(grouser_thrust_fraction=0.0, name="chi0"))

    def run(soil_arg, wheel_name, angle):
        assert main(["wheel", "--wheel", wheel_name, "--soil", soil_arg, "--load", "20", "--slip", "0.5",
                     "--slip-angle-deg", str(angle), "--json"]) == 0
        return json.loads(capsys.readouterr().out)

    for angle in (0, 30, 60):
        assert run("testbed-calibrated", "k10-testbed-smooth", angle) == run(str(no_thrust), "k10-testbed-smooth", angle)
    assert run("testbed-calibrated", "k10-testbed", 60)["Fx"] > run(str(no_thrust), "k10-testbed", 60)["Fx"] + 0.3
    assert set(run("testbed-calibrated", "k10-testbed-smooth", 0)) == set(WHEEL_OUTPUTS)

