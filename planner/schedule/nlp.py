"""The schedule NLP of one structure: variable/parameter layout, per-station derivatives, IPOPT instances.

Formulation, objective and constraints: docs/solver.md ("Schedule NLP"). The
NLP is built once per :class:`StructureKey` and cached; the targets, weights,
station times, spacings and speed are nlpsol parameters and the bounds are
passed at solve time, so one build serves every problem of that structure.
One SX Function per station (:mod:`planner.schedule.stage`) gives the station's value,
Jacobian, gradient and Lagrangian Hessian; mapped over the stations they are
IPOPT's ``grad_f`` / ``jac_g`` / ``hess_lag`` (block-diagonal plus the
quadratic smoothness and linear rate terms).

Also here: :func:`schedule_objective`, the same objective re-evaluated on a
schedule (smooth or exact) for scripts and the benchmark.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dynamics.rover import rocker_partner, static_loads
from planner import interrupts
from planner.schedule.compiled import compile_all
from planner.schedule.evaluation import evaluate, nlp_target, stage_key, station_weights
from planner.problem import Problem
from planner.result import WarmStart
from planner.schedule.stage import PARAMETRIC, STAGE_OUTPUTS, StageKey, n_variables, nlp_stage, soil_values

#: Sinkage variables are scaled by this [m].
Z_SCALE = 0.01
#: Smallest sinkage a variable may take [m].
MIN_SINKAGE = 1e-4
#: Iteration limit of a warm run at a level of the sharpness continuation (planner.schedule): a level
#: that has not converged by then is not worth its cost (100-station lunar ramp: 300 iterations at
#: sharpness 64 for 0.06 % of objective).
LEVEL_MAX_ITER = 50
#: A stepping-stone run (the first full run from the anchor start when a sharpness continuation
#: follows, planner.schedule) may stop at the first iterate whose KKT error is below ROUGH_TOL and
#: whose objective changed by less than ROUGH_OBJ_CHANGE (relative) in its last step (IPOPT's
#: "acceptable" test, on one iterate): its last iterations would only settle what the warm levels move
#: again. Such a stop counts only where the last step needed no Hessian regularisation (the reduced
#: Hessian positive definite: near a minimum, not at a saddle or on a plateau -- k10-front passes one
#: after 3 iterations); otherwise, and if the stepping stone stays the best schedule, it is solved on
#: warm to ``solver.tol`` (docs/solver.md).
ROUGH_TOL = 1e-3
ROUGH_OBJ_CHANGE = 1e-5
#: Energy price of the NLP [1/J] when the spec gives none (``weights.energy = 0``): a tie-break. Without
#: it, and with the traction margin inactive, the driving slip s_d does not enter J (the driving wheels
#: do not touch the trench): a shift of s_d along the whole trench is a flat direction in which IPOPT
#: takes tiny regularised steps (100-station depth ramp: 75 iterations of the full run instead of 24).
#: Among schedules of equal profile the one of less motor energy is the physical choice, so the price
#: gives the flat direction that slope; it is far below IPOPT's tol, so it regularises rather than
#: drives s_d down to the least slip carrying the margin. Small enough that the verified objective,
#: evaluated with the spec's own weights, moves by noise only (shipped specs <= 3e-8 relative;
#: docs/solver.md). Used in the first solve only (planner.schedule, planner.schedule.starts).
ENERGY_TIE_BREAK = 1e-7

#: Per-station variables, in the order of a station's column of X (the first n_variables of them):
#: the schedule u = (s_t, beta_t [rad], s_d), unscaled, then the sinkages [m] / Z_SCALE.
VARIABLES = ("s_t", "beta_t", "s_d", "z_t", "z_df", "z_dr", "z_p")
#: The stage output each sinkage variable equals at the loads (the start sets it from there).
SINKAGE_OUTPUTS = {"z_t": "h0_t", "z_df": "h0_df", "z_dr": "h0_dr", "z_p": "h0_p"}

_OUT = {k: i for i, k in enumerate(STAGE_OUTPUTS)}
_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class Layout:
    """Where everything sits in the NLP's vectors (the one place that says so).

    ``x`` = vec(X), X = n_variables x n, column k = station k (:data:`VARIABLES`);
    ``p`` = [vec(target ny x n), w ny, dt max(n-1, 1), dxw n, speed, (w_profile, w_smoothness, w_energy),
    sharpness] (the smooth model's sharpness is a parameter: one build serves every level of the
    sharpness continuation);
    ``g`` = the per-station :attr:`rows` of every station, then the rate rows
    (s_t, beta_t, s_d differences of consecutive stations).
    """

    n: int
    ny: int
    free_pivot: bool
    sinkage_mode: str = "load"

    @property
    def variables(self) -> tuple[str, ...]:
        return VARIABLES[:7 if self.free_pivot else 6]

    @property
    def nv(self) -> int:
        return len(self.variables)

    @property
    def sinkages(self) -> tuple[str, ...]:
        return self.variables[3:]

    @property
    def scale(self) -> list[float]:
        """Physical value per scaled variable: 1 for the slips, Z_SCALE [m] for the sinkages."""
        return [1.0] * 3 + [Z_SCALE] * len(self.sinkages)

    @property
    def rows(self) -> tuple[str, ...]:
        """Per-station constraint rows, in their order within a station's block of g."""
        rows = ["traction", "lateral", "torque_t", "torque_df", "torque_dr", "res_df", "res_dr"]
        if self.sinkage_mode == "load":
            rows.append("res_t")
        if self.free_pivot:
            rows += ["torque_p", "res_p"]
        return tuple(rows)

    @property
    def parameters(self) -> tuple[tuple[str, int], ...]:
        n, ny = self.n, self.ny
        return (("target", ny * n), ("w", ny), ("dt", max(n - 1, 1)), ("dxw", n), ("speed", 1), ("weights", 3),
                ("sharpness", 1))

    @property
    def npar(self) -> int:
        return sum(size for _, size in self.parameters)

    def split(self, p) -> dict:
        """Named pieces of the parameter vector (``target`` reshaped to ny x n)."""
        out, i = {}, 0
        for name, size in self.parameters:
            out[name] = p[i:i + size]
            i += size
        out["target"] = ca.reshape(out["target"], self.ny, self.n)
        return out

    def pack(self, **values) -> np.ndarray:
        """The parameter vector from named values (the names of :attr:`parameters`)."""
        return np.concatenate([np.ravel(values[name], order="F") for name, _ in self.parameters])

    def x(self, u: np.ndarray, sinkages: list[np.ndarray]) -> np.ndarray:
        """Scaled x from the schedule u (3 x n) and the sinkages [m] in the order of :attr:`sinkages`."""
        return np.vstack([u, np.vstack(sinkages) / Z_SCALE]).ravel(order="F")

    def schedule(self, x: np.ndarray) -> np.ndarray:
        """The schedule u (3 x n: s_t, beta_t, s_d) in x."""
        return np.asarray(x).reshape(self.n, self.nv).T[:3]


