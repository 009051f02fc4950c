"""The robust schedule NLP: one schedule (s_t, beta_t, s_d per station) shared by N soil scenarios.

Each scenario has its own station block (its wheels' sinkages, load equalities and every
station row: traction, lateral margin, torques), evaluated by the same per-station
Functions as the single-pass NLP (:func:`planner.schedule.nlp.derivatives`), mapped over
stations and scenarios. The soil fields in which the scenarios differ are an input of
those Functions (:attr:`planner.schedule.stage.StageKey.soil_inputs`) and NLP parameters,
so one build serves every set of soils of the structure (a replan's estimates too), and the
NLP grows linearly with N. Scenarios whose soils differ in a model switch (the boolean
fields of :class:`dynamics.params.Soil`) get a stage of their own.

    x = [vec(X), tau]   X = (3 + N nz) x n, column k = [u_k, z_k^1, ..., z_k^N] (scaled)
    g = [vec(G^1), ..., vec(G^N), rates, (J^1 - tau, ..., J^N - tau)]

``objective: worst`` minimises tau + smoothness with J^j <= tau (an epigraph variable:
the worst scenario's profile and energy terms), ``mean`` the mean of J^j + smoothness
(no tau). With one scenario and ``mean`` the layout is the single-pass NLP's. The
derivatives are the mapped station derivatives scattered into the global sparsity
(constant 0/1 matrices). docs/robust.md.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dynamics.params import Soil
from planner.problem import Problem
from planner.schedule.nlp import (NLP, Z_SCALE, Layout, box_bounds, derivative_functions, derivatives, nlp_options,
                                  rate_bounds, smoothness, structure_key)
from planner.schedule.stage import StageKey, parametric_soil, soil_values

#: Soil fields that are numbers (a scenario may change them); the others are model switches and names.
NUMERIC_SOIL_FIELDS = tuple(f.name for f in dataclasses.fields(Soil) if f.type in ("float", float))
#: The soil's model switches: scenarios that differ in one need a stage of their own.
SWITCH_SOIL_FIELDS = tuple(f.name for f in dataclasses.fields(Soil) if f.type in ("bool", bool))


def soil_inputs(problem: Problem) -> tuple[str, ...]:
    """The numeric soil fields in which some scenario differs from the problem's soil (Soil field order)."""
    base = problem.soil
    scenarios = problem.robust.scenarios if problem.robust is not None else ()
    return tuple(f for f in NUMERIC_SOIL_FIELDS if any(getattr(sc.soil, f) != getattr(base, f) for sc in scenarios))


