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

Load models (``StageKey.load_model``): "static" -- every wheel carries its
static load (:func:`dynamics.rover.static_loads`), the front and rear driving
wheels have their own sinkage (``z_df``, ``z_dr``), the trenching wheel's rocker
partner shares one of them; "free-pivot" -- each rocker balances its moment
about its free pivot (:func:`dynamics.rover.free_pivot_loads`), so the partner
carries its own load and has its own sinkage ``z_p``, and ``z_df`` / ``z_dr``
are the other rocker's wheels. The loads then depend on the wheel states: the
NLP stage's load residuals ``Fz(z) - load(z)`` close the loop as equalities,
the evaluation stage by Newton steps on each rocker's load transfer (:func:`free_pivot_sinkages`).
"""

from __future__ import annotations

import dataclasses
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
    "res_p", "z_p", "h0_p", "torque_p",   # the trenching wheel's rocker partner (= its driving role if static)
    "load_t", "load_p", "load_df", "load_dr",  # loads the wheels carry: static or free-pivot [N]
    "rocker_moment_other",  # nose-down, the other rocker [N m]
)

#: Newton steps on each rocker's free-pivot load transfer in the evaluation stage (free_pivot_sinkages).
NEWTON_STEPS = 5
#: ``StageKey.sharpness`` of a smooth stage whose sharpness is an input (the NLP's: one build serves
#: every level of the sharpness continuation, planner.schedule).
PARAMETRIC = "parametric"
#: The sharpness of a PARAMETRIC stage's ops (an input of :func:`nlp_stage`).
_SHARPNESS = ca.SX.sym("sharpness")


@dataclass(frozen=True)
class StageKey:
    """Structure of the station model: everything that shapes the expressions."""

    soil: Soil
    rover: Rover
    trenching: str
    y: tuple[float, ...]
    model: str
    sharpness: float | str | None  # None = exact; PARAMETRIC = smooth, sharpness an input of nlp_stage
    slip_sinkage: bool
    load_model: str = "static"    # or "free-pivot" (planner.problem.Problem.load_model)
    trench_model: str = tr.DEFAULT_TRENCH_MODEL  # or "paper" (planner.problem.Problem.trench_model)
    #: Soil fields that are an input of :func:`nlp_stage` (``soil``, in this order, SI) instead of the
    #: constants of ``soil``: one build serves every soil differing only in them (the scenarios of a
    #: robust schedule, a replan's estimates). ``soil`` keeps the other fields; () = none.
    soil_inputs: tuple[str, ...] = ()

    @property
    def free_pivot(self) -> bool:
        return self.load_model == "free-pivot"

    @property
    def ops(self) -> Ops:
        if self.sharpness == PARAMETRIC:
            return Ops(_SHARPNESS)
        return Ops.exact() if self.sharpness is None else Ops.smooth(self.sharpness)

    @property
    def ny(self) -> int:
        return len(self.y)


def parametric_soil(soil: Soil, names: tuple[str, ...]) -> Soil:
    """The soil of a StageKey whose :attr:`StageKey.soil_inputs` are ``names``: those fields set to 0.

    They are symbols when the stage is built, so their values here only name the structure: every
    soil that differs only in them gives the same key (one build). Not a valid soil to evaluate.
    """
    return soil.with_symbols(**{n: 0.0 for n in names}) if names else soil


def soil_values(soil: Soil, names: tuple[str, ...]) -> list[float]:
    """The values of the soil fields ``names`` (SI): the ``soil`` input of a stage with those soil inputs."""
    return [float(getattr(soil, n)) for n in names]


def symbolic_soil(key: StageKey) -> tuple[StageKey, ca.SX | None]:
    """(key with the :attr:`StageKey.soil_inputs` fields of its soil symbols, the symbol vector), or (key, None).

    The returned key is for building expressions only (its soil is unvalidated and unhashable).
    """
    if not key.soil_inputs:
        return key, None
    sym = ca.SX.sym("soil", len(key.soil_inputs))
    soil = key.soil.with_symbols(**{f: sym[i] for i, f in enumerate(key.soil_inputs)})
    return dataclasses.replace(key, soil=soil), sym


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


def n_variables(key: StageKey) -> int:
    """Variables per station: s_t, beta_t, s_d, z_t, z_df, z_dr (+ z_p with free pivots)."""
    return 7 if key.free_pivot else 6


def roles(key: StageKey) -> dict[str, tuple[str, ...]]:
    """Wheel roles -> the positions sharing that role's sinkage variable.

    "t" the trenching wheel; "df" / "dr" the front / rear driving wheels; with
    free pivots "p" the trenching wheel's rocker partner, which carries its own
    load, and "df" / "dr" are the other rocker's wheels.
    """
    t = key.trenching
    out = {"t": (t,)}
    if key.free_pivot:
        out["p"] = (rv.rocker_partner(t),)
        rest = tuple(q for q in rv.WHEEL_POSITIONS if rv.side(q) != rv.side(t))
    else:
        rest = rv.driving_positions(t)
    out["df"] = tuple(q for q in rest if rv.is_front(q))
    out["dr"] = tuple(q for q in rest if not rv.is_front(q))
    return out


def _role_of(key: StageKey, position: str) -> str:
    return next(r for r, ps in roles(key).items() if position in ps)


def _slips(key: StageKey, role: str, s_t, beta_t, s_d):
    """(slip ratio, slip angle) a role runs at: the trenching wheel digs, the others drive straight."""
    return (s_t, beta_t) if role == "t" else (s_d, 0.0)


def _wheel_states(key: StageKey, h0: dict, s_t, beta_t, s_d, only=None):
    """Running wheel state and the load-carrying Fz per role (of the roles in ``only``, default all)."""
    soil, w, kw = key.soil, key.rover.wheel, dict(ops=key.ops, model=key.model)
    st, fz = {}, {}
    for role in only or roles(key):
        s, b = _slips(key, role, s_t, beta_t, s_d)
        st[role] = wh.wheel_state(soil, w, h0[role], s, b, slip_sinkage=key.slip_sinkage, **kw)
        fz[role] = (wh.wheel_state(soil, w, h0[role], wh.load_slip_ratio(s, key.slip_sinkage), b, **kw)["Fz"]
                    if key.slip_sinkage else st[role]["Fz"])
    return st, fz


def _by_position(key: StageKey, per_role: dict) -> dict:
    return {p: per_role[_role_of(key, p)] for p in rv.WHEEL_POSITIONS}


def _role_loads(key: StageKey, states_by_position: dict, beta_t) -> dict:
    """The load each role carries [N]: static, or free-pivot (an expression of the states)."""
    if not key.free_pivot:
        loads = rv.static_loads(key.rover)
    else:
        loads = rv.free_pivot_loads(key.rover, states_by_position, {key.trenching: beta_t})
    return {r: loads[ps[0]] for r, ps in roles(key).items()}


def _station(key: StageKey, s_t, beta_t, s_d, h0: dict):
    """Wheel states, loads, trench section and rover forces of one station (symbolic).

    ``h0``: role -> static sinkage [m] (the sinkage that carries the role's load).
    """
    ops, soil, rover = key.ops, key.soil, key.rover
    w = rover.wheel
    st, fz = _wheel_states(key, h0, s_t, beta_t, s_d)
    states = _by_position(key, st)
    loads = _role_loads(key, states, beta_t)
    forces = rv.rover_forces(soil, rover, key.trenching, states, beta_t, ops=ops,
                             loads=_by_position(key, loads) if key.free_pivot else None)
    section = tr.trench_section(soil, w, st["t"]["sinkage"], s_t, beta_t, ops=ops, trench_model=key.trench_model)
    z_grid = tr.profile_on_grid(section["y_vertices"], section["z_vertices"], ca.DM(key.y), ops=ops)
    power = sum(rv.wheel_power(states[p], s_t if p == key.trenching else s_d, w, 1.0, ops)
                for p in rv.WHEEL_POSITIONS)
    return {"st": st, "fz": fz, "h0": h0, "loads": loads, "forces": forces, "section": section,
            "z_grid": z_grid, "power": power}


def _outputs(key, target, wq, speed, parts):
    cost = profile_cost_function(key.ny)(parts["z_grid"], target, wq)
    st, fz, h0, loads, forces, section = (parts[k] for k in ("st", "fz", "h0", "loads", "forces", "section"))
    # without free pivots the partner shares the driving wheels' sinkage variable
    p = "p" if key.free_pivot else _role_of(key, rv.rocker_partner(key.trenching))
    return {
        "profile_cost": cost,
        "net_traction": forces["net_traction"],
        "lateral_margin": forces["lateral_margin"],
        "res_t": fz["t"] - loads["t"],
        "res_df": fz["df"] - loads["df"],
        "res_dr": fz["dr"] - loads["dr"],
        "z_t": st["t"]["sinkage"], "z_df": st["df"]["sinkage"], "z_dr": st["dr"]["sinkage"],
        "h0_t": h0["t"], "h0_df": h0["df"], "h0_dr": h0["dr"],
        "torque_t": st["t"]["torque"], "torque_df": st["df"]["torque"], "torque_dr": st["dr"]["torque"],
        # wheel_power was evaluated at unit speed: power scales linearly with v.
        "power": parts["power"] * speed,
        "rocker_moment": forces["rocker_moment"],
        "depth": section["depth"],
        "bottom_width": section["bottom_width"],
        "step_width": section["step_width"],
        "trenching_resistance": forces["trenching_resistance"],
        "driving_pull": forces["driving_pull"],
        "res_p": fz[p] - loads[p],
        "z_p": st[p]["sinkage"], "h0_p": h0[p], "torque_p": st[p]["torque"],
        "load_t": loads["t"], "load_p": loads[p], "load_df": loads["df"], "load_dr": loads["dr"],
        "rocker_moment_other": forces["rocker_moment_other"],
    }


@functools.lru_cache(maxsize=32)
def nlp_stage(key: StageKey) -> ca.Function:
    """Smooth stage for the NLP.

    Inputs: ``v`` = [s_t, beta_t, s_d, z_t, z_df, z_dr] (+ z_p with free pivots;
    sinkages [m], :func:`n_variables`), ``target`` [ny] (z, m), ``w`` [ny] (see
    :func:`grid_weights`), ``speed`` [m/s].
    Outputs: :data:`STAGE_OUTPUTS` stacked in one column ``out``; ``z`` [ny] the profile.
    A :data:`PARAMETRIC` key adds a fifth input, ``sharpness`` (> 0); a key with
    :attr:`StageKey.soil_inputs` one more, ``soil`` (their values, SI).
    """
    v = ca.SX.sym("v", n_variables(key))
    target, wq, speed = ca.SX.sym("target", key.ny), ca.SX.sym("w", key.ny), ca.SX.sym("speed")
    h0 = {"t": v[3], "df": v[4], "dr": v[5]}
    if key.free_pivot:
        h0["p"] = v[6]
    built, soil = symbolic_soil(key)
    parts = _station(built, v[0], v[1], v[2], h0)
    out = _outputs(built, target, wq, speed, parts)
    inputs, names = [v, target, wq, speed], ["v", "target", "w", "speed"]
    if key.sharpness == PARAMETRIC:
        inputs, names = inputs + [_SHARPNESS], names + ["sharpness"]
    if soil is not None:
        inputs, names = inputs + [soil], names + ["soil"]
    return ca.Function("nlp_stage", inputs, [ca.vertcat(*[out[k] for k in STAGE_OUTPUTS]), parts["z_grid"]],
                       names, ["out", "z"])


def _sinkages_from_loads(key: StageKey, loads: dict, s_t, beta_t, s_d, only=None) -> dict:
    """role -> the wheel model's static sinkage carrying that role's load (roles in ``only``, default all)."""
    out = {}
    for role in only or roles(key):
        s, b = _slips(key, role, s_t, beta_t, s_d)
        out[role] = wh.sinkage_from_load(key.soil, key.rover.wheel, loads[role],
                                         wh.load_slip_ratio(s, key.slip_sinkage), b,
                                         ops=key.ops, model=key.model)
    return out


def _rockers(key: StageKey) -> tuple[tuple[str, str], ...]:
    """(front role, rear role) of each rocker under free pivots."""
    t_front = rv.is_front(key.trenching)
    return (("t", "p") if t_front else ("p", "t")), ("df", "dr")


@functools.lru_cache(maxsize=32)
def rocker_balance_function(key: StageKey, front: str, rear: str) -> ca.Function:
    """(d, s_t, beta_t, s_d) -> (g, dg/dd): the free-pivot balance of one rocker [N, -].

    ``d`` [N] is the load moved from the rocker's rear wheel (role ``rear``) onto
    its front wheel (role ``front``); the wheels' sinkages follow from the
    loads N0 +- d (``sinkage_from_load``) and
    ``g = transfer(M(d)) - d`` with :func:`dynamics.rover.free_pivot_loads` is
    zero at the equilibrium.
    """
    d, s_t, beta_t, s_d = (ca.SX.sym(n) for n in ("d", "s_t", "beta_t", "s_d"))
    key, soil = symbolic_soil(key)
    pos = {r: roles(key)[r][0] for r in (front, rear)}
    n0 = rv.static_loads(key.rover)
    loads = {front: n0[pos[front]] + d, rear: n0[pos[rear]] - d}
    h0 = _sinkages_from_loads(key, loads, s_t, beta_t, s_d, only=(front, rear))
    st, _fz = _wheel_states(key, h0, s_t, beta_t, s_d, only=(front, rear))
    states = {pos[r]: st[r] for r in (front, rear)}
    g = rv.free_pivot_loads(key.rover, states, {key.trenching: beta_t})[pos[front]] - loads[front]
    return ca.Function("rocker_balance", [d, s_t, beta_t, s_d] + ([soil] if soil is not None else []),
                       [g, ca.jacobian(g, d)])


def free_pivot_sinkages(key: StageKey, s_t, beta_t, s_d, iterations: int = NEWTON_STEPS, soil=None) -> dict:
    """Static sinkages per role of the free-pivot equilibrium (unrolled Newton on each rocker's transfer).

    The two rockers balance separately: for each, the load d moved onto its
    front wheel solves ``d = M(d) / L`` (:func:`rocker_balance_function`: loads
    -> sinkages -> wheel states -> rocker moment), ``iterations`` Newton steps
    from the static loads (d = 0). d is kept where both wheels carry at least
    1 % of their static load: beyond, the wheel lifts off and the rocker tips,
    and the evaluation stage's residual |Fz - load| shows that no equilibrium exists.
    ``soil``: the values of the key's :attr:`StageKey.soil_inputs` (symbols), if it has any.
    """
    n0 = rv.static_loads(key.rover)
    loads = {}
    extra = [soil] if key.soil_inputs else []
    for front, rear in _rockers(key):
        f = rocker_balance_function(key, front, rear)
        nf, nr = n0[roles(key)[front][0]], n0[roles(key)[rear][0]]
        d = 0.0 * s_t
        for _ in range(iterations):
            g, dg = f(d, s_t, beta_t, s_d, *extra)
            d = key.ops.clip(d - g / dg, -0.99 * nf, 0.99 * nr, 1e-3)
        loads[front], loads[rear] = nf + d, nr - d
    built = key if soil is None else dataclasses.replace(
        key, soil=key.soil.with_symbols(**{n: soil[i] for i, n in enumerate(key.soil_inputs)}))
    return _sinkages_from_loads(built, loads, s_t, beta_t, s_d)


@functools.lru_cache(maxsize=32)
def eval_stage(key: StageKey, fixed: bool) -> ca.Function:
    """Stage with sinkages from the loads (exact or smooth).

    Inputs: ``uz`` = [s_t, beta_t, s_d, z_fixed] (the schedule u of one station, then z_fixed [m], used only when
    ``fixed``: the trenching wheel held at that sinkage), ``target``, ``w``, ``speed``.
    A key with :attr:`StageKey.soil_inputs` takes their values as a fifth input, ``soil``.
    Outputs: ``out`` (:data:`STAGE_OUTPUTS`), ``z`` [ny], the achieved profile, and
    ``extra`` (:data:`EVAL_EXTRA`). Static loads: the rocker moment's load
    transfer onto the trenching wheel if the pivot were free (front wheel: +M/L,
    rear: -M/L, :func:`dynamics.rover.rocker_load_transfer`) and the sinkage that
    load gives -- the paper's front-versus-rear entrapment argument in numbers.
    Free pivots (:func:`free_pivot_sinkages`): the loads are the equilibrium's,
    so ``extra`` is the trenching wheel's actual load shift and sinkage.
    """
    uz = ca.SX.sym("uz", 4)
    target, wq, speed = ca.SX.sym("target", key.ny), ca.SX.sym("w", key.ny), ca.SX.sym("speed")
    cached, (key, soil) = key, symbolic_soil(key)
    if key.free_pivot:
        h0 = free_pivot_sinkages(cached, uz[0], uz[1], uz[2], soil=soil)
    else:
        loads = _role_loads(key, None, uz[1])
        h0 = _sinkages_from_loads(key, loads, uz[0], uz[1], uz[2], only=("df", "dr") if fixed else None)
        if fixed:
            h0["t"] = uz[3]
    parts = _station(key, uz[0], uz[1], uz[2], h0)
    out = _outputs(key, target, wq, speed, parts)
    load_t = rv.static_loads(key.rover)[key.trenching]
    if key.free_pivot:
        shift, z_free = out["load_t"] - load_t, out["z_t"]
    else:
        forces = parts["forces"]
        shift = (1.0 if rv.is_front(key.trenching) else -1.0) * forces["load_transfer_front"]
        # a wheel cannot carry less than nothing: floor the shifted load at 1 % of the static load
        shifted = key.ops.max(load_t + shift, 0.01 * load_t, 1e-3)
        z_free = wh.sinkage_from_load(key.soil, key.rover.wheel, shifted,
                                      wh.load_slip_ratio(uz[0], key.slip_sinkage), uz[1],
                                      ops=key.ops, model=key.model)
    inputs, names = ([uz, target, wq, speed, soil], ["uz", "target", "w", "speed", "soil"]) if soil is not None else \
        ([uz, target, wq, speed], ["uz", "target", "w", "speed"])
    return ca.Function("eval_stage", inputs,
                       [ca.vertcat(*[out[k] for k in STAGE_OUTPUTS]), parts["z_grid"], ca.vertcat(shift, z_free)],
                       names, ["out", "z", "extra"])


def unpack(out: np.ndarray, names: tuple[str, ...] = STAGE_OUTPUTS) -> dict[str, np.ndarray]:
    """Rows of a (mapped) ``out`` matrix by output name."""
    out = np.asarray(out)
    if out.ndim == 1:
        out = out[:, None]
    return {k: out[i] for i, k in enumerate(names)}


__all__ = ["PROFILE_SCALE", "STAGE_OUTPUTS", "EVAL_EXTRA", "NEWTON_STEPS", "StageKey", "n_variables",
           "roles", "free_pivot_sinkages", "rocker_balance_function", "grid_weights", "profile_cost_function", "profile_cost_matrix_function",
           "nlp_stage", "eval_stage", "unpack", "PARAMETRIC", "symbolic_soil", "parametric_soil", "soil_values"]
