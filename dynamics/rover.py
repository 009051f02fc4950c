"""Four-wheel rover on two rockers with one trenching wheel: statics, traction, rocker moment.

Physics only (no solver). Every function takes wheel-state dicts as returned by
:func:`dynamics.wheel.wheel_state` (keys ``sinkage, entry_angle, exit_angle, Fx,
Fy, Fz, torque, bulldozing``; numbers or casadi expressions) and returns casadi
expressions, so the schedule NLP (smooth wheel states) and the verifier (exact
wheel states) share one code.

Frame and conventions
---------------------
x forward (direction of travel), y to the right, z up; origin on the
undisturbed surface below the mid-wheelbase (as :class:`dynamics.params.Rover`).
The wheel axles sit at ``x = +/- wheelbase / 2`` (front / rear) and
``y = +/- track / 2`` (right / left). A wheel's heading is turned by its slip
angle ``beta`` to the right of travel (seed paper Fig. 3b), so its unit heading
is ``(cos beta, sin beta)`` and its axle (to the wheel's right) is
``(-sin beta, cos beta)`` in (x, y). The soil force on a wheel, with the wheel
model's Fx (drawbar pull along the heading), Fy (along the axle, to the
wheel's right) and frontal bulldozing (against the heading), is

    along travel  F_t = Fx cos(beta) - Fy sin(beta) - bulldozing cos(beta)
    lateral       F_l = Fx sin(beta) + Fy cos(beta) - bulldozing sin(beta)

Rocker moment sign: ``rocker_moment`` is the moment about the rocker pivot's
transverse axis that tends to pitch the FRONT of the rocker DOWN (nose-down
positive). Seed paper Sec. IV ("Selection of trenching wheel"): the net moment
about a rover's rocker tends to pitch its front down when one wheel trenches,
whichever wheel trenches; that pushes a trenching front wheel deeper.

Static loads
------------
Weight ``W = m g`` acts at ``cg_x`` on the centre line; each rocker carries
``W / 2`` at its pivot plus half of the body's pitch moment through the
differential. Moment balance of each rocker about its pivot then gives the
lever rule ``N_front = W/4 (1 + 2 cg_x / L)``, ``N_rear = W/4 (1 - 2 cg_x / L)``
(independent of ``pivot_x``). These are the loads the wheel models carry
(equality ``Fz(sinkage) = load`` in the planner's "static" load model). With
those loads the vertical terms of the rocker moment cancel, so the moment is
made by the horizontal soil forces acting below the pivot and by the soil's
couple on each wheel: the quantity whose sign the paper's argument is about.
The quasi-static load transfer that a free pivot allows is
:func:`rocker_load_transfer`; :func:`free_pivot_loads` gives the loads of
rockers in moment equilibrium about their pivots (the planner's "free-pivot"
load model, which solves them together with the sinkages).

Simplifications (stated, not hidden): each wheel meets undisturbed soil (no
multi-pass rut effects behind the front wheel); the soil's resultant on a
wheel is reduced to the axle, at height ``r - sinkage``, as a force plus the
couple ``-torque`` about the axle (the normal stress on a rigid rim passes
through the axle, so the couple is the shear's, balanced by the motor torque);
the frontal bulldozing resultant acts at 2/3 of the sinkage below the surface
(a linearly increasing passive pressure); the rocker and wheel masses are
lumped into the body. Yaw balance is not modelled.
"""

from __future__ import annotations

import math

from typing import Literal, get_args

import casadi as ca

from .branching import EXACT, Ops, tan
from .kinematics import spin_ratio
from .params import Rover, Soil

#: A wheel position (the type of spec and Problem fields that name a wheel).
WheelPosition = Literal["front-left", "front-right", "rear-left", "rear-right"]
#: The four wheel positions, in this order wherever positions are listed.
WHEEL_POSITIONS: tuple[str, ...] = get_args(WheelPosition)

#: Depth of the frontal bulldozing resultant as a fraction of sinkage (linear passive pressure).
BULLDOZING_DEPTH_FRACTION = 2.0 / 3.0


def _check_position(position: str) -> None:
    if position not in WHEEL_POSITIONS:
        raise ValueError(f"wheel position = {position!r}: allowed {', '.join(WHEEL_POSITIONS)}")


def is_front(position: str) -> bool:
    """True for a front wheel."""
    _check_position(position)
    return position.startswith("front")


