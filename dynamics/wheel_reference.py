"""Reference wheel model: composite Gauss-Legendre quadrature of the stress integrals.

The moments of :mod:`dynamics.wheel_forces` are integrated separately over
the rear region [theta_2, theta_m] and the front region [theta_m, theta_1]
(the normal stress has a kink at theta_m), each on a graded variable (nodes
clustered where the stress vanishes, :func:`region_moments`) split into
``panels`` equal panels of ``nodes`` Gauss-Legendre points. The result is an
ordinary CasADi expression (no solver). Defaults: 8 panels x 16 nodes per
region; against 32 x 16 the forces differ by less than 1e-6 of the largest
value of each force on the test grid (``tests/test_wheel_reference.py``,
numbers in docs/wheel.md). The remaining error comes from the sign change of
j_x inside the contact, where the exact shear law is only C1.

Sinkage from load: :func:`dynamics.sinkage.newton_sinkage` on the quadrature
Fz with REFERENCE_NEWTON_STEPS steps from the closed-form sinkage; the
residual |Fz - W| / W is tested below 1e-9 on the grid wherever a root exists
below the axle (a locked wheel in frictional sand may have none: the front
shear pulls it down, see docs/wheel.md).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from .branching import Ops
from .contact import contact
from .params import Soil, Wheel
from .sinkage import load_function, newton_sinkage
from .wheel_closed_form import closed_form_sinkage
from .wheel_forces import Moments, assemble, moments_from_samples, profile

PANELS = 8
GRADING = 2
NODES = 16
REFERENCE_NEWTON_STEPS = 4


@functools.lru_cache(maxsize=None)
def unit_rule(panels: int, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on [0, 1] (numbers, not physics)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    t = np.concatenate([(p + 0.5 * (x + 1)) / panels for p in range(panels)])
    return t, np.tile(0.5 * w / panels, panels)


def region_moments(soil, wheel, c, lo, hi, ops: Ops, *, rear: bool, panels: int, nodes: int) -> Moments:
    """Moments over [lo, hi] by the composite rule on a graded variable.

    theta = edge + (other - edge) u^GRADING, u in [0, 1], with ``edge`` the end
    where the stress vanishes: theta_2 for the rear region (sigma ~
    (theta - theta_2)^n there) and theta_1 for the front (sigma ~
    (theta_1 - theta)^n, and the shear boundary layer of a locked wheel). The
    grading clusters nodes there and makes the integrand smooth in u.
    """
    t, w = unit_rule(panels, nodes)
    u = ca.DM(t)
    edge, other = (lo, hi) if rear else (hi, lo)
    theta = edge + (other - edge) * u**GRADING
    weights = (hi - lo) * GRADING * u ** (GRADING - 1) * ca.DM(w)  # |d theta / d u| du
    return moments_from_samples(theta, weights, profile(soil, wheel, c, theta, ops, rear=rear))


def reference_state(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, ops: Ops,
                    *, panels: int = PANELS, nodes: int = NODES) -> dict:
    """Wheel outputs at a given sinkage [m], slip ratio [-], slip angle [rad] by quadrature."""
    c = contact(soil, wheel, sinkage, slip_ratio, slip_angle, ops)
    kw = dict(panels=panels, nodes=nodes)
    m = region_moments(soil, wheel, c, c.theta_2, c.theta_m, ops, rear=True, **kw) + region_moments(
        soil, wheel, c, c.theta_m, c.theta_1, ops, rear=False, **kw
    )
    return assemble(soil, wheel, c, m, ops)


def reference_sinkage(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, ops: Ops):
    """Sinkage [m] with reference Fz = load [N].

    Newton on the reference Fz, started from the closed-form sinkage (within a
    few per cent of the root, so four quadratically converging steps reach
    rounding level where a root exists below the axle).
    """
    start = closed_form_sinkage(soil, wheel, load, slip_ratio, slip_angle, ops)
    return newton_sinkage(load_function(reference_state, soil, wheel, ops), wheel, load, slip_ratio, slip_angle,
                          start, REFERENCE_NEWTON_STEPS, ops)
