"""Schedule NLP: (s_t, beta_t, s_d) per station that digs the target trench without losing traction.

Formulation (CasADi ``nlpsol`` + IPOPT with MUMPS)
-------------------------------------------------
Decision variables per station k: the trenching wheel's slip ratio s_t and
slip angle beta_t [rad], the driving wheels' slip ratio s_d, and the sinkages
z_t, z_df, z_dr [m] of the trenching, front-driving and rear-driving wheels
(scaled by 1 cm). Sinkage mode "load": equalities Fz(z) = static load for all
three (exact and smooth); mode "fixed": z_t is held at ``fixed_sinkage`` by
its bounds (the testbed) and only the driving wheels' equalities remain.
Free pivots (``problem.load_model == "free-pivot"``): a seventh variable z_p,
the sinkage of the trenching wheel's rocker partner (z_df / z_dr are then the
other rocker's wheels), and the four equalities Fz(z) = free-pivot load, the
loads N0 +- M(z) / L of each rocker's moment balance (implicit in z), plus
the partner's torque limit.

Objective (documented units, all terms dimensionless after weighting)::

    J = w_profile  * mean_k sum_j w_j ((z_k(y_j) - z*_k(y_j)) / 1 mm)^2          [mm^2]
      + w_smooth   * sum_intervals dt ((ds_t/dt)^2 + (dbeta_t/dt)^2 + (ds_d/dt)^2) / T   [1/s^2]
      + w_energy   * sum_k dx_k P_k / v                                            [J]

with w_j the trapezoid weights of the lateral grid times the target's weight,
normalised to sum 1 (a weighted mean square), T the duration of the run, and
P_k = sum over the four wheels of relu(torque * omega) the motor power without
regeneration; P / v is the wheel energy per metre of trench [J/m].

Constraints per station: net traction >= margin (+ back-off) and lateral
margin >= 0 (when ``enforce_traction``), |torque| <= max_torque for each
wheel, sinkages <= max_sinkage (variable bounds), slip bounds (variable
bounds), and between stations |delta| <= rate limit x dt.

Structure and parameters: the NLP is built once per structure (number of
stations, lateral grid, trenching wheel, sinkage mode, load model, soil, rover, wheel
model, sharpness; :class:`StructureKey`) and cached; the targets, grid
weights, objective weights, station times and spacings and speed are nlpsol
parameters, the bounds (slip limits, margins, fixed sinkage) are passed at
solve time. One SX Function per station (wheel + trench + rover,
:mod:`planner.stage`) gives the station's value, Jacobian, gradient and
Lagrangian Hessian; they are mapped over the stations and handed to IPOPT as
``grad_f`` / ``jac_g`` / ``hess_lag`` (block-diagonal plus the quadratic
smoothness and linear rate terms), so the derivatives cost n x one station.

Starts: a coarse (s, beta, s_d) grid evaluated on the EXACT models scores
every station; a few anchor stations (one per distinct target, at most
``MAX_ANCHORS``) are solved alone as one-station NLPs from their best grid
points (the multi-start against poor local minima); every station starts from
the best anchor solution or the interpolation between anchors, and the full
NLP starts there in IPOPT's warm-start mode. The coarse-grid schedules are
tried only if that fails. ``warm_start`` (a :class:`WarmStart` of the same
structure) replaces all of this by one warm-started run.

Robustness: an exact-model back-off -- when the exact verification finds a
station short of traction (or over a torque / sinkage limit) by delta, that
station's NLP bound is tightened by delta + 2 tol and the NLP re-solved from
its own solution (at most ``BACKOFF_ROUNDS`` times). Infeasibility is
certified on a fine exact grid (:func:`station_limits`): the message names the
violated group and by how much.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import sys
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dynamics.params import DEG
from dynamics.rover import rocker_partner, static_loads
from dynamics.trench import classify_shape
from planner.problem import Problem, Target
from planner.result import Profiles, Result, SolverStats, Station, Verification, WarmStart
from planner.stage import STAGE_OUTPUTS, StageKey, eval_stage, grid_weights, n_variables, nlp_stage, unpack
from planner.verify import VerificationReport, nlp_target, stage_key, station_weights, verify

#: Sinkage variables are scaled by this [m].
Z_SCALE = 0.01
#: Exact-model back-off rounds after the first solve.
BACKOFF_ROUNDS = 3
#: Largest number of anchor stations solved alone to start the full NLP.
MAX_ANCHORS = 5
#: Iteration limit of the one-station anchor NLPs (they converge in ~10-30 when feasible).
STATION_MAX_ITER = 150
#: (s_t, beta_t, s_d) points of the exact grid that certifies station-local infeasibility.
DIAGNOSIS_GRID = (21, 19, 11)
#: Smallest sinkage a variable may take [m].
MIN_SINKAGE = 1e-4

#: IPOPT options applied on top of the defaults (for experiments and the benchmark).
IPOPT_OPTIONS: dict = {}

_OUT = {k: i for i, k in enumerate(STAGE_OUTPUTS)}
_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class StructureKey:
    """Everything that shapes the NLP's expressions (the cache key)."""

    stage: StageKey
    n: int
    sinkage_mode: str

    @property
    def tag(self) -> str:
        # repr is deterministic (unlike hash() of str), so a saved warm start matches in a new process
        digest = hashlib.sha1(repr(self).encode()).hexdigest()[:12]
        return f"{self.stage.trenching}/{self.n}/{self.sinkage_mode}/{digest}"


