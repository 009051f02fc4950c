"""Closed form against the quadrature reference over the issue's grid, for every soil preset.

Grid: s in {-1, -0.5, 0, 0.2, 0.5, 0.8, 0.9}, beta in {0, 15, ..., 90} deg,
loads {5, 10, 20, 50} N, wheel k10-mini. A state counts where the load can be
carried below the axle: some sinkage in (0, r] makes the reference Fz at
least the load (a locked wheel in frictional sand may carry less than 50 N
at any sinkage: the front shear pulls it down). The bounds asserted are the
ones reached (docs/wheel.md has the measured table) with a small margin.
"""

from __future__ import annotations

import numpy as np
import pytest

from dynamics.presets import SOILS, wheel
from dynamics.wheel import evaluate_wheel

WHEEL = wheel("k10-mini")
SLIPS = np.array([-1, -0.5, 0, 0.2, 0.5, 0.8, 0.9])
BETAS = np.radians(np.arange(0, 91, 15))
LOADS = np.array([5.0, 10.0, 20.0, 50.0])


def carryable(soil, s, b, load) -> np.ndarray:
    """True where the reference Fz reaches the load for some sinkage in (0, r]."""
    z = np.linspace(0.02, 1.0, 50) * WHEEL.radius
    fz = evaluate_wheel(soil, WHEEL, slip_ratio=s[:, None], slip_angle=b[:, None], sinkage=z[None, :],
                        model="reference")["Fz"]
    return fz.max(axis=1) >= load


@pytest.fixture(scope="module", params=sorted(SOILS))
def grid(request):
    soil = SOILS[request.param]
    s, b, load = (a.ravel() for a in np.meshgrid(SLIPS, BETAS, LOADS, indexing="ij"))
    cf = evaluate_wheel(soil, WHEEL, slip_ratio=s, slip_angle=b, load=load)
    ref = evaluate_wheel(soil, WHEEL, slip_ratio=s, slip_angle=b, load=load, model="reference")
    ref_at_cf = evaluate_wheel(soil, WHEEL, slip_ratio=s, slip_angle=b, sinkage=cf["sinkage"], model="reference")
    ok = carryable(soil, s, b, load)
    return dict(name=request.param, s=s, b=b, load=load, cf=cf, ref=ref, ref_at_cf=ref_at_cf, ok=ok)


@pytest.mark.slow
def test_most_of_the_grid_is_carried(grid):
    ok, s, load = grid["ok"], grid["s"], grid["load"]
    soil = SOILS[grid["name"]]
    if soil.exponent_varies or soil.sideways_contact:
        # the testbed soils (issue 13): the exponent grows with braking and slip angle, so a locked
        # wheel digs in at any load and at large slip angles the wheel sinks beyond the axle, as on the
        # testbed (trials at 90 deg: 60-84 mm with r = 58 mm; here from 45 deg at s >= 0.8); the
        # agreement tests use the rest
        b = grid["b"]
        assert ok.sum() >= 140, f"{grid['name']}: only {ok.sum()} of {ok.size} states carried"
        assert np.all((s[~ok] <= -1) | ((s[~ok] < 0) & (load[~ok] >= 50)) | (b[~ok] >= np.radians(44)))
        return
    assert ok.sum() >= 170, f"{grid['name']}: only {ok.sum()} of {ok.size} states carried"
    # only heavy loads on locked/strongly slipping wheels can fail to be carried
    assert np.all(load[~ok] >= 20)
    assert np.all((s[~ok] <= -1) | (s[~ok] >= 0.8))


@pytest.mark.slow
def test_reference_sinkage_balances_the_load(grid):
    ok, ref, load = grid["ok"], grid["ref"], grid["load"]
    assert np.max(np.abs(ref["Fz"] - load)[ok] / load[ok]) < 1e-9


@pytest.mark.slow
def test_closed_form_sinkage_and_load_balance(grid):
    ok, cf, ref, load = grid["ok"], grid["cf"], grid["ref"], grid["load"]
    rel = np.abs(cf["sinkage"] - ref["sinkage"]) / ref["sinkage"]
    assert rel[ok].max() < 0.005
    # the closed-form sinkage carries, in the reference model, the load to 0.5 %
    balance = np.abs(grid["ref_at_cf"]["Fz"] - load) / load
    assert balance[ok].max() < 0.005
    # and its own Fz balances the load (3 unrolled Newton steps)
    assert np.max(np.abs(cf["Fz"] - load)[ok] / load[ok]) < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("key, rel, floor", [
    ("Fx", 0.01, 0.1), ("Fy", 0.01, 0.1), ("torque", 0.02, 0.005), ("bulldozing", 0.005, 1e-3),
    ("entry_angle", 0.005, 1e-6),
])
def test_closed_form_outputs_match_reference(grid, key, rel, floor):
    ok, cf, ref = grid["ok"], grid["cf"], grid["ref"]
    err = np.abs(cf[key] - ref[key])[ok]
    bound = np.maximum(rel * np.abs(ref[key][ok]), floor)
    worst = np.argmax(err / bound)
    assert np.all(err <= bound), f"{grid['name']} {key}: error {err[worst]:.3g} > {bound[worst]:.3g}"


def test_closed_form_at_fixed_sinkage_matches_reference():
    """Testbed mode (sinkage given): the same fits, no sinkage iteration in between."""
    soil = SOILS["icra2019"]
    s, b, z = (a.ravel() for a in np.meshgrid(SLIPS, BETAS, [0.004, 0.012, 0.024], indexing="ij"))
    cf = evaluate_wheel(soil, WHEEL, slip_ratio=s, slip_angle=b, sinkage=z)
    ref = evaluate_wheel(soil, WHEEL, slip_ratio=s, slip_angle=b, sinkage=z, model="reference")
    for key in ("Fx", "Fy", "Fz"):
        assert np.all(np.abs(cf[key] - ref[key]) <= np.maximum(0.01 * np.abs(ref[key]), 0.05)), key