def side(position: str) -> str:
    """``"left"`` or ``"right"``: the rocker a wheel belongs to."""
    _check_position(position)
    return position.split("-")[1]


def rocker_partner(position: str) -> str:
    """The other wheel on the same rocker (front <-> rear)."""
    return ("rear-" if is_front(position) else "front-") + side(position)


def driving_positions(trenching: str) -> tuple[str, ...]:
    """The three wheels that drive straight while ``trenching`` digs."""
    _check_position(trenching)
    return tuple(p for p in WHEEL_POSITIONS if p != trenching)


def wheel_x(rover: Rover, position: str) -> float:
    """Forward axle position from the mid-wheelbase [m]."""
    return (0.5 if is_front(position) else -0.5) * rover.wheelbase


def wheel_y(rover: Rover, position: str) -> float:
    """Lateral wheel-plane position, positive to the right [m]."""
    return (0.5 if side(position) == "right" else -0.5) * rover.track


def static_loads(rover: Rover) -> dict[str, float]:
    """Static vertical wheel loads from weight and geometry [N] (lever rule, see module doc).

    They sum to the weight and put the centre of pressure under ``cg_x``.
    """
    w, half_l = rover.weight, 0.5 * rover.wheelbase
    front = 0.25 * w * (1.0 + rover.cg_x / half_l)
    rear = 0.25 * w * (1.0 - rover.cg_x / half_l)
    return {p: (front if is_front(p) else rear) for p in WHEEL_POSITIONS}


def terrain_loads(rover: Rover, contact_z: dict):
    """Vertical wheel loads [N] of the rover standing on uneven ground (multi-pass terrain).

    ``contact_z``: position -> height [m] of the surface each wheel rests on
    (numbers or casadi expressions). With a differential the body pitches by
    the mean of its two rockers' pitches, theta = mean atan2(z_front - z_rear, L),
    and rolls by phi = atan2(z_left - z_right, track) (sides' mean heights; phi > 0
    right side down). The weight W acts at the centre of gravity, taken at the
    pivot height ``h = pivot_height`` above the ground (the Rover has no CG height
    of its own), so its horizontal lever arms shift by -h tan(theta) forward and
    +h tan(phi) to the right:

        share_front = 1/2 + cg_x / L - (h / L) tan(theta),   share_rear = 1 - share_front
        share_right = 1/2 + (h / track) tan(phi),             share_left = 1 - share_right
        N_i = W share_(front|rear) share_(left|right)

    On level ground this is :func:`static_loads` (lever rule) and the loads
    always sum to W. Approximations: the slope's along-ground weight component is
    left to traction (the loads are W's vertical split); the attitude is that of
    the plane through the contact points, the rockers' own pitches differ from
    the body's by the differential only (no per-rocker lever change); small
    slopes (the shares are not clipped, a share < 0 means tipping).
    """
    half_l = 0.5 * rover.wheelbase
    h = rover.pivot_height
    pitch = 0.5 * sum(ca.atan2(contact_z["front-" + s] - contact_z["rear-" + s], rover.wheelbase)
                      for s in ("left", "right"))
    roll = ca.atan2(0.5 * (contact_z["front-left"] + contact_z["rear-left"])
                    - 0.5 * (contact_z["front-right"] + contact_z["rear-right"]), rover.track)
    front = 0.5 * (1.0 + rover.cg_x / half_l) - h / rover.wheelbase * ca.tan(pitch)
    right = 0.5 + h / rover.track * ca.tan(roll)
    w = rover.weight
    return {p: w * (front if is_front(p) else 1 - front) * (right if side(p) == "right" else 1 - right)
            for p in WHEEL_POSITIONS}


def force_along_travel(state: dict, slip_angle=0.0):
    """F_t = Fx cos(beta) - Fy sin(beta) - bulldozing cos(beta) [N], positive forward."""
    c, s = ca.cos(slip_angle), ca.sin(slip_angle)
    return state["Fx"] * c - state["Fy"] * s - state["bulldozing"] * c


def lateral_force(state: dict, slip_angle=0.0):
    """F_l = Fx sin(beta) + Fy cos(beta) - bulldozing sin(beta) [N], positive to the right of travel."""
    c, s = ca.cos(slip_angle), ca.sin(slip_angle)
    return state["Fx"] * s + state["Fy"] * c - state["bulldozing"] * s


def trenching_resistance(state: dict, slip_angle):
    """Resistance of the trenching wheel against travel, -F_t [N] (positive = holds the rover back)."""
    return -force_along_travel(state, slip_angle)


