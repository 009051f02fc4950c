"""Slip kinematics shared by the wheel and trench models.

Convention (one place for the whole package)
--------------------------------------------
The slip ratio ``s`` is defined on the wheel's speed of travel ``v`` (the
carriage speed on the seed paper's testbed), and the slip angle ``beta`` is
the angle between the wheel's heading and its direction of travel, positive
with the wheel turned to the right of travel (seed paper Fig. 3b):

* driving, ``s >= 0``: ``s = 1 - v / (r omega)``;
* braking, ``s < 0``: ``s = r omega / v - 1``; ``s = -1`` is a locked wheel.

So the *spin ratio* ``rho = r omega / v`` is ``1 / (1 - s)`` when driving and
``1 + s`` when braking; it is continuous (and C1) at ``s = 0``. The velocity
of the wheel centre has the component ``v cos(beta)`` along the heading and
``v sin(beta)`` across it, so Ishigami et al. (2007)'s lateral displacement
``j_y = r (1 - s_I) (theta_1 - theta) tan(beta)``, with ``s_I`` defined on the
heading component, reads ``r sin(beta) (theta_1 - theta) / rho`` here: finite
at ``beta = 90 deg``, where the seed paper still reports slip ratios.
"""

from __future__ import annotations

from .branching import Ops

#: Smallest spin ratio used in divisions (a locked wheel has rho = 0): shear
#: displacement is then about 1e3 wheel radii, fully mobilising the shear
#: stress, which is the physics of a locked wheel.
MIN_SPIN_RATIO = 1e-3

#: Slip ratio cap below 1 (s = 1 is a wheel spinning in place: v = 0).
MAX_SLIP_RATIO = 0.999


def spin_ratio(slip_ratio, ops: Ops, floor: float = MIN_SPIN_RATIO):
    """rho = r omega / v [-] for the slip-ratio convention of this module.

    Parameters
    ----------
    slip_ratio : float or casadi expression
        s in [-1, 1).
    ops : Ops
        Exact or smooth branch primitives.
    floor : float
        Smallest value returned (default :data:`MIN_SPIN_RATIO`, for divisions;
        0 keeps a locked wheel's rho = 0).
    """
    s = ops.min(slip_ratio, MAX_SLIP_RATIO, 1e-3)
    driving = 1.0 / (1.0 - s)
    braking = 1.0 + s
    # Both branches are 1 with slope 1 at s = 0, so the blend width matters little.
    rho = ops.where(s, driving, braking, 0.02)
    return ops.max(rho, floor, 1e-4)


def inverse_spin_ratio(slip_ratio, ops: Ops):
    """v / (r omega) = 1 / rho [-], floored spin ratio (finite for a locked wheel)."""
    return 1.0 / spin_ratio(slip_ratio, ops)
