"""A Screw Drive Rover unit, and the rover on two of them, at a sinkage, slip and slip angle (Nagaoka 2011, ch. 3).

Public API of the rover's traction. Two models of the soil-screw interaction
(``model=``): ``"conventional"`` (section 3.4, :mod:`dynamics.screw.conventional`)
and ``"synthetic"`` (section 3.5, :mod:`dynamics.screw.synthetic`). Both add
the frontal bulldozing of the cylinder's hemispherical front (eqs. 3.32-3.33)
and slip-sinkage h = h0 + c4 s (eq. 3.29, c4 = ``soil.slip_sinkage``).

Frame and signs: x along the unit's axis, forward; y to the right; slip
s = 1 - v_x / (p omega / 2 pi) on the axial speed (eq. 3.7; the laboratory
tests' eq. 4.1 takes v_x = v cos(alpha)); slip angle alpha > 0 when the travel
is turned to the left of the axis (as the wheel's beta > 0, heading turned
right of travel). The rover (:func:`screw_rover_state`) carries a right- and
a left-handed unit, counter-rotating so that both thrust forward (the sgn(omega)
of eqs. 3.34, 3.37): at alpha = 0 their lateral forces cancel.

Outputs (:data:`SCREW_OUTPUTS`, SI): sinkage h [m], entry_angle theta_sf and
exit_angle theta'_sr [rad], Fx drawbar pull along x including the bulldozing
[N], Fy lateral force to the right [N], Fz the vertical load the sinkage
carries, the same in both models (:func:`envelope_load`) [N], torque the driving torque about the axis [N m] (summed over the
rover's two units), bulldozing the front caps' resistance 2 r0 B >= 0 [N].
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from ..branching import EXACT, Ops
from ..bulldozing import bulldozing_per_width
from ..contact import Contact
from ..errors import InputError, ParameterError, check_range
from ..params import DEG, Soil
from ..stress import normal_stress
from . import quadrature
from .arrays import broadcast_inputs, map_outputs
from .conventional import conventional_forces
from .geometry import bulldozing_depth, envelope, max_sinkage, running_sinkage, unit_contact
from .params import ScrewUnit
from .synthetic import check_not_self_locking, synthetic_forces

MODELS = ("conventional", "synthetic")
SCREW_OUTPUTS = ("sinkage", "entry_angle", "exit_angle", "Fx", "Fy", "Fz", "torque", "bulldozing")
#: Largest slip angle [rad]: the laboratory tests used +-10 deg (Fig. 4.6); beyond 45 deg the travel is
#: more sideways than along the axis, which neither model describes.
MAX_SLIP_ANGLE = 45 * DEG

_FORCES = {"conventional": conventional_forces, "synthetic": synthetic_forces}


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise InputError(f"model = '{model}' is unknown: allowed {', '.join(MODELS)}")


def front_bulldozing(soil: Soil, unit: ScrewUnit, sinkage, slip_angle, ops: Ops):
    """(against x, along +y, magnitude) [N] of the front cap's bulldozing (eqs. 3.32-3.33).

    B(h_B) per unit width of eq. (3.32) on the hemispherical front of radius
    r0 (:func:`dynamics.bulldozing.bulldozing_per_width`), integrated over the
    half circle facing the travel, Theta in [alpha, pi + alpha] (eq. 3.33):
    r0 B int sin = 2 r0 B cos(alpha) against x and r0 B int cos = 2 r0 B
    sin(alpha) to the right (against the travel, turned left for alpha > 0).
    """
    magnitude = 2 * unit.cylinder_radius * bulldozing_per_width(
        soil, unit.cylinder_radius, bulldozing_depth(unit, sinkage, ops))
    return magnitude * ca.cos(slip_angle), magnitude * ca.sin(slip_angle), magnitude


def envelope_load(soil: Soil, unit: ScrewUnit, c: Contact, ops: Ops):
    """b R0 int sigma cos(theta) dtheta [N]: the vertical load the envelope's normal stress carries at this sinkage.

    A property of the sinkage, not of a model's reading of the shear, so both
    models report it (the shear's vertical part is left out, as the wheel's
    load is dominated by sigma).
    """
    def f(theta, rear):
        return normal_stress(soil, envelope(unit), c, theta, ops, rear=rear) * ca.cos(theta)

    total = quadrature.over_contact(f, c)
    return unit.length * unit.flight_radius * total


def screw_unit_state(soil: Soil, unit: ScrewUnit, sinkage, slip, slip_angle=0.0, *, handedness: int = 1,
                     model: str = "conventional", ops: Ops = EXACT) -> dict:
    """One unit's outputs (keys :data:`SCREW_OUTPUTS`) at static sinkage h0 [m], slip s [-], slip angle alpha [rad].

    ``handedness`` +1 (thrust along (cos eta, sin eta): to the right) or -1
    (its mirror image). Inputs are floats or CasADi SX; numeric ones are
    validated (:func:`check_screw_state`).
    """
    _check_model(model)
    if handedness not in (1, -1):
        raise InputError(f"handedness = {handedness} is out of range: allowed 1, -1")
    check_screw_state(soil, unit, sinkage=sinkage, slip=slip, slip_angle=slip_angle)
    if model == "synthetic":
        check_not_self_locking(unit)
    h = running_sinkage(soil, unit, sinkage, slip, ops)
    c = unit_contact(soil, unit, h, slip, ops)
    f = _FORCES[model](soil, unit, c, slip, slip_angle, handedness, ops)
    bx, by, b = front_bulldozing(soil, unit, h, slip_angle, ops)
    return {"sinkage": h, "entry_angle": c.theta_1, "exit_angle": c.theta_2, "Fx": f["axial"] - bx,
            "Fy": f["lateral"] + by, "Fz": envelope_load(soil, unit, c, ops), "torque": f["torque"], "bulldozing": b}


def screw_rover_state(soil: Soil, unit: ScrewUnit, sinkage, slip, slip_angle=0.0, *, model: str = "conventional",
                      ops: Ops = EXACT) -> dict:
    """The dual-unit rover: the sum of a right- and a left-handed unit (eqs. 3.34, 3.37); keys :data:`SCREW_OUTPUTS`.

    Forces, load, torque and bulldozing are summed; sinkage and angles are the units' (equal).
    """
    right = screw_unit_state(soil, unit, sinkage, slip, slip_angle, handedness=1, model=model, ops=ops)
    left = screw_unit_state(soil, unit, sinkage, slip, slip_angle, handedness=-1, model=model, ops=ops)
    summed = ("Fx", "Fy", "Fz", "torque", "bulldozing")
    return {k: right[k] + left[k] if k in summed else right[k] for k in SCREW_OUTPUTS}


def check_screw_state(soil: Soil, unit: ScrewUnit, *, sinkage=None, slip=None, slip_angle=None) -> None:
    """Validate a numeric state; symbolic arguments are skipped.

    sinkage h0 in (0, R0 + r0) m and, with the slip, h0 + c4 s below R0 + r0
    (the front cap buried); slip s in [0, 1] (driving, as the dissertation's
    models); slip angle in [-45, 45] deg.
    """
    def num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    top = max_sinkage(unit)
    bounds = "the upper bound is R0 + r0, where the unit's front is buried"
    if num(sinkage):
        check_range("sinkage", sinkage, 0, top, lo_open=True, unit="m", bounds=bounds)
    if num(slip):
        check_range("slip", slip, 0, 1)
    if num(slip_angle):
        check_range("slip_angle", slip_angle, -MAX_SLIP_ANGLE, MAX_SLIP_ANGLE, unit="deg", scale=1 / DEG)
    if num(sinkage) and num(slip):
        h = sinkage + soil.slip_sinkage * slip
        if not h < top:
            raise ParameterError("sinkage h0 + c4 s", h, f"(0, {top:g}) m ({bounds})", "m")


@functools.lru_cache(maxsize=64)
def screw_function(soil: Soil, unit: ScrewUnit, *, model: str = "conventional", ops: Ops = EXACT,
                   single: bool = False) -> ca.Function:
    """casadi.Function (sinkage, slip, slip_angle) -> SCREW_OUTPUTS of the rover (or one right-handed unit)."""
    _check_model(model)
    h, s, a = ca.SX.sym("sinkage"), ca.SX.sym("slip"), ca.SX.sym("slip_angle")
    state = screw_unit_state if single else screw_rover_state
    out = state(soil, unit, h, s, a, model=model, ops=ops)
    name = f"screw_{'unit' if single else 'rover'}_{model}"
    return ca.Function(name, [h, s, a], [out[k] for k in SCREW_OUTPUTS], ["static_sinkage", "slip", "slip_angle"],
                       list(SCREW_OUTPUTS))


def evaluate_screw(soil: Soil, unit: ScrewUnit, *, sinkage, slip, slip_angle=0.0, model: str = "conventional",
                   ops: Ops = EXACT, single: bool = False) -> dict:
    """Evaluate the rover (or one unit, ``single``) on numpy inputs broadcast together.

    ``sinkage`` the static sinkage h0 [m], ``slip`` [-], ``slip_angle`` [rad].
    Returns a dict of arrays of the broadcast shape, keys :data:`SCREW_OUTPUTS`.
    Inputs are validated (:func:`check_screw_state`) at their extremes.
    """
    _check_model(model)
    if model == "synthetic":
        check_not_self_locking(unit)
    shape, flat = broadcast_inputs((sinkage, slip, slip_angle), ("sinkage", "slip", "slip_angle"),
                                   lambda **state: check_screw_state(soil, unit, **state))
    if flat[0].size:
        worst = int(np.argmax(flat[0] + soil.slip_sinkage * flat[1]))  # the deepest running sinkage
        check_screw_state(soil, unit, sinkage=float(flat[0][worst]), slip=float(flat[1][worst]))
    return map_outputs(screw_function(soil, unit, model=model, ops=ops, single=single), shape, flat, SCREW_OUTPUTS)


def unit_contact_area(soil: Soil, unit: ScrewUnit, sinkage: float, slip: float = 0.0) -> float:
    """b R0 (theta_sf - theta'_sr) [m^2]: the envelope's area in contact (for comparisons at equal area, Fig. 3.21)."""
    h = sinkage + soil.slip_sinkage * slip
    theta_f = 2 * math.asin(math.sqrt(h / (2 * unit.flight_radius)))
    return unit.length * unit.flight_radius * (1 + unit.rear_angle_ratio) * theta_f
