"""Sinkage from vertical load: a first estimate and unrolled Newton steps, as CasADi expressions.

Both wheel models find the sinkage z0 with Fz(z0, s, beta) = W the same way,
with a fixed number of Newton steps written out as an expression (no loop
that depends on the state, no solver), so the result is an ordinary CasADi
expression of (W, s, beta): C2 where Fz is, and usable inside an NLP.

* Start: Bekker's sinkage of a rigid wheel (Bekker 1969; Wong, Theory of
  Ground Vehicles eq. 2.53 form),
  z = [3 W / ((3 - n) k_g b sqrt(2 r))]^(2 / (2 n + 1)),
  k_g the grouser-blended (and laterally softened) modulus (:func:`dynamics.stress.contact_modulus`).
* Newton in logarithms, g(l) = log Fz(e^l) - log W with l = log z0: Fz grows
  roughly like z0^(n + 1/2), so g is nearly linear in l and the iteration
  converges in a few steps from Bekker's estimate. Steps are clipped to
  +/- 1 (a factor e) and z0 is kept below 2 r.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from .branching import Ops
from .params import Soil, Wheel
from .stress import contact_modulus

#: Floor of Fz inside the logarithm [N] (Fz <= 0 only far from a solution).
FZ_FLOOR = 1e-9
#: Floor of the log-log slope d log Fz / d log z0 [-] (physical values ~ n + 1/2).
MIN_LOG_SLOPE = 0.2
#: Largest Newton step in log z0 [-].
MAX_LOG_STEP = 1.0
#: Largest sinkage as a fraction of the diameter [-].
MAX_SINKAGE_FRACTION = 1 - 1e-6


def bekker_sinkage(soil: Soil, wheel: Wheel, load, exponent=None, slip_angle=0.0):
    """Bekker's rigid-wheel sinkage [m] under ``load`` [N] (start of the Newton iteration).

    ``exponent``: n at the state (:func:`dynamics.contact.sinkage_exponent`); default n0;
    ``slip_angle`` [rad] for the lateral softening of the modulus (:func:`dynamics.stress.contact_modulus`).
    """
    n = soil.sinkage_exponent if exponent is None else exponent
    k = contact_modulus(soil, wheel, n, slip_angle)
    scale = (3 - n) * k * wheel.width * math.sqrt(2 * wheel.radius)
    return (3 * load / scale) ** (2 / (2 * n + 1))


def newton_sinkage(fz: ca.Function, wheel: Wheel, load, slip_ratio, slip_angle, start, steps: int, ops: Ops):
    """z0 [m] after ``steps`` Newton steps on log Fz(z0) = log W from ``start``.

    Parameters
    ----------
    fz : casadi.Function
        (sinkage, slip_ratio, slip_angle) -> (Fz, dFz/dsinkage).
    """
    log_max = math.log(MAX_SINKAGE_FRACTION * wheel.diameter)
    log_w = ca.log(load)
    ell = ops.min(ca.log(start), log_max, 1e-3)
    for _ in range(steps):
        z = ca.exp(ell)
        f, df = fz(z, slip_ratio, slip_angle)
        f = ops.max(f, FZ_FLOOR, 1e-3 * FZ_FLOOR)
        slope = ops.max(z * df / f, MIN_LOG_SLOPE, 0.05)
        step = ops.clip((log_w - ca.log(f)) / slope, -MAX_LOG_STEP, MAX_LOG_STEP, 0.05)
        ell = ops.min(ell + step, log_max, 1e-3)
    return ca.exp(ell)


def load_function(state, soil: Soil, wheel: Wheel, ops: Ops):
    """(sinkage, slip_ratio, slip_angle) -> (Fz, dFz/dsinkage) of a wheel model, for :func:`newton_sinkage`.

    ``state(soil, wheel, sinkage, slip_ratio, slip_angle, ops) -> dict`` is the
    model's fixed-sinkage state (closed form or reference); cached per model,
    soil, wheel and variant. A soil with symbolic fields (:meth:`Soil.with_symbols`)
    gets a Function of them too, called with those symbols (not cached).
    """
    fields = [v for v in vars(soil).values() if isinstance(v, ca.SX)]
    if not fields:
        return _load_function(state, soil, wheel, ops)
    symbols = ca.symvar(ca.vertcat(*fields))
    z, s, b = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    fz = state(soil, wheel, z, s, b, ops)["Fz"]
    f = ca.Function("parametric_fz", [z, s, b, ca.vertcat(*symbols)], [fz, ca.jacobian(fz, z)])
    return lambda sinkage, slip_ratio, slip_angle: f(sinkage, slip_ratio, slip_angle, ca.vertcat(*symbols))


@functools.lru_cache(maxsize=None)
def _load_function(state, soil: Soil, wheel: Wheel, ops: Ops) -> ca.Function:
    z, s, b = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    fz = state(soil, wheel, z, s, b, ops)["Fz"]
    name = getattr(state, "__name__", "wheel").replace("_state", "") + "_fz"
    return ca.Function(name, [z, s, b], [fz, ca.jacobian(fz, z)])