@dataclass(frozen=True)
class RobustLayout(Layout):
    """Where everything sits in the robust NLP's vectors (module doc); ``nv``, ``rows`` are a station block's."""

    scenarios: int = 1
    epigraph: bool = False
    n_soil: int = 0

    @property
    def nz(self) -> int:
        return len(self.sinkages)

    @property
    def width(self) -> int:
        """Rows of X: the schedule's 3, then each scenario's sinkages."""
        return 3 + self.scenarios * self.nz

    @property
    def nx(self) -> int:
        return self.n * self.width + int(self.epigraph)

    @property
    def parameters(self) -> tuple[tuple[str, int], ...]:
        soil = (("soil", self.n_soil * self.scenarios),) if self.n_soil else ()
        return super().parameters + soil

    def split(self, p) -> dict:
        out = super().split(p)
        if self.n_soil:
            out["soil"] = ca.reshape(out["soil"], self.n_soil, self.scenarios)
        return out

    def x(self, u: np.ndarray, sinkages: list[list[np.ndarray]], tau: float = 0.0) -> np.ndarray:
        """Scaled x from the schedule u (3 x n) and, per scenario, its sinkages [m] (order of :attr:`sinkages`)."""
        X = np.vstack([u] + [np.vstack(z) / Z_SCALE for z in sinkages])
        return np.concatenate([X.ravel(order="F"), [tau] if self.epigraph else []])

    def schedule(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x)[:self.n * self.width].reshape(self.n, self.width).T[:3]

    def sinkage_block(self, x: np.ndarray, j: int) -> np.ndarray:
        """Scenario ``j``'s scaled sinkage variables (nz x n)."""
        X = np.asarray(x)[:self.n * self.width].reshape(self.n, self.width).T
        return X[3 + j * self.nz:3 + (j + 1) * self.nz]

    def variable_index(self, j: np.ndarray, k: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Index in x of station-block variable ``a`` (0-2 the schedule, then sinkages) of scenario j, station k."""
        return np.where(a < 3, k * self.width + a, k * self.width + 3 + j * self.nz + (a - 3))

    def row_index(self, j: np.ndarray, k: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Index in g of station row ``r`` of scenario j, station k."""
        return (j * self.n + k) * len(self.rows) + r

    @property
    def ng(self) -> int:
        return self.scenarios * self.n * len(self.rows) + 3 * max(self.n - 1, 0) + (self.scenarios if self.epigraph else 0)


@dataclass(frozen=True)
class RobustKey:
    """Everything that shapes the robust NLP: a stage per group of scenarios, who is in which group, sizes."""

    stages: tuple[StageKey, ...]
    members: tuple[tuple[int, ...], ...]
    n: int
    sinkage_mode: str
    objective: str

    @property
    def n_scenarios(self) -> int:
        return sum(len(m) for m in self.members)

    @property
    def soil_inputs(self) -> tuple[str, ...]:
        return self.stages[0].soil_inputs

    @property
    def layout(self) -> RobustLayout:
        s = self.stages[0]
        return RobustLayout(self.n, s.ny, s.free_pivot, self.sinkage_mode, self.n_scenarios,
                            self.objective == "worst", len(s.soil_inputs))

    @property
    def tag(self) -> str:
        digest = hashlib.sha1(repr(self).encode()).hexdigest()[:12]
        return f"robust/{self.stages[0].trenching}/{self.n}x{self.n_scenarios}/{self.objective}/{digest}"


def robust_key(problem: Problem, inputs: tuple[str, ...] | None = None) -> RobustKey:
    """The robust NLP's structure of ``problem`` (``problem.robust`` set): groups by the soils' model switches.

    ``inputs``: the soil fields that are NLP parameters (default :func:`soil_inputs`); every other
    numeric field must be the same on all scenarios.
    """
    base = structure_key(problem.nominal).stage
    inputs = soil_inputs(problem) if inputs is None else tuple(inputs)
    others = set(soil_inputs(problem)) - set(inputs)
    if others:
        raise ValueError(f"scenarios differ in {', '.join(sorted(others))}, which are not soil inputs")
    groups: dict[StageKey, list[int]] = {}
    for j, sc in enumerate(problem.robust.scenarios):
        switches = {f: getattr(sc.soil, f) for f in SWITCH_SOIL_FIELDS}
        soil = base.soil if all(getattr(base.soil, f) == v for f, v in switches.items()) else base.soil.replace(**switches)
        groups.setdefault(dataclasses.replace(base, soil=parametric_soil(soil, inputs), soil_inputs=inputs),
                          []).append(j)
    return RobustKey(tuple(groups), tuple(tuple(m) for m in groups.values()), problem.n_stations,
                     problem.sinkage_mode, problem.robust.objective)


def _scatter(n_rows: int, n_cols: int, rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, ca.DM]:
    """(sparsity of the (rows, cols) entries, 0/1 matrix A): nonzeros = A @ values, duplicate entries summed."""
    key = cols.astype(np.int64) * n_rows + rows
    unique, pos = np.unique(key, return_inverse=True)
    sp = ca.Sparsity.triplet(n_rows, n_cols, (unique % n_rows).tolist(), (unique // n_rows).tolist())
    A = ca.DM(ca.Sparsity.triplet(len(unique), len(key), pos.tolist(), list(range(len(key)))), 1.0)
    return sp, A


class RobustNLP(NLP):
    """The built robust NLP of one :class:`RobustKey`: the single-pass NLP's runs and warm starts, its own layout."""

    def __init__(self, key: RobustKey, options: tuple):  # noqa: C901 - one graph, built in order
        self.key = key
        lay = self.layout = key.layout
        n, nv, nz, N, R = lay.n, lay.nv, lay.nz, lay.scenarios, len(lay.rows)
        self.rows = lay.rows
        x = ca.MX.sym("x", lay.nx)
        X = ca.reshape(x[:n * lay.width], lay.width, n)
        U = X[:3, :]
        tau = x[-1] if lay.epigraph else None
        p = ca.MX.sym("p", lay.npar)
        P = lay.split(p)
        target, wq, speed, weights, k = P["target"], P["w"], P["speed"], P["weights"], P["sharpness"]
        coef = ca.vertcat(ca.repmat(weights[0] / n, 1, n), weights[2] * P["dxw"].T / speed)
        share = coef if lay.epigraph else coef / N          # a station's share of J^j, or of the mean
        smooth = smoothness(U, P["dt"], n) * weights[1]
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", lay.ng)
        compile_ = bool(dict(options).get("compile"))
        # every station block, in the order of the groups' mapped columns: (scenario j, station k)
        order = [(j, kk) for m in key.members for j in m for kk in range(n)]
        cj, ck = (np.array(v) for v in zip(*order))
        G, J, fk_all, grad_all, jac_all, hess_all = {}, {}, [], [], [], []
        for stage, members in zip(key.stages, key.members):
            d = derivatives(stage, lay.rows, compile_)
            m = len(members) * n
            V = ca.horzcat(*[ca.vertcat(U, X[3 + j * nz:3 + (j + 1) * nz, :]) for j in members])
            T, C = ca.repmat(target, 1, len(members)), ca.repmat(share, 1, len(members))
            soil = [ca.horzcat(*[ca.repmat(P["soil"][:, j], 1, n) for j in members])] if lay.n_soil else []
            lam_c = ca.repmat(lam_f, 1, n) if not lay.epigraph else None
            mult = ca.horzcat(*[(lam_c if lam_c is not None else ca.repmat(lam_g[lay.ng - N + j], 1, n)) for j in members])
            lam_rows = ca.horzcat(*[ca.reshape(lam_g[j * R * n:(j + 1) * R * n], R, n) for j in members])
            fk, g_st = d["value"].map(m)(V, T, wq, speed, C, k, *soil)
            _f, grad_k = d["grad"].map(m)(V, T, wq, speed, C, k, *soil)
            _g, jac_k = d["jac"].map(m)(V, T, wq, speed, k, *soil)
            hess_k = d["hess"].map(m)(V, T, wq, speed, C * ca.repmat(mult, 2, 1), lam_rows, k, *soil)
            for i, j in enumerate(members):
                G[j] = g_st[:, i * n:(i + 1) * n]
                J[j] = ca.sum2(fk[:, i * n:(i + 1) * n])
            fk_all.append(ca.vec(fk))
            grad_all.append(ca.vec(grad_k))
            jac_all.append(ca.vec(jac_k))
            hess_all.append(ca.vec(hess_k))
        rate = ca.vec(U[:, 1:] - U[:, :-1]) if n > 1 else ca.MX(0, 1)
        g_stage = ca.vertcat(*[ca.vec(G[j]) for j in range(N)])
        if lay.epigraph:
            f = tau + smooth
            g = ca.vertcat(g_stage, rate, ca.vertcat(*[J[j] for j in range(N)]) - tau)
        else:
            f = ca.sum1(ca.vertcat(*fk_all)) + smooth
            g = ca.vertcat(g_stage, rate)
        # each scenario's J^j (profile and energy terms), for the epigraph variable's start
        self.objectives = ca.Function("scenario_objectives", [x, p],
                                      [ca.vertcat(*[J[j] for j in range(N)]) * (1 if lay.epigraph else N)])
        # -- derivatives: the station blocks' scattered into the global sparsity ------------------
        a = np.arange(nv)
        gv = lay.variable_index(cj[:, None], ck[:, None], a[None, :])           # blocks x nv
        grad_cat, jac_cat, hess_cat = (ca.vertcat(*v) for v in (grad_all, jac_all, hess_all))
        # station rows: entry (r, b) of block c at index c R nv + b R + r
        r_idx = lay.row_index(cj[:, None, None], ck[:, None, None], np.arange(R)[None, None, :])  # c x 1 x R
        rows = np.broadcast_to(r_idx, (len(order), nv, R)).ravel()
        cols = np.broadcast_to(gv[:, :, None], (len(order), nv, R)).ravel()
        values = [jac_cat]
        if lay.epigraph:
            # row J^j - tau: the gradients of scenario j's station shares, and -1 at tau
            e0 = N * n * R + 3 * max(n - 1, 0)
            rows = np.concatenate([rows, np.repeat(e0 + cj, nv), e0 + np.arange(N)])
            cols = np.concatenate([cols, gv.ravel(), np.full(N, lay.nx - 1)])
            values += [grad_cat, ca.DM(-np.ones(N))]
        sp_j, A_j = _scatter(lay.ng, lay.nx, rows, cols)
        jac = ca.MX(sp_j, ca.mtimes(A_j, ca.vertcat(*values)))
        if n > 1:
            jac = jac + ca.vertcat(ca.MX(N * n * R, lay.nx), ca.jacobian(rate, x),
                                   ca.MX(N if lay.epigraph else 0, lay.nx))
        if lay.epigraph:
            grad_f = ca.DM(ca.Sparsity.triplet(lay.nx, 1, [lay.nx - 1], [0]), 1.0) + ca.gradient(smooth, x)
        else:
            sp_g, A_g = _scatter(lay.nx, 1, gv.ravel(), np.zeros(gv.size, dtype=np.int64))
            grad_f = ca.densify(ca.MX(sp_g, ca.mtimes(A_g, grad_cat))) + ca.gradient(smooth, x)
        # Hessian blocks: entry (a, b) of block c at index c nv^2 + b nv + a
        hr = np.broadcast_to(gv[:, None, :], (len(order), nv, nv)).ravel()   # row a varies fastest
        hc = np.broadcast_to(gv[:, :, None], (len(order), nv, nv)).ravel()
        sp_h, A_h = _scatter(lay.nx, lay.nx, hr, hc)
        hess = ca.MX(sp_h, ca.mtimes(A_h, hess_cat)) + lam_f * ca.hessian(smooth, x)[0]
        fns = derivative_functions(x, p, (f, grad_f), (g, jac), (lam_f, lam_g, hess))
        self._instances({"x": x, "p": p, "f": f, "g": g}, fns, options)

    # -- numbers of one problem ---------------------------------------------
    def params(self, problem: Problem, sharpness: float | None = None, tie_break: bool = False, **extra) -> np.ndarray:
        """The parameter vector of ``problem`` (its scenarios' soils included), at ``sharpness``."""
        soil = np.array([soil_values(sc.soil, self.key.soil_inputs) for sc in problem.robust.scenarios]).T
        return super().params(problem, sharpness, tie_break, soil=soil)

    def bounds(self, problem: Problem, backoff: dict[str, np.ndarray]):
        """(lbx, ubx, lbg, ubg); ``backoff`` per group: an array over stations, or scenarios x stations."""
        lay = self.layout
        n, N = lay.n, lay.scenarios
        blocks = [box_bounds(problem, lay, {g: (v[j] if np.ndim(v) == 2 else v) for g, v in backoff.items()})
                  for j in range(N)]
        lo_x = [np.broadcast_to(blocks[0][0][v], n) for v in lay.variables[:3]]
        hi_x = [np.broadcast_to(blocks[0][1][v], n) for v in lay.variables[:3]]
        for b in blocks:
            lo_x += [np.broadcast_to(b[0][v], n) for v in lay.sinkages]
            hi_x += [np.broadcast_to(b[1][v], n) for v in lay.sinkages]
        tail = [-np.inf] if lay.epigraph else []
        lbx = np.concatenate([np.vstack(lo_x).ravel(order="F"), tail])
        ubx = np.concatenate([np.vstack(hi_x).ravel(order="F"), [np.inf] if lay.epigraph else []])
        lbg = [np.vstack([np.broadcast_to(b[2][r], n) for r in lay.rows]).ravel(order="F") for b in blocks]
        ubg = [np.vstack([np.broadcast_to(b[3][r], n) for r in lay.rows]).ravel(order="F") for b in blocks]
        lo_r, hi_r = rate_bounds(problem)
        epi_lo, epi_hi = (np.full(N, -np.inf), np.zeros(N)) if lay.epigraph else (np.zeros(0), np.zeros(0))
        return lbx, ubx, np.concatenate(lbg + [lo_r, epi_lo]), np.concatenate(ubg + [hi_r, epi_hi])


@functools.lru_cache(maxsize=8)
def build_robust_nlp(key: RobustKey, options: tuple) -> RobustNLP:
    """The robust NLP of ``key`` (built once per structure and IPOPT options)."""
    return RobustNLP(key, options)


__all__ = ["NUMERIC_SOIL_FIELDS", "SWITCH_SOIL_FIELDS", "soil_inputs", "RobustLayout", "RobustKey", "robust_key",
           "RobustNLP", "build_robust_nlp", "nlp_options"]
