"""Station-local physics of the schedule problem as casadi Functions (built once, cached).

One station = the trenching wheel at (s_t, beta_t) plus three wheels driving
straight at s_d, the trench cross-section the trenching wheel leaves, and the
rover-level forces of :mod:`dynamics.rover`. The schedule NLP, the exact
verifier, the multi-start and the brute-force baseline all evaluate these
Functions (mapped over stations or grids), so the physics exists once.

Two flavours:

* :func:`nlp_stage` (smooth ops): sinkages are INPUTS and the load equalities
  ``Fz(sinkage) - load`` are outputs, for the NLP's equality constraints.
* :func:`eval_stage` (exact or smooth ops): sinkages follow from the loads
  through the wheel model's ``sinkage_from_load`` (in "fixed" sinkage mode the
  trenching wheel's sinkage is an input), for verification and grid searches.

Driving wheels carry the static loads of :func:`dynamics.rover.static_loads`;
the front and rear driving wheels have their own sinkage (``z_df``, ``z_dr``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dynamics import rover as rv
from dynamics import trench as tr
from dynamics import wheel as wh
from dynamics.branching import Ops
from dynamics.params import Rover, Soil

#: Scale of the profile mismatch: the profile cost is a mean square in mm^2.
PROFILE_SCALE = 1e-3

#: Outputs of both stage flavours, in order (each a scalar unless noted).
STAGE_OUTPUTS = (
    "profile_cost",      # weighted mean square of achieved - target [mm^2]
    "net_traction",      # [N]
    "lateral_margin",    # [N]
    "res_t", "res_df", "res_dr",   # Fz - load of trenching / front / rear driving wheel [N]
    "z_t", "z_df", "z_dr",         # sinkages the wheels run at [m]
    "h0_t", "h0_df", "h0_dr",      # static sinkages (the NLP's variables; = z without slip-sinkage) [m]
    "torque_t", "torque_df", "torque_dr",  # [N m]
    "power",             # motor power of the four wheels, no regeneration [W]
    "rocker_moment",     # nose-down, trenching wheel's rocker [N m]
    "depth",             # trench depth, positive down [m]
    "bottom_width", "step_width",  # trench features [m] (shape classification)
    "trenching_resistance", "driving_pull",  # [N]
)


@dataclass(frozen=True)
class StageKey:
    """Structure of the station model: everything that shapes the expressions."""

    soil: Soil
    rover: Rover
    trenching: str
    y: tuple[float, ...]
    model: str
    sharpness: float | None       # None = exact
    slip_sinkage: bool

    @property
    def ops(self) -> Ops:
        return Ops.exact() if self.sharpness is None else Ops.smooth(self.sharpness)

    @property
    def ny(self) -> int:
        return len(self.y)


def grid_weights(y, weight) -> np.ndarray:
    """Trapezoid quadrature weights on the lateral grid times the target weight, normalised to sum 1.

    The profile term is then a weighted mean over y of the squared mismatch;
    all-zero weights give zeros (no profile term).
    """
    y = np.asarray(y, dtype=float)
    dy = np.zeros_like(y)
    dy[1:] += 0.5 * np.diff(y)
    dy[:-1] += 0.5 * np.diff(y)
    w = dy * np.asarray(weight, dtype=float)
    total = w.sum()
    return w / total if total > 0 else w


#: Extra outputs of the evaluation stage (the free-pivot consequence of the rocker moment).
EVAL_EXTRA = (
    "load_shift_t",      # load a free rocker pivot moves onto the trenching wheel, +-M / L [N]
    "z_free_t",          # the trenching wheel's sinkage under that load [m]
)


@functools.lru_cache(maxsize=16)
def profile_cost_function(ny: int) -> ca.Function:
    """(z_achieved[ny], z_target[ny], w[ny]) -> sum w (dz / 1 mm)^2 [mm^2]."""
    za, zt, w = (ca.SX.sym(n, ny) for n in ("z", "target", "w"))
    d = (za - zt) / PROFILE_SCALE
    return ca.Function("profile_cost", [za, zt, w], [ca.dot(w, d * d)], ["z", "target", "w"], ["cost"])


@functools.lru_cache(maxsize=16)
def profile_cost_matrix_function(ny: int, n_profiles: int, n_targets: int) -> ca.Function:
    """(Z[ny x G], T[ny x n], w[ny]) -> C[n x G], C[k, j] = sum w (Z_j - T_k)^2 / (1 mm)^2 [mm^2].

    The same quantity as :func:`profile_cost_function` for every (target, profile)
    pair, expanded as w.Z^2 + w.T^2 - 2 T^T diag(w) Z so it is three matrix products
    (MX: dense products, not an n x G symbolic graph).
    """
    Z, T, w = ca.MX.sym("Z", ny, n_profiles), ca.MX.sym("T", ny, n_targets), ca.MX.sym("w", ny)
    zz = ca.mtimes(w.T, Z * Z)                                          # 1 x G
    tt = ca.mtimes(w.T, T * T)                                          # 1 x n
    cross = ca.mtimes(T.T, Z * ca.repmat(w, 1, n_profiles))             # n x G
    c = (ca.repmat(zz, n_targets, 1) + ca.repmat(tt.T, 1, n_profiles) - 2 * cross) / PROFILE_SCALE**2
    return ca.Function("profile_cost_matrix", [Z, T, w], [ca.fmax(c, 0)], ["z", "target", "w"], ["cost"])


def _station(key: StageKey, s_t, beta_t, s_d, z_t, z_df, z_dr, loads_given: bool):
    """Wheel states, trench section and rover forces of one station (symbolic)."""
    ops, soil, rover = key.ops, key.soil, key.rover
    w = rover.wheel
    loads = rv.static_loads(rover)
    front_load = loads["front-left"]
    rear_load = loads["rear-left"]
    kw = dict(ops=ops, model=key.model)
    # With slip-sinkage (dissertation eq. 3.29) the sinkage that carries the load is the
    # static one, h0 at s = 0, and the wheel runs at h0 + c4 s (dynamics.wheel.wheel_state_from_load).
    s_load_t, s_load_d = (0.0 * s_t, 0.0 * s_d) if key.slip_sinkage else (s_t, s_d)
    if loads_given:
        z_df = wh.sinkage_from_load(key.soil, w, front_load, s_load_d, 0.0, **kw)
        z_dr = wh.sinkage_from_load(key.soil, w, rear_load, s_load_d, 0.0, **kw)
    st_t = wh.wheel_state(soil, w, z_t, s_t, beta_t, slip_sinkage=key.slip_sinkage, **kw)
    st_df = wh.wheel_state(soil, w, z_df, s_d, 0.0, slip_sinkage=key.slip_sinkage, **kw)
    st_dr = wh.wheel_state(soil, w, z_dr, s_d, 0.0, slip_sinkage=key.slip_sinkage, **kw)
    if key.slip_sinkage:
        fz = (wh.wheel_state(soil, w, z_t, s_load_t, beta_t, **kw)["Fz"],
              wh.wheel_state(soil, w, z_df, s_load_d, 0.0, **kw)["Fz"],
              wh.wheel_state(soil, w, z_dr, s_load_d, 0.0, **kw)["Fz"])
    else:
        fz = (st_t["Fz"], st_df["Fz"], st_dr["Fz"])
    h0 = (z_t, z_df, z_dr)
    states = {}
    for p in rv.WHEEL_POSITIONS:
        if p == key.trenching:
            states[p] = st_t
        else:
            states[p] = st_df if rv.is_front(p) else st_dr
    forces = rv.rover_forces(soil, rover, key.trenching, states, beta_t, ops=ops)
    section = tr.trench_section(soil, w, st_t["sinkage"], s_t, beta_t, ops=ops)
    z_grid = tr.profile_on_grid(section["y_vertices"], section["z_vertices"], ca.DM(key.y), ops=ops)
    power = sum(rv.wheel_power(states[p], s_t if p == key.trenching else s_d, w, 1.0, ops)
                for p in rv.WHEEL_POSITIONS)
    return st_t, st_df, st_dr, states, forces, section, z_grid, power, loads, fz, h0


def _outputs(key, target, wq, speed, st_t, st_df, st_dr, forces, section, z_grid, power, loads, fz, h0):
    cost = profile_cost_function(key.ny)(z_grid, target, wq)
    return {
        "profile_cost": cost,
        "net_traction": forces["net_traction"],
        "lateral_margin": forces["lateral_margin"],
        "res_t": fz[0] - loads[key.trenching],
        "res_df": fz[1] - loads["front-left"],
        "res_dr": fz[2] - loads["rear-left"],
        "z_t": st_t["sinkage"], "z_df": st_df["sinkage"], "z_dr": st_dr["sinkage"],
        "h0_t": h0[0], "h0_df": h0[1], "h0_dr": h0[2],
        "torque_t": st_t["torque"], "torque_df": st_df["torque"], "torque_dr": st_dr["torque"],
        # wheel_power was evaluated at unit speed: power scales linearly with v.
        "power": power * speed,
        "rocker_moment": forces["rocker_moment"],
        "depth": section["depth"],
        "bottom_width": section["bottom_width"],
        "step_width": section["step_width"],
        "trenching_resistance": forces["trenching_resistance"],
        "driving_pull": forces["driving_pull"],
    }


@functools.lru_cache(maxsize=32)
def nlp_stage(key: StageKey) -> ca.Function:
    """Smooth stage for the NLP.

    Inputs: ``v`` = [s_t, beta_t, s_d, z_t, z_df, z_dr] (sinkages [m]),
    ``target`` [ny] (z, m), ``w`` [ny] (see :func:`grid_weights`), ``speed`` [m/s].
    Outputs: :data:`STAGE_OUTPUTS` stacked in one column ``out``; ``z`` [ny] the profile.
    """
    v = ca.SX.sym("v", 6)
    target, wq, speed = ca.SX.sym("target", key.ny), ca.SX.sym("w", key.ny), ca.SX.sym("speed")
    parts = _station(key, v[0], v[1], v[2], v[3], v[4], v[5], loads_given=False)
    out = _outputs(key, target, wq, speed, *parts[:3], *parts[4:])
    z_grid = parts[6]
    return ca.Function("nlp_stage", [v, target, wq, speed], [ca.vertcat(*[out[k] for k in STAGE_OUTPUTS]), z_grid],
                       ["v", "target", "w", "speed"], ["out", "z"])


@functools.lru_cache(maxsize=32)
def eval_stage(key: StageKey, fixed: bool) -> ca.Function:
    """Stage with sinkages from the loads (exact or smooth).

    Inputs: ``u`` = [s_t, beta_t, s_d, z_fixed] (z_fixed [m] is used only when
    ``fixed``: the trenching wheel held at that sinkage), ``target``, ``w``, ``speed``.
    Outputs: ``out`` (:data:`STAGE_OUTPUTS`), ``z`` [ny], the achieved profile, and
    ``extra`` (:data:`EVAL_EXTRA`): the rocker moment's load transfer onto the
    trenching wheel if the pivot were free (front wheel: +M/L, rear: -M/L,
    :func:`dynamics.rover.rocker_load_transfer`) and the sinkage that load gives
    -- the paper's front-versus-rear entrapment argument in numbers.
    """
    u = ca.SX.sym("u", 4)
    target, wq, speed = ca.SX.sym("target", key.ny), ca.SX.sym("w", key.ny), ca.SX.sym("speed")
    load_t = rv.static_loads(key.rover)[key.trenching]
    s_load = 0.0 * u[0] if key.slip_sinkage else u[0]
    z_t = u[3] if fixed else wh.sinkage_from_load(key.soil, key.rover.wheel, load_t, s_load, u[1],
                                                   ops=key.ops, model=key.model)
    parts = _station(key, u[0], u[1], u[2], z_t, None, None, loads_given=True)
    out = _outputs(key, target, wq, speed, *parts[:3], *parts[4:])
    z_grid = parts[6]
    forces = parts[4]
    shift = (1.0 if rv.is_front(key.trenching) else -1.0) * forces["load_transfer_front"]
    # a wheel cannot carry less than nothing: floor the shifted load at 1 % of the static load
    shifted = key.ops.max(load_t + shift, 0.01 * load_t, 1e-3)
    z_free = wh.sinkage_from_load(key.soil, key.rover.wheel, shifted, s_load, u[1], ops=key.ops, model=key.model)
    return ca.Function("eval_stage", [u, target, wq, speed],
                       [ca.vertcat(*[out[k] for k in STAGE_OUTPUTS]), z_grid, ca.vertcat(shift, z_free)],
                       ["u", "target", "w", "speed"], ["out", "z", "extra"])


def unpack(out: np.ndarray, names: tuple[str, ...] = STAGE_OUTPUTS) -> dict[str, np.ndarray]:
    """Rows of a (mapped) ``out`` matrix by output name."""
    out = np.asarray(out)
    if out.ndim == 1:
        out = out[:, None]
    return {k: out[i] for i, k in enumerate(names)}


__all__ = ["PROFILE_SCALE", "STAGE_OUTPUTS", "EVAL_EXTRA", "StageKey", "grid_weights", "profile_cost_function", "profile_cost_matrix_function",
           "nlp_stage", "eval_stage", "unpack"]
