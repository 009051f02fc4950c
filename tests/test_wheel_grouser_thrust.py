"""Grouser thrust along the heading (``Soil.grouser_thrust_fraction``; docs/wheel.md, issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

from dynamics.branching import EXACT, Ops
from dynamics.contact import contact
from dynamics.presets import SOILS, soil, wheel
from dynamics.stress import shear_stresses
from dynamics.wheel import MODELS, evaluate_wheel

WHEEL = wheel("k10-testbed")
SAND = soil("testbed-sand")
VARIANTS = {"exact": EXACT, "smooth": Ops.smooth(1.0)}


def test_only_the_fitted_testbed_soil_uses_it():
    for name, soil_ in SOILS.items():
        assert (soil_.grouser_thrust_fraction > 0) == (name == "testbed-calibrated"), name


def _stresses(soil_, ops, sinkage, slip_ratio, slip_angle, theta):
    c = contact(soil_, WHEEL, sinkage, slip_ratio, slip_angle, ops)
    # cohesion only, so the Mohr-Coulomb limit is 1 Pa and the stresses are the mobilised fractions
    unit = soil_.replace(cohesion=1.0)
    return (float(v) for v in shear_stresses(unit, c, theta, 0.0, ops))


@pytest.mark.parametrize("variant", VARIANTS)
def test_heading_blends_the_two_laws_and_the_lateral_stays_on_the_resultant(variant):
    """g = chi cos(beta) of the heading fraction is Janosi-Hanamoto on j_x (Ishigami), the rest and the lateral
    the resultant law's."""
    ops = VARIANTS[variant]
    rng = np.random.default_rng(5)
    for s, beta, z, u in zip(rng.uniform(-1, 0.9, 60), rng.uniform(-np.pi / 2, np.pi / 2, 60),
                             rng.uniform(0.005, 0.06, 60), rng.uniform(0.05, 0.95, 60)):
        theta_1 = float(np.arccos(1 - z / (WHEEL.radius + WHEEL.grouser_height)))
        theta = theta_1 * (1 - 2 * u)  # front and rear of the lowest point
        ix, iy = _stresses(SAND.replace(shear_resultant=False), ops, z, s, beta, theta)
        rx, ry = _stresses(SAND, ops, z, s, beta, theta)
        for chi in (0.3, 1.0):
            g = chi * np.cos(beta)
            fx, fy = _stresses(SAND.replace(grouser_thrust_fraction=chi), ops, z, s, beta, theta)
            assert fx == pytest.approx(g * ix + (1 - g) * rx, abs=1e-12)
            assert fy == pytest.approx(ry, abs=1e-12)
            assert abs(fx) <= 1.0 + 1e-12 and np.hypot(fx, fy) <= np.sqrt(2 / (2 - g)) + 1e-12


@pytest.mark.parametrize("model", MODELS)
def test_nothing_changes_without_a_slip_angle(model):
    """At beta = 0 there is no lateral displacement: the resultant law is Janosi-Hanamoto on j_x already."""
    kw = dict(slip_ratio=np.array([-1.0, -0.5, 0.0, 0.5, 0.9]), slip_angle=0.0, sinkage=0.03, model=model)
    base = evaluate_wheel(SAND, WHEEL, **kw)
    thrust = evaluate_wheel(SAND.replace(grouser_thrust_fraction=0.7), WHEEL, **kw)
    for k in ("Fx", "Fz", "torque"):
        np.testing.assert_allclose(thrust[k], base[k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_the_grousers_push_along_the_heading_at_a_slip_angle(model):
    """At 60 deg and a fixed sinkage: a locked wheel resists more and a driving one pulls more along its
    heading (the heading shear is no longer shared with the sideways slide); the lateral force is the same."""
    kw = dict(slip_ratio=np.array([-1.0, -0.5, 0.5, 0.9]), slip_angle=np.radians(60.0), sinkage=0.045, model=model)
    base = evaluate_wheel(SAND, WHEEL, **kw)
    thrust = evaluate_wheel(SAND.replace(grouser_thrust_fraction=1.0), WHEEL, **kw)
    assert np.all(thrust["Fx"][:2] < base["Fx"][:2] - 1.0)  # braking: more resistance [N]
    assert np.all(thrust["Fx"][2:] > base["Fx"][2:])  # driving: more thrust,
    assert thrust["Fx"][2] > base["Fx"][2] + 2.0  # most where the slide turns the resultant sideways [N]
    np.testing.assert_allclose(thrust["Fy"], base["Fy"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("variant", VARIANTS)
def test_closed_form_agrees_with_reference(variant):
    ops = VARIANTS[variant]
    s, b = np.meshgrid([-1.0, -0.5, 0.0, 0.5, 0.9], np.radians([10.0, 30.0, 60.0, 90.0]))
    kw = dict(slip_ratio=s.ravel(), slip_angle=b.ravel(), sinkage=0.045, ops=ops)
    sand = SAND.replace(grouser_thrust_fraction=0.7)
    cf = evaluate_wheel(sand, WHEEL, model="closed-form", **kw)
    ref = evaluate_wheel(sand, WHEEL, model="reference", **kw)
    for k in ("Fx", "Fy", "Fz", "torque"):
        scale = np.max(np.abs(ref[k]))
        assert np.max(np.abs(cf[k] - ref[k])) < 0.01 * scale, k


@pytest.mark.parametrize("model", MODELS)
def test_no_thrust_when_the_soil_flows_along_the_grousers(model):
    """At 90 deg the travel runs along the grousers (cos beta = 0): nothing changes; close to it the thrust
    fades with cos beta, so even a locked wheel's force along the heading has no step there."""
    sand = SAND.replace(grouser_thrust_fraction=1.0)
    kw = dict(slip_ratio=np.array([-1.0, -0.5, 0.0, 0.5, 0.9]), slip_angle=np.radians(90.0), sinkage=0.06, model=model)
    for k in ("Fx", "Fy", "Fz"):
        np.testing.assert_allclose(evaluate_wheel(sand, WHEEL, **kw)[k], evaluate_wheel(SAND, WHEEL, **kw)[k],
                                   rtol=1e-9, atol=1e-9)
    near = np.radians([88.0, 89.0, 89.9, 89.99, 90.0])
    locked = evaluate_wheel(sand, WHEEL, slip_ratio=-1.0, slip_angle=near, load=18.0, model=model)
    fx = locked["Fx"] - locked["bulldozing"]
    assert np.max(np.abs(np.diff(fx))) < 1.0  # N per step; with g = chi (no cos beta) it steps 9.5 N
