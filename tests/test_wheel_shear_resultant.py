"""Shear on the resultant of the scaled displacements (``Soil.shear_resultant``; docs/wheel.md, issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

from dynamics.branching import EXACT, Ops
from dynamics.presets import SOILS, soil, wheel
from dynamics.stress import resultant_mobilisation
from dynamics.wheel import MODELS, evaluate_wheel

WHEEL = wheel("k10-testbed")
SAND = soil("testbed-sand")
VARIANTS = {"exact": EXACT, "smooth": Ops.smooth(1.0)}


def test_only_the_testbed_soils_use_it():
    for name, soil_ in SOILS.items():
        assert soil_.shear_resultant == name.startswith("testbed"), name


@pytest.mark.parametrize("variant", VARIANTS)
def test_one_axis_is_janosi_hanamoto(variant):
    """With no displacement on the other axis the law is sign(u) (1 - exp(-|u|)) on each axis."""
    ops = VARIANTS[variant]
    u = np.array([-5.0, -1.0, -0.2, 0.3, 1.0, 4.0])
    for i, ui in enumerate(u):
        fx, fy = resultant_mobilisation(ui, 0.0, ops)
        gx, gy = resultant_mobilisation(0.0, ui, ops)
        jh = np.sign(ui) * (1 - np.exp(-abs(ui)))
        tol = 1e-12 if variant == "exact" else 1e-4  # the smooth blend w = 0.01 at sharpness 1
        assert float(fx) == pytest.approx(jh, abs=tol) and float(gy) == pytest.approx(jh, abs=tol)
        assert float(fy) == 0.0 and float(gx) == 0.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_stress_never_exceeds_the_coulomb_limit_and_follows_the_displacement(variant):
    """|(f_x, f_y)| = 1 - exp(-|u|) <= 1 along (u_x, u_y); independent curves reach sqrt(2)."""
    ops = VARIANTS[variant]
    rng = np.random.default_rng(3)
    for ux, uy in rng.normal(scale=3.0, size=(200, 2)):
        fx, fy = (float(v) for v in resultant_mobilisation(ux, uy, ops))
        u = np.hypot(ux, uy)
        assert np.hypot(fx, fy) <= 1.0
        assert np.hypot(fx, fy) == pytest.approx(1 - np.exp(-u), abs=1e-12 if variant == "exact" else 1e-4)
        assert fx * uy - fy * ux == pytest.approx(0.0, abs=1e-12)  # parallel
        assert fx * ux + fy * uy >= 0.0


def test_zero_displacement_is_zero_stress():
    fx, fy = resultant_mobilisation(0.0, 0.0, EXACT)
    assert float(fx) == 0.0 and float(fy) == 0.0


@pytest.mark.parametrize("name", ["testbed-sand", "testbed-calibrated"])
@pytest.mark.parametrize("model", MODELS)
def test_a_locked_wheels_lateral_force_grows_from_zero_with_slip_angle(model, name):
    """A locked wheel slides along its travel: the lateral shear grows with beta instead of jumping in at once.

    With independent curves j_y = R sin(beta) (theta_1 - theta) / rho is huge for
    rho -> 0 at any beta > 0, so the lateral shear is fully mobilised at 0.5 deg already.
    """
    beta = np.radians([0.5, 2.0, 5.0, 15.0, 30.0])
    kw = dict(slip_ratio=-1.0, slip_angle=beta, sinkage=0.04, model=model)
    sand = soil(name)  # testbed-calibrated: its grouser thrust acts along the heading only
    on = evaluate_wheel(sand, WHEEL, **kw)["Fy"]
    off = evaluate_wheel(sand.replace(shear_resultant=False), WHEEL, **kw)["Fy"]
    assert np.all(np.diff(on) > 0)
    assert on[0] < 0.02 * on[-1] and on[1] < 0.1 * on[-1] and on[2] < 0.2 * on[-1]
    assert off[0] > 0.3 * off[-1]  # what the resultant law removes: 39 % of it at 0.5 deg


@pytest.mark.parametrize("variant", VARIANTS)
def test_closed_form_agrees_with_reference(variant):
    ops = VARIANTS[variant]
    s, b = np.meshgrid([-1.0, -0.5, 0.0, 0.5, 0.9], np.radians([10.0, 30.0, 60.0, 90.0]))
    for sand in (SAND, soil("testbed-calibrated")):
        kw = dict(slip_ratio=s.ravel(), slip_angle=b.ravel(), sinkage=0.045, ops=ops)
        cf = evaluate_wheel(sand, WHEEL, model="closed-form", **kw)
        ref = evaluate_wheel(sand, WHEEL, model="reference", **kw)
        for k in ("Fx", "Fy", "Fz"):
            scale = np.max(np.abs(ref[k]))
            assert np.max(np.abs(cf[k] - ref[k])) < 0.01 * scale, k
