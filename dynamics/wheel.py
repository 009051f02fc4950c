"""One rigid grousered wheel in deformable soil, at any slip ratio and slip angle.

Public API of the wheel-soil model. The physics: Wong-Reece normal
stress with Bekker's pressure-sinkage law, Janosi-Hanamoto shear with the
Mohr-Coulomb limit, extended to slip angle as in Ishigami et al. (2007)
(lateral shear and side-wall bulldozing in Fy), frontal bulldozing after the
Nagaoka dissertation eq. (3.32), slip-sinkage eq. (3.29) as an option. See
:mod:`dynamics.stress` (stresses and conventions), :mod:`dynamics.contact`
(angles), :mod:`dynamics.bulldozing`, :mod:`dynamics.wheel_forces` (force
integrals and signs).

Two evaluation models of the same physics (``model=``):

* ``"closed-form"``: quadratic fits of the stresses on [theta_2, theta_m] and
  [theta_m, theta_1] integrated exactly (Jia, Smith & Peng 2013), non-iterative
  sinkage from load (:mod:`dynamics.wheel_closed_form`).
* ``"reference"``: composite Gauss-Legendre quadrature, sinkage from load by
  Newton iteration to 1e-9 (:mod:`dynamics.wheel_reference`).

Each comes exact (``ops=EXACT``) or smooth (``ops=Ops.smooth(k)``: C2 in s,
beta and sinkage). Inputs are floats or CasADi SX expressions (the NLP makes
sinkage a decision variable with Fz(sinkage) = load); nothing branches in
Python on their values.

Outputs (:data:`WHEEL_OUTPUTS`, SI): sinkage [m], entry_angle theta_1 [rad],
exit_angle theta_2 [rad], Fx drawbar pull along the heading, forward positive,
without frontal bulldozing [N]; Fy soil force along the axle, positive to the
wheel's right (Fy > 0 for beta > 0, odd in beta) [N]; Fz vertical load carried
[N]; torque T driving torque about the axle [N m]; bulldozing frontal
bulldozing resistance >= 0, acting against the heading [N].

Slip convention (:mod:`dynamics.kinematics`): s = 1 - v / (r omega) driving,
s = r omega / v - 1 braking, s = -1 locked; beta > 0 the wheel turned right of
its direction of travel.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from .branching import EXACT, Ops
from .contact import dynamic_sinkage
from .errors import InputError
from .params import Soil, Wheel, check_state
from .wheel_closed_form import closed_form_sinkage, closed_form_state
from .wheel_forces import WHEEL_OUTPUTS
from .wheel_reference import reference_sinkage, reference_state

MODELS = ("closed-form", "reference")

_STATE = {"closed-form": closed_form_state, "reference": reference_state}
_SINKAGE = {"closed-form": closed_form_sinkage, "reference": reference_sinkage}


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise InputError(f"model = '{model}' is unknown: allowed {', '.join(MODELS)}")


def wheel_state(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, *, ops: Ops = EXACT,
                model: str = "closed-form", slip_sinkage: bool = False) -> dict:
    """Wheel outputs at a fixed sinkage, as on the seed paper's testbed (wheel lowered to h0).

    Parameters
    ----------
    sinkage : float or casadi SX
        z0 [m] in (0, 2 r). With ``slip_sinkage`` it is the static sinkage h0
        and the wheel runs at h = h0 + c4 max(s, 0) (dissertation eq. 3.29).
    slip_ratio : float or casadi SX
        s in [-1, 1) [-].
    slip_angle : float or casadi SX
        beta in [-pi/2, pi/2] [rad].

    Returns
    -------
    dict
        keys :data:`WHEEL_OUTPUTS`; ``Fz`` is the load this sinkage carries.
    """
    _check_model(model)
    check_state(wheel, sinkage=sinkage, slip_ratio=slip_ratio, slip_angle=slip_angle)
    if slip_sinkage:
        sinkage = dynamic_sinkage(soil, wheel, sinkage, slip_ratio, ops)
    return _STATE[model](soil, wheel, sinkage, slip_ratio, slip_angle, ops)


def sinkage_from_load(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, *, ops: Ops = EXACT,
                      model: str = "closed-form"):
    """Sinkage z0 [m] at which the model's Fz equals ``load`` [N] (an expression, no solver).

    Closed form: Bekker's estimate + 3 unrolled Newton steps (residual <= 5e-5
    relative on the test grid); reference: 4 more Newton steps on the
    quadrature Fz (<= 1e-9). Where no sinkage below the axle carries the load
    (a locked wheel in frictional sand under a heavy load: the front shear
    pulls the wheel down, so Fz(z0) has a ceiling) the result does not balance
    the load; compare Fz with the load to detect it (docs/wheel.md, Limits).
    """
    _check_model(model)
    check_state(wheel, load=load, slip_ratio=slip_ratio, slip_angle=slip_angle)
    return _SINKAGE[model](soil, wheel, load, slip_ratio, slip_angle, ops)


def load_slip_ratio(slip_ratio, slip_sinkage: bool):
    """The slip ratio at which the static sinkage carries the wheel's load.

    With slip-sinkage (dissertation eq. 3.29) the sinkage that carries the load
    is the static one, h0 at s = 0 (same slip angle), and the wheel runs at
    h0 + c4 max(s, 0); without it the sinkage carries the load at the running slip.
    """
    return 0.0 * slip_ratio if slip_sinkage else slip_ratio


def wheel_state_from_load(soil: Soil, wheel: Wheel, load, slip_ratio, slip_angle, *, ops: Ops = EXACT,
                          model: str = "closed-form", slip_sinkage: bool = False) -> dict:
    """Wheel outputs under a vertical ``load`` [N]; Fz == load to the model's accuracy.

    With ``slip_sinkage`` the static sinkage h0 is the one that carries the
    load without slip (s = 0, same beta) and the wheel runs at
    h = h0 + c4 max(s, 0) (eq. 3.29): the sinkage is then kinematic, and Fz
    reports what that sinkage carries (no longer equal to ``load`` for s > 0).
    """
    h0 = sinkage_from_load(soil, wheel, load, load_slip_ratio(slip_ratio, slip_sinkage), slip_angle, ops=ops,
                           model=model)
    return wheel_state(soil, wheel, h0, slip_ratio, slip_angle, ops=ops, model=model, slip_sinkage=slip_sinkage)


@functools.lru_cache(maxsize=64)
def wheel_function(soil: Soil, wheel: Wheel, *, given: str = "sinkage", ops: Ops = EXACT,
                   model: str = "closed-form", slip_sinkage: bool = False) -> ca.Function:
    """casadi.Function (given, slip_ratio, slip_angle) -> WHEEL_OUTPUTS, all scalars, named.

    ``given`` is "sinkage" (input ``sinkage`` [m]) or "load" (input ``load``
    [N]). Cached on its (hashable, frozen) arguments.
    """
    if given not in ("sinkage", "load"):
        raise InputError(f"given = '{given}' is unknown: allowed sinkage, load")
    x, s, b = ca.SX.sym(given), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    build = wheel_state if given == "sinkage" else wheel_state_from_load
    out = build(soil, wheel, x, s, b, ops=ops, model=model, slip_sinkage=slip_sinkage)
    name = f"wheel_{model.replace('-', '_')}_{given}"
    return ca.Function(name, [x, s, b], [out[k] for k in WHEEL_OUTPUTS],
                       [given, "slip_ratio", "slip_angle"], list(WHEEL_OUTPUTS),
                       {"allow_duplicate_io_names": True})  # input and output "sinkage"


def _check_array(wheel: Wheel, field: str, values: np.ndarray) -> None:
    """check_state on the extreme (or first non-finite) values of an array."""
    bad = values[~np.isfinite(values)]
    probes = [float(bad[0])] if bad.size else [float(values.min()), float(values.max())]
    for v in probes:
        check_state(wheel, **{field: v})


def evaluate_wheel(soil: Soil, wheel: Wheel, *, slip_ratio, slip_angle, sinkage=None, load=None,
                   ops: Ops = EXACT, model: str = "closed-form", slip_sinkage: bool = False) -> dict:
    """Evaluate the wheel on numpy inputs (broadcast together) through the mapped casadi.Function.

    Exactly one of ``sinkage`` [m] / ``load`` [N] is given; ``slip_ratio`` [-],
    ``slip_angle`` [rad]. Returns a dict of arrays of the broadcast shape, keys
    :data:`WHEEL_OUTPUTS`. Inputs are validated (:func:`dynamics.params.check_state`).
    """
    if (sinkage is None) == (load is None):
        raise InputError("give exactly one of sinkage, load")
    given, value = ("sinkage", sinkage) if load is None else ("load", load)
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (value, slip_ratio, slip_angle)))
    shape = arrays[0].shape
    for field, a in zip((given, "slip_ratio", "slip_angle"), arrays):
        if a.size:
            _check_array(wheel, field, a)
    n = int(np.prod(shape))
    if n == 0:
        return {k: np.zeros(shape) for k in WHEEL_OUTPUTS}
    f = wheel_function(soil, wheel, given=given, ops=ops, model=model, slip_sinkage=slip_sinkage)
    res = f.map(n)(*(a.reshape(1, n) for a in arrays))
    return {k: np.asarray(v).reshape(shape) for k, v in zip(WHEEL_OUTPUTS, res)}


__all__ = ["WHEEL_OUTPUTS", "MODELS", "wheel_state", "sinkage_from_load", "wheel_state_from_load", "load_slip_ratio",
           "wheel_function", "evaluate_wheel"]