def structure_key(problem: Problem) -> StructureKey:
    return StructureKey(stage_key(problem, exact=False, weighted_only=True), problem.n_stations,
                        problem.sinkage_mode)


# -- constraint rows ---------------------------------------------------------
def _g_rows(key: StructureKey) -> list[str]:
    """Names of the per-station constraint rows (order of the g vector within a station)."""
    rows = ["traction", "lateral", "torque_t", "torque_df", "torque_dr", "res_df", "res_dr"]
    if key.sinkage_mode == "load":
        rows.append("res_t")
    if key.stage.free_pivot:
        rows += ["torque_p", "res_p"]
    return rows


class _NLP:
    """The built NLP of one structure: symbolic layout plus IPOPT instances (cold and warm)."""

    def __init__(self, key: StructureKey, options: tuple):
        self.key = key
        n, ny = key.n, key.stage.ny
        self.rows = _g_rows(key)
        R = len(self.rows)
        nv = self.nv = n_variables(key.stage)
        X = ca.MX.sym("X", nv, n)
        x = ca.vec(X)
        npar = ny * n + ny + max(n - 1, 1) + n + 1 + 3
        p = ca.MX.sym("p", npar)
        target, wq, dt, dxw, speed, weights = _split_params(p, n, ny)
        # per-station objective coefficients: profile mean over stations, energy dx / v
        coef = ca.vertcat(ca.repmat(weights[0] / n, 1, n), weights[2] * dxw.T / speed)
        d = _stage_derivatives(key.stage, tuple(self.rows))
        smooth = _smoothness(X, dt, n) * weights[1]
        fk, g_st = d["value"].map(n)(X, target, wq, speed, coef)
        f = ca.sum2(fk) + smooth
        rate = ca.vec(X[:3, 1:] - X[:3, :-1]) if n > 1 else ca.MX(0, 1)
        g = ca.vertcat(ca.vec(g_st), rate)
        fk_d, grad_k = d["grad"].map(n)(X, target, wq, speed, coef)
        g_st_d, jac_k = d["jac"].map(n)(X, target, wq, speed)
        f_d = ca.sum2(fk_d) + smooth
        g_d = ca.vertcat(ca.vec(g_st_d), rate)
        # Derivatives assembled from mapped per-station derivatives: the stations are
        # coupled only through the (quadratic) smoothness and the (linear) rate rows.
        grad_f = ca.vec(grad_k) + ca.gradient(smooth, x)
        jac = ca.vertcat(ca.MX(_block_diag(R, nv, n), ca.vec(jac_k)), ca.jacobian(rate, x))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        hess_k = d["hess"].map(n)(X, target, wq, speed, lam_f * coef, ca.reshape(lam_g[:R * n], R, n))
        hess = ca.MX(_block_diag(nv, nv, n), ca.vec(hess_k)) + lam_f * ca.hessian(smooth, x)[0]
        fns = {
            "grad_f": ca.Function("grad_f", [x, p], [f_d, grad_f], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [x, p], [g_d, jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [x, p, lam_f, lam_g], [ca.triu(hess)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        }
        nlp = {"x": x, "p": p, "f": f, "g": g}
        opts = dict(options)
        base = {"expand": False, "print_time": False, "record_time": True,
                "ipopt.print_level": opts.pop("print_level", 0), "ipopt.sb": "yes",
                "ipopt.linear_solver": "mumps", "ipopt.max_iter": opts.pop("max_iter", 500),
                "ipopt.tol": opts.pop("tol", 1e-6), "ipopt.acceptable_tol": 1e-4,
                "ipopt.acceptable_iter": 10, "ipopt.mu_strategy": "adaptive"}
        base.update(fns)
        base.update(IPOPT_OPTIONS)
        self.cold = ca.nlpsol("schedule", "ipopt", nlp, base)
        warm = dict(base)
        warm.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
                     "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-4})
        self.warm = ca.nlpsol("schedule_warm", "ipopt", nlp, warm)

    # -- numbers of one problem ---------------------------------------------
    def params(self, problem: Problem) -> np.ndarray:
        n = problem.n_stations
        tz, wq = nlp_target(problem)
        dt = np.diff(problem.t) if n > 1 else np.ones(1)
        w = problem.weights
        return np.concatenate([tz.ravel(order="F"), wq, dt,
                               station_weights(problem), [problem.speed],
                               [w.profile, w.smoothness, w.energy]])

    def bounds(self, problem: Problem, backoff: dict[str, np.ndarray]):
        c, n, r = problem.constraints, problem.n_stations, problem.rover.wheel.radius
        zmax = min(c.max_sinkage, 1.8 * r)
        lbx = np.zeros((self.nv, n))
        ubx = np.zeros((self.nv, n))
        lbx[0], ubx[0] = c.slip_ratio_t.lo, c.slip_ratio_t.hi
        lbx[1], ubx[1] = c.slip_angle_t.lo, c.slip_angle_t.hi
        lbx[2], ubx[2] = c.slip_ratio_d.lo, c.slip_ratio_d.hi
        zub = np.maximum(zmax - backoff.get("sinkage", 0.0), MIN_SINKAGE) / Z_SCALE
        lbx[3:], ubx[3:] = MIN_SINKAGE / Z_SCALE, zub
        if problem.sinkage_mode == "fixed":
            lbx[3] = ubx[3] = problem.fixed_sinkage / Z_SCALE
        lo, hi = {}, {}
        tmax = c.max_torque - backoff.get("torque", 0.0)
        on = c.enforce_traction
        lo["traction"] = (c.traction_margin + backoff.get("traction", 0.0)) if on else -np.inf
        lo["lateral"] = backoff.get("lateral", 0.0) if on else -np.inf
        hi["traction"] = hi["lateral"] = np.inf
        for t in ("torque_t", "torque_df", "torque_dr", "torque_p"):
            lo[t], hi[t] = -tmax, tmax
        for e in ("res_df", "res_dr", "res_t", "res_p"):
            lo[e] = hi[e] = 0.0
        lbg = np.vstack([np.broadcast_to(lo[k], n) for k in self.rows]).ravel(order="F")
        ubg = np.vstack([np.broadcast_to(hi[k], n) for k in self.rows]).ravel(order="F")
        if n > 1:
            dt = np.diff(problem.t)
            rate = np.array([c.rate_slip_ratio_t, c.rate_slip_angle_t, c.rate_slip_ratio_d])[:, None] * dt
            lbg = np.concatenate([lbg, (-rate).ravel(order="F")])
            ubg = np.concatenate([ubg, rate.ravel(order="F")])
        return lbx.ravel(order="F"), ubx.ravel(order="F"), lbg, ubg


def _terms(o: dict, V, dt, dxw, speed, n: int):
    """Objective terms (profile [mm^2], smoothness [1/s^2], energy [J]) of mapped stage outputs ``o``."""
    profile = ca.sum2(o["profile_cost"]) / n
    energy = ca.dot(dxw, o["power"].T) / speed
    smooth = 0
    if n > 1:
        d = V[:3, 1:] - V[:3, :-1]                                      # 3 x (n-1)
        rate2 = ca.sum1(d * d) / (dt.T * dt.T)
        smooth = ca.dot(rate2.T, dt) / ca.sum1(dt)
    return profile, smooth, energy


@functools.lru_cache(maxsize=16)
def objective_terms_function(stage: StageKey, n: int) -> ca.Function:
    """(V [n_variables x n physical], target, w, dt, dxw, speed) -> (profile, smoothness, energy), any ops of ``stage``."""
    ny = stage.ny
    V = ca.SX.sym("V", n_variables(stage), n)
    target, wq = ca.SX.sym("target", ny, n), ca.SX.sym("w", ny)
    dt, dxw, speed = ca.SX.sym("dt", max(n - 1, 1)), ca.SX.sym("dxw", n), ca.SX.sym("speed")
    out, _z = nlp_stage(stage).map(n)(V, target, wq, speed)
    o = {k: out[i, :] for k, i in _OUT.items()}
    return ca.Function("objective_terms", [V, target, wq, dt, dxw, speed], list(_terms(o, V, dt, dxw, speed, n)))


def schedule_objective(problem: Problem, s_t, beta_t, s_d, *, exact: bool = False) -> dict:
    """Objective of a schedule with every sinkage from its load (smooth NLP model or exact).

    Returns ``{"objective", "profile", "smoothness", "energy"}`` (see module doc); the
    same expressions as the NLP's objective, so a grid search and the NLP compare fairly.
    """
    from planner.verify import evaluate

    ev = evaluate(problem, s_t, beta_t, s_d, exact=exact)
    n = problem.n_stations
    z_t = np.full(n, problem.fixed_sinkage) if problem.sinkage_mode == "fixed" else ev["h0_t"]
    key = stage_key(problem, exact=exact, weighted_only=True)
    V = np.vstack([s_t, beta_t, s_d, z_t, ev["h0_df"], ev["h0_dr"]] + ([ev["h0_p"]] if key.free_pivot else []))
    f = objective_terms_function(key, n)
    dt = np.diff(problem.t) if n > 1 else np.ones(1)
    tz, wq = nlp_target(problem)
    terms = [float(v) for v in f(V, tz, wq, dt, station_weights(problem), problem.speed)]
    w = problem.weights
    total = w.profile * terms[0] + w.smoothness * terms[1] + w.energy * terms[2]
    return {"objective": total, "profile": terms[0], "smoothness": terms[1], "energy": terms[2]}


def _split_params(p, n: int, ny: int):
    """(target ny x n, w ny, dt, dxw n, speed, weights 3) from the parameter vector (layout of _NLP.params)."""
    i = 0
    out = []
    for size in (ny * n, ny, max(n - 1, 1), n, 1, 3):
        out.append(p[i:i + size])
        i += size
    out[0] = ca.reshape(out[0], ny, n)
    return out


def _smoothness(X, dt, n: int):
    """Time-mean squared rate of (s_t, beta_t, s_d) [1/s^2] (X rows 0-2 are unscaled)."""
    if n == 1:
        return ca.MX(0)
    d = X[:3, 1:] - X[:3, :-1]
    rate2 = ca.sum1(d * d) / (dt.T * dt.T)
    return ca.dot(rate2.T, dt) / ca.sum1(dt)


def _block_diag(rows: int, cols: int, n: int) -> ca.Sparsity:
    """Sparsity of n dense rows x cols blocks on the diagonal; its nonzeros are vec([B_0 ... B_n-1])."""
    return ca.diagcat(*[ca.Sparsity.dense(rows, cols)] * n)


@functools.lru_cache(maxsize=16)
def _stage_derivatives(stage: StageKey, rows: tuple[str, ...]) -> dict[str, ca.Function]:
    """Per-station SX Functions of the scaled variables x (6, or 7 with free pivots): rows, Jacobian, objective gradient, Hessian.

    ``coef`` = (profile coefficient, energy coefficient) of the station's objective
    share: f_k = coef_0 profile_cost + coef_1 power.
    """
    ny = stage.ny
    nv = n_variables(stage)
    x = ca.SX.sym("x", nv)
    target, wq, speed = ca.SX.sym("target", ny), ca.SX.sym("w", ny), ca.SX.sym("speed")
    coef, lam = ca.SX.sym("coef", 2), ca.SX.sym("lam", len(rows))
    V = x * ca.DM([1, 1, 1] + [Z_SCALE] * (nv - 3))
    out, _z = nlp_stage(stage)(V, target, wq, speed)
    o = {k: out[i] for k, i in _OUT.items()}
    loads = static_loads(stage.rover)
    named = {
        "traction": o["net_traction"], "lateral": o["lateral_margin"],
        "torque_t": o["torque_t"], "torque_df": o["torque_df"], "torque_dr": o["torque_dr"],
        "res_df": o["res_df"] / loads["front-left"], "res_dr": o["res_dr"] / loads["rear-left"],
        "res_t": o["res_t"] / loads[stage.trenching],
        # free pivots: the partner's own load equality and torque (static loads as the scale)
        "torque_p": o["torque_p"], "res_p": o["res_p"] / loads[rocker_partner(stage.trenching)],
    }
    g = ca.vertcat(*[named[r] for r in rows])
    fk = coef[0] * o["profile_cost"] + coef[1] * o["power"]
    # The exact Hessian: a Gauss-Newton profile term was tried and needed about twice the iterations.
    hess = ca.densify(ca.hessian(fk + ca.dot(lam, g), x)[0])
    return {
        "value": ca.Function("stage_value", [x, target, wq, speed, coef], [fk, g]),
        "jac": ca.Function("stage_jac", [x, target, wq, speed], [g, ca.densify(ca.jacobian(g, x))]),
        "grad": ca.Function("stage_grad", [x, target, wq, speed, coef], [fk, ca.densify(ca.gradient(fk, x))]),
        "hess": ca.Function("stage_hess", [x, target, wq, speed, coef, lam], [hess]),
    }


@functools.lru_cache(maxsize=8)
def _build(key: StructureKey, options: tuple) -> _NLP:
    return _NLP(key, options)


def _options(problem: Problem) -> tuple:
    s = problem.solver
    return (("max_iter", s.max_iter), ("tol", s.tol), ("print_level", s.print_level))


# -- multi-start ---------------------------------------------------------------
def _grid(iv, points, lo_cap=-np.inf, hi_cap=np.inf):
    """``points`` values across the interval ``iv`` (clipped to the caps)."""
    lo, hi = max(iv.lo, lo_cap), min(iv.hi, hi_cap)
    return np.unique(np.linspace(lo, hi, points)) if hi > lo else np.array([lo])


def coarse_grid(problem: Problem, n_s: int = 7, n_beta: int = 13, n_d: int = 5) -> np.ndarray:
    """Coarse (s_t, beta_t, s_d) grid inside the bounds, 3 x G."""
    c = problem.constraints
    s = _grid(c.slip_ratio_t, n_s, hi_cap=0.9)
    b = _grid(c.slip_angle_t, n_beta)
    d = _grid(c.slip_ratio_d, n_d, hi_cap=0.9)
    S, B, D = np.meshgrid(s, b, d, indexing="ij")
    return np.vstack([S.ravel(), B.ravel(), D.ravel()])


def grid_evaluation(problem: Problem, grid: np.ndarray, *, exact: bool = True) -> dict:
    """Station-independent physics of every grid point (sinkages from loads), 1 x G rows.

    The profile costs of every grid point against every station's target come
    from :func:`planner.stage.profile_cost_matrix_function`: ``cost`` is n x G.
    """
    from planner.stage import profile_cost_matrix_function

    key = stage_key(problem, exact=exact)
    fixed = problem.sinkage_mode == "fixed"
    G = grid.shape[1]
    zf = problem.fixed_sinkage if fixed else 0.0
    u = np.vstack([grid, np.full(G, zf)])
    ny = key.ny
    out, z, _extra = eval_stage(key, fixed).map(G)(u, np.zeros((ny, G)), np.zeros((ny, 1)), problem.speed)
    ev = unpack(np.asarray(out))
    z = np.asarray(z)                                                   # ny x G
    n = problem.n_stations
    wq = grid_weights(problem.target.y, problem.target.weight)
    tz = problem.target.z_array().T                                     # ny x n
    ev["cost"] = np.asarray(profile_cost_matrix_function(ny, G, n)(z, tz, wq))
    ev["z"] = z
    return ev


def station_penalty(problem: Problem, ev: dict) -> np.ndarray:
    """Station-local constraint violation of grid points (0 = feasible), 1 x G.

    Newtons for traction and lateral; torque excess x 10 / (N m) and sinkage
    excess x 1000 / m, so a millimetre or 0.1 N m weighs like a newton.
    """
    c = problem.constraints
    v = np.zeros_like(ev["net_traction"])
    if c.enforce_traction:
        v += np.maximum(c.traction_margin - ev["net_traction"], 0.0)
        v += np.maximum(-ev["lateral_margin"], 0.0)
    tq = np.maximum.reduce([np.abs(ev["torque_t"]), np.abs(ev["torque_df"]), np.abs(ev["torque_dr"]),
                            np.abs(ev["torque_p"])])
    if math.isfinite(c.max_torque):
        v += 10.0 * np.maximum(tq - c.max_torque, 0.0)
    if math.isfinite(c.max_sinkage):
        zmax = np.maximum.reduce([ev["z_t"], ev["z_df"], ev["z_dr"], ev["z_p"]])
        v += 1e3 * np.maximum(zmax - c.max_sinkage, 0.0)
    return np.where(np.isfinite(v), v, np.inf)


def station_objective(problem: Problem, ev: dict) -> np.ndarray:
    """Per-station objective of grid points without the rate coupling, n x G."""
    w = problem.weights
    dxw = station_weights(problem)[:, None]
    energy = dxw * ev["power"][None, :] / problem.speed
    return w.profile * ev["cost"] / problem.n_stations + w.energy * energy


def _starts(problem: Problem, grid: np.ndarray, ev: dict, count: int) -> list[np.ndarray]:
    """Up to ``count`` starting schedules (3 x n each) from the exact grid evaluation.

    The first takes each station's best feasible grid point (least violation if
    none is feasible); the others hold the best distinct constant (s, beta, s_d).
    """
    obj = station_objective(problem, ev)
    pen = station_penalty(problem, ev)
    score = obj + 1e3 * pen[None, :]
    starts = [grid[:, np.argmin(score, axis=1)]]
    total = np.argsort(score.sum(axis=0))
    seen = {tuple(np.round(starts[0][:, 0], 6))}
    for j in total:
        if len(starts) >= count:
            break
        pt = tuple(np.round(grid[:, j], 6))
        # distinct in (s_t, beta_t): s_d alone rarely changes the local minimum
        if any(abs(pt[0] - q[0]) < 1e-9 and abs(pt[1] - q[1]) < 1e-9 for q in seen):
            continue
        seen.add(pt)
        starts.append(np.repeat(grid[:, j:j + 1], problem.n_stations, axis=1))
    return starts


def _anchor_stations(problem: Problem) -> list[int]:
    """Stations solved alone to start the full NLP: one per distinct target, at most MAX_ANCHORS."""
    z = np.round(problem.target.z_array(), 9)
    first: dict[bytes, int] = {}
    for k, row in enumerate(z):
        first.setdefault(row.tobytes(), k)
    idx = sorted(first.values())
    if len(idx) > MAX_ANCHORS:
        idx = sorted(set(np.round(np.linspace(0, problem.n_stations - 1, MAX_ANCHORS)).astype(int).tolist()))
    return idx


def station_problem(problem: Problem, k: int) -> Problem:
    """Station ``k`` of ``problem`` alone (no rates, no smoothness): a one-station Problem."""
    t = problem.target
    return dataclasses.replace(problem, name=f"{problem.name}[{k}]", stations=(problem.stations[k],),
                               target=Target(y=t.y, z=(t.z[k],), weight=t.weight, kind=t.kind))


def _top_points(score: np.ndarray, grid: np.ndarray, count: int) -> list[int]:
    """Indices of the ``count`` best grid points, their slip angles at least two grid steps apart.

    Spread slip angles put the starts in different basins of the trench
    model's regimes (low, intermediate, high angle; seed paper Sec. II-B),
    where the best few points of one basin would all lead to the same local
    minimum. A point scoring exactly like the mirror image (beta -> -beta) of a
    chosen one (a symmetric target) counts as that one.
    """
    betas = np.unique(np.round(grid[1], 12))
    spread = 2 * float(np.min(np.diff(betas))) - 1e-9 if betas.size > 1 else 0.0
    out: list[int] = []
    for j in np.argsort(score):
        if len(out) >= count or not np.isfinite(score[j]):
            break
        if any(abs(grid[1, j] - grid[1, i]) < spread for i in out):
            continue
        if any(abs(grid[1, j] + grid[1, i]) < spread and abs(score[j] - score[i]) <= 1e-9 * abs(score[i])
               for i in out):
            continue
        out.append(int(j))
    if len(out) < count:  # fewer basins than starts: fill with the next best distinct points
        for j in np.argsort(score):
            if len(out) >= count or not np.isfinite(score[j]):
                break
            if all(abs(grid[0, j] - grid[0, i]) > 1e-9 or abs(grid[1, j] - grid[1, i]) > 1e-9 for i in out):
                out.append(int(j))
    return out


def _anchor_start(problem: Problem, grid: np.ndarray, ev: dict, sub: "ScheduleSolver", progress: bool = False):
    """Multi-start at a few anchor stations alone, then a start for every station (3 x n).

    Each anchor station is solved as a one-station NLP (one cached structure,
    a few milliseconds per run): the first from its ``multistart`` best
    exact-grid points, the next ones from the previous anchor's solution (the
    targets change gradually along a trench) and half as many grid points.
    Every station then starts from whichever anchor solution -- or their
    interpolation along the trench -- scores best there on the exact models.
    """
    from planner.verify import evaluate

    score = station_objective(problem, ev) + 1e3 * station_penalty(problem, ev)[None, :]
    anchors = _anchor_stations(problem)
    m = max(problem.solver.multistart, 1)
    runs, best = [], []
    for k in anchors:
        sp = station_problem(problem, k)
        p, bnds = sub.nlp.params(sp), sub.nlp.bounds(sp, {})
        seeds = [grid[:, j:j + 1] for j in _top_points(score[k], grid, m if not best else max(m // 2, 1))]
        if best:
            seeds.insert(0, best[-1][1][:, None])
        cand = []
        for u in seeds:
            r = sub._run(sp, _initial_x(sp, u), p, bnds)
            r["full"] = False
            runs.append(r)
            cand.append(r)
        ok = [r for r in cand if r["ok"]]
        if ok:
            # Judge the candidates on the exact models: the smooth objective blurs the
            # regime switches, so the smooth best need not be the exact best.
            U_k = np.array([_schedule(r["x"], 1)[:, 0] for r in ok]).T
            ev_k = grid_evaluation(sp, U_k, exact=True)
            sc_k = (station_objective(sp, ev_k) + 1e3 * station_penalty(sp, ev_k)[None, :])[0]
            best.append((k, U_k[:, int(np.argmin(sc_k))]))
    if progress:
        print(f"  anchors {anchors}: {len(runs)} one-station runs", file=sys.stderr, flush=True)
    if not best:
        return None, runs
    xs = problem.x[[k for k, _ in best]]
    U = np.array([u for _, u in best]).T                                # 3 x A
    ev_a = grid_evaluation(problem, U, exact=True)
    sc_a = station_objective(problem, ev_a) + 1e3 * station_penalty(problem, ev_a)[None, :]   # n x A
    choice = U[:, np.argmin(sc_a, axis=1)]
    if len(best) > 1:
        interp = np.vstack([np.interp(problem.x, xs, U[i]) for i in range(3)])
        ev_i = evaluate(problem, *interp, exact=True)
        w = problem.weights
        sc_i = (w.profile * ev_i["profile_cost"] / problem.n_stations
                + w.energy * station_weights(problem) * ev_i["power"] / problem.speed
                + 1e3 * station_penalty(problem, ev_i))
        use = sc_i < np.min(sc_a, axis=1)
        choice[:, use] = interp[:, use]
    return choice, runs


def _initial_x(problem: Problem, u: np.ndarray) -> np.ndarray:
    """Full NLP start (scaled) from a 3 x n schedule: sinkages from the exact loads."""
    from planner.verify import evaluate

    ev = evaluate(problem, u[0], u[1], u[2], exact=False)
    r = problem.rover.wheel.radius
    names = ("h0_t", "h0_df", "h0_dr") + (("h0_p",) if problem.load_model == "free-pivot" else ())
    z = [np.nan_to_num(ev[k], nan=0.3 * r) for k in names]
    if problem.sinkage_mode == "fixed":
        z[0] = np.full(problem.n_stations, problem.fixed_sinkage)
    X = np.vstack([u, np.vstack(z) / Z_SCALE])
    return X.ravel(order="F")


# -- the solver ------------------------------------------------------------------
class ScheduleSolver:
    """Reusable schedule solver for one problem structure (built once, solves many)."""

    def __init__(self, problem: Problem):
        self.key = structure_key(problem)
        self.nlp = _build(self.key, _options(problem))
        # The one-station NLP of the anchor multi-start belongs to the structure too.
        if problem.n_stations == 1 and problem.solver.max_iter <= STATION_MAX_ITER:
            self.station_solver = self
        else:
            sp = station_problem(problem, 0)
            self.station_solver = ScheduleSolver(dataclasses.replace(
                sp, solver=dataclasses.replace(sp.solver, max_iter=min(sp.solver.max_iter, STATION_MAX_ITER))))

    def _run(self, problem, x0, p, bnds, warm: WarmStart | None = None):
        lbx, ubx, lbg, ubg = bnds
        x0 = np.clip(x0, lbx, ubx)
        if warm is not None and warm.lam_x is not None:
            sol = self.nlp.warm(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                                lam_x0=np.asarray(warm.lam_x), lam_g0=np.asarray(warm.lam_g))
            st = self.nlp.warm.stats()
        else:
            sol = self.nlp.cold(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            st = self.nlp.cold.stats()
        return {"x": np.asarray(sol["x"]).ravel(), "lam_x": np.asarray(sol["lam_x"]).ravel(),
                "lam_g": np.asarray(sol["lam_g"]).ravel(), "f": float(sol["f"]),
                "status": st["return_status"], "iter": int(st["iter_count"]),
                "ok": st["return_status"] in _SUCCESS}

    def solve(self, problem: Problem, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
        """Solve ``problem`` (same structure as the one this solver was built for)."""
        if structure_key(problem) != self.key:
            raise ValueError("problem structure differs from the one this ScheduleSolver was built for")
        t0 = time.perf_counter()
        pre = _precheck(problem)
        if pre:
            return _result(problem, "infeasible", pre, None, None, SolverStats(0, "not-run", 0.0, math.nan, 0))
        p = self.nlp.params(problem)
        backoff: dict[str, np.ndarray] = {}
        bnds = self.nlp.bounds(problem, backoff)
        runs = []
        if warm_start is not None and warm_start.structure == self.key.tag and len(warm_start.x) == len(bnds[0]):
            runs.append(self._run(problem, np.asarray(warm_start.x), p, bnds, warm_start))
        grid = ev = None
        if not runs or not runs[-1]["ok"]:
            grid = coarse_grid(problem)
            ev = grid_evaluation(problem, grid, exact=True)
            u0, anchor_runs = _anchor_start(problem, grid, ev, self.station_solver, progress)
            runs += anchor_runs
            if u0 is None:
                # No anchor station could be solved alone. Station-local limits are the
                # same at every station, so a fine exact grid can certify infeasibility.
                fine = coarse_grid(problem, *DIAGNOSIS_GRID)
                ev_f = grid_evaluation(problem, fine, exact=True)
                limits = station_limits(problem, fine, ev_f)
                if limits:
                    j = int(np.argmin(station_penalty(problem, ev_f)))
                    u = np.repeat(fine[:, j:j + 1], problem.n_stations, axis=1)
                    rep = verify(problem, *u)
                    stats = SolverStats(sum(r["iter"] for r in runs), runs[-1]["status"] if runs else "not-run",
                                        time.perf_counter() - t0, math.nan, len(runs))
                    return _result(problem, "infeasible", "; ".join(limits), u, rep, stats)
            # the anchor schedule first; the coarse-grid schedules only if it fails
            starts = ([u0] if u0 is not None else []) + _starts(problem, grid, ev, max(problem.solver.multistart, 1))
            for u in starts:
                x0 = _initial_x(problem, u)
                if u is starts[0] and u0 is not None:
                    # The anchor start is near-optimal: start IPOPT close to the barrier's end
                    # (warm-start mode, small mu) rather than pushing it into the interior.
                    near = WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), self.key.tag)
                    runs.append(self._run(problem, x0, p, bnds, near))
                else:
                    runs.append(self._run(problem, x0, p, bnds))
                runs[-1]["full"] = True
                if progress:
                    print(f"  start {len(runs)}: {runs[-1]['status']} f = {runs[-1]['f']:.6g}", file=sys.stderr, flush=True)
                if runs[-1]["ok"]:
                    break
        iters = sum(r["iter"] for r in runs)
        n_runs = len(runs)
        runs = [r for r in runs if r.get("full", True)]
        ok = [r for r in runs if r["ok"]]
        best = min(ok, key=lambda r: r["f"]) if ok else min(runs, key=lambda r: r["f"] if np.isfinite(r["f"]) else np.inf)
        report = self._verify(problem, best["x"])
        # Exact-model back-off: tighten what the exact models found short, re-solve warm.
        rounds = 0
        while ok and not report.passed and rounds < BACKOFF_ROUNDS and _backoff_can_help(report):
            rounds += 1
            tol = report.tolerance
            for g in ("traction", "lateral", "torque", "sinkage"):
                extra = report.violations[g] + (2 * tol if g != "sinkage" else 2e-5) * (report.violations[g] > 0)
                backoff[g] = backoff.get(g, np.zeros(problem.n_stations)) + extra
            bnds = self.nlp.bounds(problem, backoff)
            ws = WarmStart(list(best["x"]), list(best["lam_x"]), list(best["lam_g"]), self.key.tag)
            r = self._run(problem, best["x"], p, bnds, ws)
            iters += r["iter"]
            n_runs += 1
            if not r["ok"]:
                break
            best = r
            report = self._verify(problem, best["x"])
        wall = time.perf_counter() - t0
        stats = SolverStats(iterations=iters, return_status=best["status"], wall_time=wall,
                            objective=best["f"], multistart_runs=n_runs)
        ws = WarmStart(list(best["x"]), list(best["lam_x"]), list(best["lam_g"]), self.key.tag)
        if best["ok"] and report.passed:
            status, msg = "success", report.message()
            if rounds:
                msg += f" after {rounds} back-off round(s)"
        elif best["ok"]:
            status, msg = "verification-failed", report.message()
        else:
            status, msg = _failure(problem, best, report)
        return _result(problem, status, msg, _schedule(best["x"], problem.n_stations), report, stats, ws)

    def _verify(self, problem, x) -> VerificationReport:
        u = _schedule(x, problem.n_stations)
        return verify(problem, u[0], u[1], u[2])


def _schedule(x: np.ndarray, n: int) -> np.ndarray:
    return np.asarray(x).reshape(n, -1).T[:3]


def _infeasible(status: str) -> bool:
    return status in ("Infeasible_Problem_Detected", "Restoration_Failed", "Search_Direction_Becomes_Too_Small",
                      "Not_Enough_Degrees_Of_Freedom", "Error_In_Step_Computation")


def _backoff_can_help(report: VerificationReport) -> bool:
    g = report.groups
    fixable = ("traction", "lateral", "torque", "sinkage")
    return all(g[k] <= report.tolerance for k in g if k not in fixable) and np.all(
        [np.all(np.isfinite(report.violations[k])) for k in fixable])


def _precheck(problem: Problem) -> str:
    """Infeasibility that needs no solver (an impossible fixed sinkage)."""
    c = problem.constraints
    if problem.sinkage_mode == "fixed" and problem.fixed_sinkage > c.max_sinkage:
        return (f"sinkage: fixed sinkage {problem.fixed_sinkage * 1e3:.3g} mm > max_sinkage "
                f"{c.max_sinkage * 1e3:.3g} mm")
    return ""


def station_limits(problem: Problem, grid: np.ndarray, ev: dict) -> list[str]:
    """Constraint groups no grid point meets even alone, with the best value reached (exact models).

    Station-local limits (traction, lateral, torque, sinkage) are the same at
    every station: the physics does not depend on the target.
    """
    c = problem.constraints
    parts = []
    if c.enforce_traction:
        best = int(np.nanargmax(ev["net_traction"]))
        t = ev["net_traction"][best]
        if t < c.traction_margin:
            parts.append(
                f"traction: best achievable net traction {t:.3g} N < margin {c.traction_margin:.3g} N at every "
                f"station (at s_t {grid[0, best]:.2f}, beta_t {grid[1, best] / DEG:.0f} deg, s_d "
                f"{grid[2, best]:.2f}, exact-model grid search); driving wheels can pull at most {np.nanmax(ev['driving_pull']):.3g} N "
                f"against at least {np.nanmin(ev['trenching_resistance']):.3g} N trenching resistance")
        lat = np.nanmax(ev["lateral_margin"])
        if lat < 0:
            parts.append(f"lateral: the trenching wheel's side force exceeds the driving wheels' grip by at "
                         f"least {-lat:.3g} N")
    if math.isfinite(c.max_torque):
        tq = np.nanmin(np.maximum.reduce([np.abs(ev["torque_t"]), np.abs(ev["torque_df"]), np.abs(ev["torque_dr"]),
                                          np.abs(ev["torque_p"])]))
        if tq > c.max_torque:
            parts.append(f"torque: smallest achievable wheel torque {tq:.3g} N m > max_torque {c.max_torque:.3g} N m")
    if math.isfinite(c.max_sinkage):
        z = np.nanmin(np.maximum.reduce([ev["z_t"], ev["z_df"], ev["z_dr"], ev["z_p"]]))
        if z > c.max_sinkage:
            parts.append(f"sinkage: smallest achievable sinkage {z * 1e3:.3g} mm > max_sinkage "
                         f"{c.max_sinkage * 1e3:.3g} mm")
    if not parts and np.all(station_penalty(problem, ev) > 0):
        parts.append("traction, lateral, torque and sinkage limits: no grid point meets them together "
                     f"(least total violation {np.min(station_penalty(problem, ev)):.3g})")
    return parts


def station_limits_fine(problem: Problem) -> list[str]:
    fine = coarse_grid(problem, *DIAGNOSIS_GRID)
    return station_limits(problem, fine, grid_evaluation(problem, fine, exact=True))


def _failure(problem: Problem, best: dict, report: VerificationReport) -> tuple[str, str]:
    """Status and message when IPOPT did not succeed.

    "infeasible" needs evidence: a station-local limit that no point of a fine
    exact grid meets. That is a complete certificate up to the grid's
    resolution: the station-local limits are the same at every station (the
    physics does not depend on the target) and a constant schedule meets every
    rate limit, so the stations cannot be feasible alone yet infeasible together.
    Anything else is "not-converged" with IPOPT's return status.
    """
    limits = station_limits_fine(problem)
    if limits:
        return "infeasible", "; ".join(limits)
    if _infeasible(best["status"]):
        return "not-converged", (f"IPOPT returned {best['status']} on the smooth model although the exact grid "
                                 f"has feasible points (raise solver.sharpness or multistart); at its last point "
                                 f"{report.message()}")
    return "not-converged", f"IPOPT returned {best['status']} after {best['iter']} iterations; {report.message()}"


def _result(problem: Problem, status: str, message: str, u, report: VerificationReport | None,
            stats: SolverStats, warm: WarmStart | None = None) -> Result:
    n = problem.n_stations
    y = list(map(float, problem.target.y))
    target = problem.target.z_array().tolist()
    stations: list[Station] = []
    achieved: list[list[float]] = []
    if report is not None and u is not None:
        ev = report.evaluation
        wq = grid_weights(problem.target.y, problem.target.weight)
        tz = problem.target.z_array()
        c = problem.constraints
        for k in range(n):
            dz = ev["z"][k] - tz[k]
            margin = ev["net_traction"][k] - (c.traction_margin if c.enforce_traction else 0.0)
            stations.append(Station(
                x=float(problem.x[k]), t=float(problem.t[k]), s_t=float(u[0, k]), beta_t_deg=float(u[1, k] / DEG),
                s_d=float(u[2, k]), sinkage=float(ev["z_t"][k]), depth=float(ev["depth"][k]),
                shape=_shape(ev["bottom_width"][k], ev["step_width"][k]),
                traction_margin=float(margin), torque=float(ev["max_torque"][k]),
                profile_error=float(math.sqrt(max(float(np.dot(wq, dz * dz)), 0.0))),
                rocker_moment=float(ev["rocker_moment"][k]),
                load_shift=float(ev["load_shift_t"][k]), sinkage_free_pivot=float(ev["z_free_t"][k]),
                sinkage_driving=float(max(ev["z_df"][k], ev["z_dr"][k], ev["z_p"][k])),
                net_traction=float(ev["net_traction"][k]), lateral_margin=float(ev["lateral_margin"][k])))
        achieved = ev["z"].tolist()
        ver = Verification(report.tolerance, report.worst_violation, report.worst_group, report.groups)
    else:
        ver = Verification(problem.solver.verify_tol, math.inf, "", {})
    return Result(
        name=problem.name, status=status, message=message, solver=stats, verification=ver,
        soil=problem.soil.to_dict(), wheel=problem.rover.wheel.to_dict(),
        rover={k: v for k, v in problem.rover.to_dict().items() if k != "wheel"},
        trenching_wheel=problem.trenching_wheel, stations=stations,
        profiles=Profiles(y=y, target=target, achieved=achieved), problem=_plain(problem.to_dict()),
        warm_start=warm)


def _shape(bottom_width: float, step_width: float) -> str:
    if not (np.isfinite(bottom_width) and np.isfinite(step_width)):
        return "unknown"
    return classify_shape(float(bottom_width), float(step_width))


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def solve(problem: Problem, *, warm_start: WarmStart | None = None, progress: bool = False) -> Result:
    """Solve one schedule problem (the solver for its structure is built once and cached)."""
    return ScheduleSolver(problem).solve(problem, warm_start=warm_start, progress=progress)


__all__ = ["ScheduleSolver", "solve", "WarmStart", "StructureKey", "structure_key", "coarse_grid",
           "grid_evaluation", "station_objective", "schedule_objective", "objective_terms_function", "station_penalty", "station_limits", "Z_SCALE"]