def net_traction(states: dict[str, dict], slip_angles: dict[str, object]):
    """Net traction in the direction of travel, sum of F_t over the wheels [N].

    Parameters
    ----------
    states : dict
        position -> wheel-state dict.
    slip_angles : dict
        position -> slip angle [rad]; missing positions drive straight (0).
    """
    return sum(force_along_travel(st, slip_angles.get(p, 0.0)) for p, st in states.items())


def lateral_balance(states: dict[str, dict], slip_angles: dict[str, object]):
    """Sum of lateral soil forces on the rover, positive to the right [N].

    Steady straight travel needs zero; with the driving wheels at zero slip
    angle the trenching wheel's lateral force is left for the driving wheels to
    resist by side shear (see :func:`lateral_capacity`).
    """
    return sum(lateral_force(st, slip_angles.get(p, 0.0)) for p, st in states.items())


def lateral_capacity(soil: Soil, wheel, state: dict):
    """Largest lateral shear force a wheel's contact patch can resist [N].

    Mohr-Coulomb limit of fully mobilised lateral shear (Janosi-Hanamoto with
    j -> inf): ``c A + Fz tan(phi)``, contact area ``A = r b (theta_1 - theta_2)``.
    Side-wall bulldozing would add to it, so this is conservative.
    """
    area = wheel.radius * wheel.width * (state["entry_angle"] - state["exit_angle"])
    return soil.cohesion * area + state["Fz"] * tan(soil.friction_angle)


def lateral_margin(soil: Soil, wheel, states: dict[str, dict], slip_angles: dict[str, object],
                   driving: tuple[str, ...], *, ops: Ops = EXACT):
    """Lateral capacity of the driving wheels minus |lateral balance| [N] (>= 0 to hold the line)."""
    cap = sum(lateral_capacity(soil, wheel, states[p]) for p in driving)
    return cap - ops.abs(lateral_balance(states, slip_angles), 1e-2)


def rocker_moment(rover: Rover, states: dict[str, dict], slip_angles: dict[str, object], rocker: str,
                  loads: dict[str, float] | None = None):
    """Nose-down moment about the pivot of the ``rocker`` ("left"/"right") [N m].

    M = sum over the rocker's two wheels of
          -(x_i - x_p) (Fz_i - N_i)               vertical soil force against the static load
          -(h_p - z_a) F_axle                     along-travel force at the axle, below the pivot
          +(h_p - z_b) bulldozing cos(beta)       bulldozing (backward) at z_b = -2/3 sinkage
          -torque cos(beta)                       soil couple about the axle (opposes the drive)
    where z_a = r - sinkage is the axle height and F_axle = Fx cos b - Fy sin b. A
    backward force below the pivot (trenching resistance) pitches the front down;
    a forward pull and a driving torque pitch it up. With ``Fz = N`` (load mode)
    the first term vanishes: the static loads already balance the weight.
    """
    if loads is None:
        loads = static_loads(rover)
    r, xp, hp = rover.wheel.radius, rover.pivot_x, rover.pivot_height
    m = 0.0
    for p, st in states.items():
        if side(p) != rocker:
            continue
        beta = slip_angles.get(p, 0.0)
        c, s = ca.cos(beta), ca.sin(beta)
        axle_height = r - st["sinkage"]
        f_axle = st["Fx"] * c - st["Fy"] * s
        bulldozing_height = -BULLDOZING_DEPTH_FRACTION * st["sinkage"]
        m = m - (wheel_x(rover, p) - xp) * (st["Fz"] - loads[p])
        m = m - (hp - axle_height) * f_axle
        m = m + (hp - bulldozing_height) * st["bulldozing"] * c
        m = m - st["torque"] * c
    return m


def rocker_load_transfer(rover: Rover, moment):
    """Load moved onto the rocker's front wheel (off its rear wheel) by a nose-down moment [N].

    With a free pivot the rocker settles when the wheel loads cancel the moment:
    ``dN_front = -dN_rear = M / wheelbase``. A trenching front wheel is pressed
    deeper by a nose-down moment, a trenching rear wheel is unloaded (Sec. IV).
    """
    return moment / rover.wheelbase


