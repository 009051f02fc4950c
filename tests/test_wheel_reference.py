"""The reference model: quadrature convergence, sinkage root, and the physics check of docs/references.md."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from dynamics.branching import EXACT
from dynamics.presets import SOILS, soil, wheel
from dynamics.wheel import evaluate_wheel
from dynamics.wheel_reference import NODES, PANELS, reference_state

WHEEL = wheel("k10-mini")
FORCES = ("Fx", "Fy", "Fz", "torque")


def quadrature_function(s, panels, nodes, n):
    x = ca.SX.sym("x", 3)
    out = reference_state(s, WHEEL, x[0], x[1], x[2], EXACT, panels=panels, nodes=nodes)
    return ca.Function("f", [x], [ca.vertcat(*[out[k] for k in FORCES])]).map(n)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SOILS))
def test_quadrature_is_converged(name):
    """Default rule against four times the panels: within 1e-6 of each force's largest value."""
    z, s, b = (a.ravel() for a in np.meshgrid([0.002, 0.01, 0.02, 0.04], [-1, -0.5, 0, 0.5, 0.9],
                                               np.radians([0, 30, 60, 90]), indexing="ij"))
    x = np.vstack([z, s, b])
    coarse = np.array(quadrature_function(SOILS[name], PANELS, NODES, z.size)(x))
    fine = np.array(quadrature_function(SOILS[name], 4 * PANELS, NODES, z.size)(x))
    scale = np.abs(fine).max(axis=1)
    assert np.all(np.abs(coarse - fine).max(axis=1) <= 1e-6 * scale)


def test_notes_physics_check():
    """docs/references.md: icra2019 + k10-mini under 10 N: negative drawbar pull at every slip ratio,
    about -2.9 N at s = 0 and -1.2 N at s = 0.8, sinkage near 9.7 mm.

    This implementation (shear force element at the shear radius r + h_g) gives
    -2.61 N and -0.82 N with 9.3 and 10.1 mm (docs/wheel.md explains the
    difference); asserted: the sign at every slip, the rise with slip, and
    the sinkage within 5 % of the notes.
    """
    s = np.linspace(-0.5, 0.9, 15)
    out = evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=s, slip_angle=0.0, load=10.0, model="reference")
    assert np.all(out["Fx"] < 0)
    at = evaluate_wheel(soil("icra2019"), WHEEL, slip_ratio=np.array([0.0, 0.8]), slip_angle=0.0, load=10.0,
                        model="reference")
    assert at["Fx"][1] > at["Fx"][0] + 1.0
    assert -3.2 < at["Fx"][0] < -2.4 and -1.3 < at["Fx"][1] < -0.6
    assert np.all(np.abs(at["sinkage"] - 0.0097) < 0.05 * 0.0097)


@pytest.mark.parametrize("name", sorted(SOILS))
def test_load_grows_with_sinkage_when_driving(name):
    """Fz(z0) is increasing for a driven wheel below the axle, so the load has one root."""
    z = np.linspace(0.05, 1.0, 40) * WHEEL.radius
    for s in (0.0, 0.5):
        fz = evaluate_wheel(SOILS[name], WHEEL, slip_ratio=s, slip_angle=0.3, sinkage=z, model="reference")["Fz"]
        assert np.all(np.diff(fz) > 0)


def test_locked_wheel_in_sand_has_a_load_ceiling():
    """Locked wheel, toyoura sand: the front shear pulls the wheel down, so Fz(z0) peaks
    below the axle (the reason some heavy-load grid states have no sinkage)."""
    z = np.linspace(0.05, 1.0, 60) * WHEEL.radius
    fz = evaluate_wheel(soil("toyoura"), WHEEL, slip_ratio=-1.0, slip_angle=0.0, sinkage=z, model="reference")["Fz"]
    i = int(np.argmax(fz))
    assert 0 < i < z.size - 1 and fz[i] < 20.0