@dataclass(frozen=True)
class StructureKey:
    """Everything that shapes the NLP's expressions (the cache key)."""

    stage: StageKey
    n: int
    sinkage_mode: str

    @property
    def layout(self) -> Layout:
        return Layout(self.n, self.stage.ny, self.stage.free_pivot, self.sinkage_mode)

    @property
    def tag(self) -> str:
        # repr is deterministic (unlike hash() of str), so a saved warm start matches in a new process
        digest = hashlib.sha1(repr(self).encode()).hexdigest()[:12]
        return f"{self.stage.trenching}/{self.n}/{self.sinkage_mode}/{digest}"


def structure_key(problem: Problem) -> StructureKey:
    """The NLP's structure; its stage is PARAMETRIC (the sharpness is an NLP parameter, not structure)."""
    stage = dataclasses.replace(stage_key(problem, exact=False, weighted_only=True), sharpness=PARAMETRIC)
    return StructureKey(stage, problem.n_stations, problem.sinkage_mode)


class NLP:
    """The built NLP of one structure: symbolic layout plus IPOPT instances (cold and warm)."""

    def __init__(self, key: StructureKey, options: tuple):
        self.key = key
        lay = self.layout = key.layout
        n, nv, R = lay.n, lay.nv, len(lay.rows)
        self.rows = lay.rows
        X = ca.MX.sym("X", nv, n)
        x = ca.vec(X)
        p = ca.MX.sym("p", lay.npar)
        P = lay.split(p)
        target, wq, speed, weights, k = P["target"], P["w"], P["speed"], P["weights"], P["sharpness"]
        # per-station objective coefficients: profile mean over stations, energy dx / v
        coef = ca.vertcat(ca.repmat(weights[0] / n, 1, n), weights[2] * P["dxw"].T / speed)
        d = derivatives(key.stage, lay.rows, bool(dict(options).get("compile")))
        smooth = smoothness(X, P["dt"], n) * weights[1]
        fk, g_st = d["value"].map(n)(X, target, wq, speed, coef, k)
        f = ca.sum2(fk) + smooth
        rate = ca.vec(X[:3, 1:] - X[:3, :-1]) if n > 1 else ca.MX(0, 1)
        g = ca.vertcat(ca.vec(g_st), rate)
        fk_d, grad_k = d["grad"].map(n)(X, target, wq, speed, coef, k)
        g_st_d, jac_k = d["jac"].map(n)(X, target, wq, speed, k)
        f_d = ca.sum2(fk_d) + smooth
        g_d = ca.vertcat(ca.vec(g_st_d), rate)
        # Derivatives assembled from mapped per-station derivatives: the stations are
        # coupled only through the (quadratic) smoothness and the (linear) rate rows.
        grad_f = ca.vec(grad_k) + ca.gradient(smooth, x)
        jac = ca.vertcat(ca.MX(_block_diag(R, nv, n), ca.vec(jac_k)), ca.jacobian(rate, x))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        hess_k = d["hess"].map(n)(X, target, wq, speed, lam_f * coef, ca.reshape(lam_g[:R * n], R, n), k)
        hess = ca.MX(_block_diag(nv, nv, n), ca.vec(hess_k)) + lam_f * ca.hessian(smooth, x)[0]
        fns = derivative_functions(x, p, (f_d, grad_f), (g_d, jac), (lam_f, lam_g, hess))
        self._instances({"x": x, "p": p, "f": f, "g": g}, fns, options)

    def _instances(self, nlp: dict, fns: dict, options: tuple) -> None:
        """The IPOPT instances of the NLP ``nlp`` with the derivative Functions ``fns``: cold, warm, level, rough.

        Both are kept (``graph``, ``functions``): the assembled derivatives can be checked against
        casadi's own of the graph.
        """
        self.graph, self.functions = nlp, fns
        base = {"expand": False, "print_time": False, "record_time": True, **ipopt_options(options)}
        base.update(fns)
        self.cold = ca.nlpsol("schedule", "ipopt", nlp, base)
        warm = dict(base)
        warm.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
                     "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-4})
        self.warm = ca.nlpsol("schedule_warm", "ipopt", nlp, warm)
        level = dict(warm, **{"ipopt.max_iter": min(warm["ipopt.max_iter"], LEVEL_MAX_ITER)})
        self.level = ca.nlpsol("schedule_level", "ipopt", nlp, level)
        rough = dict(warm, **{"ipopt.acceptable_tol": max(ROUGH_TOL, warm["ipopt.tol"]), "ipopt.acceptable_iter": 1,
                              "ipopt.acceptable_obj_change_tol": ROUGH_OBJ_CHANGE})
        self.rough = ca.nlpsol("schedule_rough", "ipopt", nlp, rough)

    # -- numbers of one problem ---------------------------------------------
    def params(self, problem: Problem, sharpness: float | None = None, tie_break: bool = False, **extra) -> np.ndarray:
        """The parameter vector of ``problem``, at ``sharpness`` (default ``problem.solver.sharpness``).

        ``tie_break``: price energy at ENERGY_TIE_BREAK if the spec does not price it; ``extra``:
        values of further parameters of the layout.
        """
        n = problem.n_stations
        tz, wq = nlp_target(problem)
        w = problem.weights
        energy = w.energy if w.energy > 0 or not tie_break else ENERGY_TIE_BREAK
        return self.layout.pack(target=tz, w=wq, dt=np.diff(problem.t) if n > 1 else np.ones(1),
                                dxw=station_weights(problem), speed=problem.speed,
                                weights=[w.profile, w.smoothness, energy],
                                sharpness=problem.solver.sharpness if sharpness is None else sharpness, **extra)

    def bounds(self, problem: Problem, backoff: dict[str, np.ndarray]):
        """(lbx, ubx, lbg, ubg); ``backoff`` tightens traction, lateral, torque, sinkage per station."""
        lay = self.layout
        n = problem.n_stations
        lo_x, hi_x, lo, hi = box_bounds(problem, lay, backoff)
        lbx = np.vstack([np.broadcast_to(lo_x[v], n) for v in lay.variables]).ravel(order="F")
        ubx = np.vstack([np.broadcast_to(hi_x[v], n) for v in lay.variables]).ravel(order="F")
        lbg = np.vstack([np.broadcast_to(lo[k], n) for k in lay.rows]).ravel(order="F")
        ubg = np.vstack([np.broadcast_to(hi[k], n) for k in lay.rows]).ravel(order="F")
        lo_r, hi_r = rate_bounds(problem)
        return lbx, ubx, np.concatenate([lbg, lo_r]), np.concatenate([ubg, hi_r])

    def run(self, x0, p, bnds, warm: WarmStart | None = None, level: bool = False, rough: bool = False) -> dict:
        """One IPOPT run from x0 (clipped into the bounds); warm-start mode when ``warm`` has multipliers.

        ``level``: a continuation level's warm run, at most LEVEL_MAX_ITER iterations. ``rough``: a
        warm stepping-stone run that may stop at ROUGH_TOL; the run's ``"rough"`` says it did (not
        converged to tol), ``"convex"`` that its last step needed no Hessian regularisation.
        """
        lbx, ubx, lbg, ubg = bnds
        x0 = np.clip(x0, lbx, ubx)
        with interrupts.native_call():  # SIGINT inside IPOPT stops the program, not just this run
            if warm is not None and warm.lam_x is not None:
                solver = self.rough if rough else self.level if level else self.warm
                sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                             lam_x0=np.asarray(warm.lam_x), lam_g0=np.asarray(warm.lam_g))
                st = solver.stats()
            else:
                sol = self.cold(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
                st = self.cold.stats()
        return {"x": np.asarray(sol["x"]).ravel(), "lam_x": np.asarray(sol["lam_x"]).ravel(),
                "lam_g": np.asarray(sol["lam_g"]).ravel(), "f": float(sol["f"]),
                "status": st["return_status"], "iter": int(st["iter_count"]),
                "ok": st["return_status"] in _SUCCESS,
                "rough": rough and warm is not None and warm.lam_x is not None and st["return_status"] == _SUCCESS[1],
                "convex": _last_step_unregularised(st)}

    def warm_start(self, run: dict) -> WarmStart:
        """The primal-dual point of a run, for a later warm start of this structure."""
        return WarmStart(list(run["x"]), list(run["lam_x"]), list(run["lam_g"]), self.key.tag)


def derivative_functions(x, p, grad, jac, hess) -> dict[str, ca.Function]:
    """nlpsol's ``grad_f``, ``jac_g`` and ``hess_lag`` from (f, grad f), (g, jac g), (lam_f, lam_g, Lagrangian Hessian)."""
    lam_f, lam_g, h = hess
    return {
        "grad_f": ca.Function("grad_f", [x, p], list(grad), ["x", "p"], ["f", "grad_f_x"]),
        "jac_g": ca.Function("jac_g", [x, p], list(jac), ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": ca.Function("hess_lag", [x, p, lam_f, lam_g], [ca.triu(h)],
                                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
    }


def _last_step_unregularised(stats: dict) -> bool:
    """Whether IPOPT's last step needed no Hessian regularisation (False if the stats do not say)."""
    sizes = stats.get("iterations", {}).get("regularization_size", [])
    return len(sizes) > 0 and float(sizes[-1]) == 0.0


def box_bounds(problem: Problem, layout: Layout, backoff: dict[str, np.ndarray]):
    """(lo_x, hi_x, lo_g, hi_g): per-station bounds of each variable (scaled) and each row of ``layout``.

    Each value is a scalar or an array over stations (``backoff`` tightens traction, lateral,
    torque and sinkage per station).
    """
    c, r = problem.constraints, problem.rover.wheel.radius
    zmax = min(c.max_sinkage, 1.8 * r)
    lo_x, hi_x = {}, {}
    for v, iv in (("s_t", c.slip_ratio_t), ("beta_t", c.slip_angle_t), ("s_d", c.slip_ratio_d)):
        lo_x[v], hi_x[v] = iv.lo, iv.hi
    zub = np.maximum(zmax - backoff.get("sinkage", 0.0), MIN_SINKAGE) / Z_SCALE
    for v in layout.sinkages:
        lo_x[v], hi_x[v] = MIN_SINKAGE / Z_SCALE, zub
    if problem.sinkage_mode == "fixed":
        lo_x["z_t"] = hi_x["z_t"] = problem.fixed_sinkage / Z_SCALE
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
    return lo_x, hi_x, lo, hi


def rate_bounds(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of the rate rows: the (s_t, beta_t, s_d) differences of consecutive stations."""
    n, c = problem.n_stations, problem.constraints
    if n < 2:
        return np.zeros(0), np.zeros(0)
    rate = np.array([c.rate_slip_ratio_t, c.rate_slip_angle_t, c.rate_slip_ratio_d])[:, None] * np.diff(problem.t)
    return (-rate).ravel(order="F"), rate.ravel(order="F")


@functools.lru_cache(maxsize=8)
def build_nlp(key: StructureKey, options: tuple) -> NLP:
    """The NLP of ``key`` (built once per structure and IPOPT options)."""
    return NLP(key, options)


def ipopt_options(options: tuple) -> dict:
    """The nlpsol options of IPOPT for the cold runs (from :func:`nlp_options`), without the derivative Functions."""
    opts = dict(options)
    return {"ipopt.print_level": opts.pop("print_level", 0), "ipopt.sb": "yes",
            "ipopt.linear_solver": "mumps", "ipopt.max_iter": opts.pop("max_iter", 500),
            "ipopt.tol": opts.pop("tol", 1e-6), "ipopt.acceptable_tol": 1e-4,
            "ipopt.acceptable_iter": 10, "ipopt.mu_strategy": "adaptive"}


def station_derivatives(key: StructureKey) -> dict[str, ca.Function]:
    """The per-station SX Functions of ``key``'s structure (value, Jacobian, gradient, Hessian), cached.

    What ``solver.compile`` compiles to C (:func:`planner.schedule.compiled.compile_all`); the
    benchmarks time that compilation on these.
    """
    return _stage_derivatives(key.stage, key.layout.rows)


def derivatives(stage: StageKey, rows: tuple[str, ...], compile: bool = False) -> dict[str, ca.Function]:
    """The per-station Functions of ``stage`` (value, Jacobian, gradient, Hessian; module doc), compiled to C if ``compile``.

    Inputs of each: (x scaled, target, w, speed, [coef,] [lam,] sharpness[, soil]); ``soil`` only
    when the stage has :attr:`planner.schedule.stage.StageKey.soil_inputs`. Cached per (stage, rows).
    """
    return (_compiled_derivatives if compile else _stage_derivatives)(stage, rows)


def station_function(key: StructureKey) -> ca.Function:
    """(x scaled, target, w, speed, coef, sharpness) -> (f_k, g_k): one station's objective share and rows (SX)."""
    return station_derivatives(key)["value"]


def nlp_options(problem: Problem) -> tuple:
    s = problem.solver
    return (("max_iter", s.max_iter), ("tol", s.tol), ("print_level", s.print_level), ("compile", s.compile))


def smoothness(X, dt, n: int):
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
def _compiled_derivatives(stage: StageKey, rows: tuple[str, ...]) -> dict[str, ca.Function]:
    """:func:`_stage_derivatives` compiled to C (:mod:`planner.schedule.compiled`; each one the SX Function if that fails)."""
    # the value needs its reverse derivative: nlpsol builds the NLP's gradient Function from f and g
    return compile_all(_stage_derivatives(stage, rows), reverse=("value",))


@functools.lru_cache(maxsize=16)
def _stage_derivatives(stage: StageKey, rows: tuple[str, ...]) -> dict[str, ca.Function]:
    """Per-station SX Functions of the scaled variables x (:attr:`Layout.variables`): rows, Jacobian, objective gradient, Hessian.

    ``coef`` = (profile coefficient, energy coefficient) of the station's objective
    share: f_k = coef_0 profile_cost + coef_1 power.
    """
    ny = stage.ny
    nv = n_variables(stage)
    x = ca.SX.sym("x", nv)
    target, wq, speed = ca.SX.sym("target", ny), ca.SX.sym("w", ny), ca.SX.sym("speed")
    coef, lam, k = ca.SX.sym("coef", 2), ca.SX.sym("lam", len(rows)), ca.SX.sym("sharpness")
    # a stage with soil inputs (StageKey.soil_inputs) takes them last, after the sharpness
    soil = [ca.SX.sym("soil", len(stage.soil_inputs))] if stage.soil_inputs else []
    V = x * ca.DM(Layout(1, ny, stage.free_pivot).scale)
    out, _z = nlp_stage(stage)(V, target, wq, speed, k, *soil)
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
        "value": ca.Function("stage_value", [x, target, wq, speed, coef, k, *soil], [fk, g]),
        "jac": ca.Function("stage_jac", [x, target, wq, speed, k, *soil], [g, ca.densify(ca.jacobian(g, x))]),
        "grad": ca.Function("stage_grad", [x, target, wq, speed, coef, k, *soil],
                            [fk, ca.densify(ca.gradient(fk, x))]),
        "hess": ca.Function("stage_hess", [x, target, wq, speed, coef, lam, k, *soil], [hess]),
    }


# -- the objective re-evaluated on a schedule -------------------------------------
def _terms(o: dict, V, dt, dxw, speed, n: int):
    """Objective terms (profile [mm^2], smoothness [1/s^2], energy [J]) of mapped stage outputs ``o``."""
    profile = ca.sum2(o["profile_cost"]) / n
    energy = ca.dot(dxw, o["power"].T) / speed
    return profile, smoothness(V, dt, n) if n > 1 else 0, energy


@functools.lru_cache(maxsize=16)
def objective_terms_function(stage: StageKey, n: int) -> ca.Function:
    """(V [n_variables x n physical], target, w, dt, dxw, speed[, soil]) -> (profile, smoothness, energy), any ops
    of ``stage`` (``soil``: the values of its soil inputs, if it has any)."""
    ny = stage.ny
    V = ca.SX.sym("V", n_variables(stage), n)
    target, wq = ca.SX.sym("target", ny, n), ca.SX.sym("w", ny)
    dt, dxw, speed = ca.SX.sym("dt", max(n - 1, 1)), ca.SX.sym("dxw", n), ca.SX.sym("speed")
    soil = [ca.SX.sym("soil", len(stage.soil_inputs))] if stage.soil_inputs else []
    out, _z = nlp_stage(stage).map(n)(V, target, wq, speed, *soil)
    o = {k: out[i, :] for k, i in _OUT.items()}
    return ca.Function("objective_terms", [V, target, wq, dt, dxw, speed, *soil],
                       list(_terms(o, V, dt, dxw, speed, n)))


def schedule_objective(problem: Problem, s_t, beta_t, s_d, *, exact: bool = False,
                       soil_inputs: tuple[str, ...] = ()) -> dict:
    """Objective of a schedule with every sinkage from its load (smooth NLP model or exact).

    Returns ``{"objective", "profile", "smoothness", "energy"}`` (docs/solver.md); the
    same expressions as the NLP's objective, so a grid search and the NLP compare fairly.
    ``soil_inputs``: as :func:`planner.schedule.evaluation.evaluate`.
    """
    ev = evaluate(problem, s_t, beta_t, s_d, exact=exact, soil_inputs=soil_inputs)
    n = problem.n_stations
    key = stage_key(problem, exact=exact, weighted_only=True, soil_inputs=soil_inputs)
    lay = Layout(n, key.ny, key.free_pivot, problem.sinkage_mode)
    z = {v: ev[SINKAGE_OUTPUTS[v]] for v in lay.sinkages}
    if problem.sinkage_mode == "fixed":
        z["z_t"] = np.full(n, problem.fixed_sinkage)
    V = np.vstack([s_t, beta_t, s_d] + [z[v] for v in lay.sinkages])
    f = objective_terms_function(key, n)
    dt = np.diff(problem.t) if n > 1 else np.ones(1)
    tz, wq = nlp_target(problem)
    soil = [soil_values(problem.soil, soil_inputs)] if soil_inputs else []
    terms = [float(v) for v in f(V, tz, wq, dt, station_weights(problem), problem.speed, *soil)]
    w = problem.weights
    total = w.profile * terms[0] + w.smoothness * terms[1] + w.energy * terms[2]
    return {"objective": total, "profile": terms[0], "smoothness": terms[1], "energy": terms[2]}


__all__ = ["Z_SCALE", "MIN_SINKAGE", "ROUGH_TOL", "ROUGH_OBJ_CHANGE", "VARIABLES", "Layout", "StructureKey",
           "structure_key", "NLP", "build_nlp", "box_bounds", "rate_bounds", "derivatives", "derivative_functions", "nlp_options", "ipopt_options", "station_function", "station_derivatives", "smoothness", "objective_terms_function",
           "schedule_objective"]
