"""Reference wheel model: composite Gauss-Legendre quadrature of the stress integrals.

The moments of :mod:`dynamics.wheel_forces` are integrated separately over
the rear region [theta_2, theta_m] and the front region [theta_m, theta_1]
(the normal stress has a kink at theta_m), each split into ``panels`` equal
panels of ``nodes`` Gauss-Legendre points. The result is an ordinary CasADi
expression (no solver). Defaults: 4 panels x 8 nodes per region; doubling
both changes the forces by less than 1e-6 relative on the test grid (tests
``test_wheel_reference.py``, numbers in docs/wheel.md).

Sinkage from load: :func:`dynamics.sinkage.newton_sinkage` on the quadrature
Fz with REFERENCE_NEWTON_STEPS steps from Bekker's estimate; the residual
|Fz - W| / W is tested below 1e-9 on the grid.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from .branching import Ops
from .contact import contact
from .params import Soil, Wheel
from .sinkage import bekker_sinkage, newton_sinkage
from .wheel_forces import Moments, assemble, moments_from_samples, profile

PANELS = 4
NODES = 8
REFERENCE_NEWTON_STEPS = 8


@functools.lru_cache(maxsize=None)
def unit_rule(panels: int, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on [0, 1] (numbers, not physics)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    t = np.concatenate([(p + 0.5 * (x + 1)) / panels for p in range(panels)])
    return t, np.tile(0.5 * w / panels, panels)


def region_moments(soil, wheel, c, lo, hi, ops: Ops, *, rear: bool, panels: int, nodes: int) -> Moments:
    """Moments over [lo, hi] by the composite rule."""
    t, w = unit_rule(panels, nodes)
    theta = lo + (hi - lo) * ca.DM(t)
    return moments_from_samples(theta, (hi - lo) * ca.DM(w), profile(soil, wheel, c, theta, ops, rear=rear))


def reference_state(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, ops: Ops,
                    *, panels: int = PANELS, nodes: int = NODES) -> dict:
    """Wheel outputs at a given sinkage [m], slip ratio [-], slip angle [rad] by quadrature."""
    c = contact(soil, wheel, sinkage, slip_ratio, slip_angle, ops)
    kw = dict(panels=panels, nodes=nodes)
    m = region_moments(soil, wheel, c, c.theta_2, c.theta_m, ops, rear=True, **kw) + region_moments(
        soil, wheel, c, c.theta_m, c.theta_1, ops, rear=False, **kw
    )
    return assemble(soil, wheel, c, m, ops)


@functools.lru_cache(maxsize=None)
def reference_fz(soil: Soil, wheel: Wheel, ops: Ops) -> ca.Function:
    """(sinkage, slip_ratio, slip_angle) -> (Fz, dFz/dsinkage) of the reference model."""
    z, s, b = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    fz = reference_state(soil, wheel, z, s, b, ops)["Fz"]
    return ca.Function("reference_fz", [z, s, b], [fz, ca.jacobian(fz, z)])


def reference_sinkage(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, ops: Ops):
    """Sinkage [m] with reference Fz = load [N] (Newton from Bekker's estimate)."""
    return newton_sinkage(reference_fz(soil, wheel, ops), wheel, load, slip_ratio, slip_angle,
                          bekker_sinkage(soil, wheel, load), REFERENCE_NEWTON_STEPS, ops)