def free_pivot_loads(rover: Rover, states: dict[str, dict], slip_angles: dict[str, object]) -> dict:
    """Wheel loads with every rocker in moment equilibrium about its free pivot [N].

    Per rocker, ``N_front = N0_front + M / L`` and ``N_rear = N0_rear - M / L``
    (:func:`rocker_load_transfer`), N0 the :func:`static_loads` and M the
    :func:`rocker_moment` of the soil's horizontal forces and couples (its
    vertical term taken against the loads the wheels actually carry, ``Fz``, so
    it vanishes). The loads of each rocker still sum to its share ``W / 2`` of
    the weight (the pivot carries it), and ``rocker_moment(..., loads=static)``
    of wheels carrying these loads is zero: the free pivot settles. Seed paper
    Sec. IV: a rocker's wheel "is allowed to sink too deep by the free movement
    about the pivot".

    Implicit: M depends on the wheel states, which depend on the sinkages,
    which depend on these loads; the caller closes the loop (an equality per
    wheel in the NLP, a fixed-point iteration in the verifier). Positions
    missing from ``states`` are left out of the result.
    """
    n0 = static_loads(rover)
    loads = {}
    for rocker in ("left", "right"):
        own = {p: st for p, st in states.items() if side(p) == rocker}
        if not own:
            continue
        m = rocker_moment(rover, own, slip_angles, rocker, loads={p: st["Fz"] for p, st in own.items()})
        shift = rocker_load_transfer(rover, m)
        for p in own:
            loads[p] = n0[p] + (shift if is_front(p) else -shift)
    return loads


def wheel_power(state: dict, slip_ratio, wheel, speed, ops: Ops = EXACT):
    """Mechanical power the motor delivers, relu(torque * omega) [W] (no regeneration).

    ``omega = v rho / r`` [rad/s] with the spin ratio rho of :mod:`dynamics.kinematics`
    and the speed of travel ``v`` [m/s]. Dividing by ``v`` gives the energy per metre [J/m].
    """
    omega = speed * spin_ratio(slip_ratio, ops) / wheel.radius
    return ops.relu(state["torque"] * omega, 1e-3)


def rover_forces(soil: Soil, rover: Rover, trenching: str, states: dict[str, dict], slip_angle_t, *,
                 ops: Ops = EXACT, loads: dict | None = None) -> dict:
    """All rover-level quantities for one station (casadi expressions) [N, N m].

    Parameters
    ----------
    states : dict
        position -> wheel state for all four wheels (the trenching wheel at its
        (s_t, beta_t), the others driving straight).
    slip_angle_t : float or expr
        Slip angle of the trenching wheel [rad].
    loads : dict, optional
        position -> the load each wheel carries [N] (default the static loads;
        :func:`free_pivot_loads` for free pivots), against which the rocker
        moments' vertical terms are taken.

    Returns
    -------
    dict with ``net_traction``, ``trenching_resistance`` (of the trenching
    wheel), ``driving_pull`` (sum of F_t of the driving wheels), ``lateral_force``,
    ``lateral_capacity``, ``lateral_margin``, ``rocker_moment`` (nose-down, on
    the trenching wheel's rocker), ``rocker_moment_other`` and
    ``load_transfer_front`` (onto the trenching rocker's front wheel).
    """
    driving = driving_positions(trenching)
    betas = {trenching: slip_angle_t}
    m = rocker_moment(rover, states, betas, side(trenching), loads)
    other = "left" if side(trenching) == "right" else "right"
    return {
        "net_traction": net_traction(states, betas),
        "trenching_resistance": trenching_resistance(states[trenching], slip_angle_t),
        "driving_pull": sum(force_along_travel(states[p]) for p in driving),
        "lateral_force": lateral_balance(states, betas),
        "lateral_capacity": sum(lateral_capacity(soil, rover.wheel, states[p]) for p in driving),
        "lateral_margin": lateral_margin(soil, rover.wheel, states, betas, driving, ops=ops),
        "rocker_moment": m,
        "rocker_moment_other": rocker_moment(rover, states, betas, other, loads),
        "load_transfer_front": rocker_load_transfer(rover, m),
    }


__all__ = [
    "WHEEL_POSITIONS", "BULLDOZING_DEPTH_FRACTION", "is_front", "side", "rocker_partner",
    "driving_positions", "wheel_x", "wheel_y", "static_loads", "terrain_loads", "force_along_travel", "lateral_force",
    "trenching_resistance", "net_traction", "lateral_balance", "lateral_capacity", "lateral_margin",
    "rocker_moment", "rocker_load_transfer", "free_pivot_loads", "wheel_power", "rover_forces",
]
