"""Benchmark: the robust schedule NLP's solve time against the number of soil scenarios N.

The problem is problems/robust-traction.yaml's (a 10 mm trench on Toyoura sand, traction margin 2 N)
with N scenarios: the spec's soil and N - 1 Latin-hypercube samples (k_phi +-30 %, n +-0.1,
phi +-2 deg, seed 1). For each N the robust NLP (planner.robust.nlp) is built once (timed apart)
and solved from the same start, the schedule the single-pass solver finds on the spec's soil alone,
as planner.robust.RobustSolver starts it (warm-start mode, zero multipliers), at the spec's sharpness;
each solve is repeated and the least time kept, for several draws of the scenarios (seeds). The
figures of merit are the solve time at N over the time at N = 1 and the time per IPOPT iteration
at N over N = 1's (the cost of the linear growth, without the iteration counts, which depend on
the draw).

Second measurement, the choice behind the NLP: the soil fields the scenarios differ in as inputs of
one set of station Functions (what the NLP does) against one set of station Functions per scenario
with the soil baked in: the build time of each and the time of one mapped Hessian evaluation over
all stations and scenarios.

Usage: python scripts/bench_robust.py [--scenarios 1 2 4 8] [--seeds 1 2 3 4 5] [--repeat 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from planner.problem import Robust
from planner.result import WarmStart
from planner.robust import RobustSolver
from planner.robust.nlp import build_robust_nlp, robust_key
from planner.robust.solver import schedule_rows
from planner.schedule import solve
from planner.schedule.nlp import _stage_derivatives, derivatives, nlp_options
from planner.schedule.stage import nlp_stage
from planner.spec import load_problem
from planner.spec.robust import sample_soils

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "problems" / "robust-traction.yaml"
SPREADS = {"k_phi": ("rel", 0.3), "sinkage_exponent": ("abs", 0.1), "friction_angle_deg": ("abs", 2.0)}


def with_scenarios(problem, n: int, seed: int = 1):
    """``problem`` with the spec's soil and ``n - 1`` sampled soils as its scenarios."""
    nominal = problem.robust.scenarios[0]
    samples = sample_soils(problem.soil, SPREADS, n - 1, seed) if n > 1 else []
    return dataclasses.replace(problem, robust=Robust((nominal, *samples), "worst"))


def timed(f, repeat: int):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def solve_from_nominal(p, u0, repeat: int):
    """(least time [s], run, build [s]) of the robust NLP of ``p`` from the schedule ``u0``, as RobustSolver starts."""
    t0 = time.perf_counter()
    nlp = build_robust_nlp(robust_key(p), nlp_options(p))
    build = time.perf_counter() - t0
    solver = RobustSolver(p)
    x0 = solver.initial_x(p, u0)
    pp, bnds = nlp.params(p, tie_break=True), nlp.bounds(p, {})
    near = WarmStart(list(x0), [0.0] * len(x0), [0.0] * len(bnds[2]), solver.key.tag)
    t, run = timed(lambda: nlp.run(x0, pp, bnds, near), repeat)
    return t, run, build, nlp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    base = load_problem(SPEC)
    u0 = schedule_rows(solve(base.nominal))
    print(f"robust NLP of problems/robust-traction.yaml ({base.n_stations} stations), worst and mean objective, from "
          f"the single-pass schedule on the spec's soil; scenario draws: seeds {', '.join(map(str, args.seeds))}")
    print("| objective | N | variables | rows | solve [s] (median over the draws) | iterations (min-max) "
          "| time per iteration [ms] | solve / solve at N = 1 (median, min-max) | per iteration / N = 1 |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for objective in ("worst", "mean"):
        one = None
        for n in args.scenarios:
            rows = []
            for seed in (args.seeds if n > 1 else args.seeds[:1]):
                p = with_scenarios(base, n, seed)
                p = dataclasses.replace(p, robust=dataclasses.replace(p.robust, objective=objective))
                t, run, _build, nlp = solve_from_nominal(p, u0, args.repeat)
                rows.append((t, run["iter"], run["ok"]))
            t = np.array([r[0] for r in rows])
            it = np.array([r[1] for r in rows])
            per = t / np.maximum(it, 1)
            if one is None:
                one = (float(np.median(t)), float(np.median(per)))
            ratio = t / one[0]
            print(f"| {objective} | {n} | {nlp.layout.nx} | {nlp.layout.ng} | {np.median(t):.3f} | {it.min()}-{it.max()} "
                  f"| {1e3 * np.median(per):.1f} | {np.median(ratio):.1f} ({ratio.min():.1f}-{ratio.max():.1f}) "
                  f"| {np.median(per) / one[1]:.1f} |" + ("" if all(r[2] for r in rows) else " (a run failed)"))
    n = max(args.scenarios)
    p = with_scenarios(base, n, args.seeds[0])
    key = robust_key(p)
    lay = key.layout
    nlp_stage.cache_clear()  # the builds timed from scratch
    t0 = time.perf_counter()
    _stage_derivatives.__wrapped__(key.stages[0], lay.rows)
    one = time.perf_counter() - t0
    nlp_stage.cache_clear()
    t0 = time.perf_counter()
    baked = [dataclasses.replace(key.stages[0], soil=sc.soil, soil_inputs=()) for sc in p.robust.scenarios]
    for stage in baked:
        _stage_derivatives.__wrapped__(stage, lay.rows)
    per = time.perf_counter() - t0
    m = base.n_stations
    rng = np.random.default_rng(0)
    X = np.vstack([rng.uniform(0.3, 0.6, (1, m)), rng.uniform(-0.2, 0.2, (1, m)), rng.uniform(0.2, 0.5, (1, m)),
                   rng.uniform(1.0, 1.5, (lay.nz, m))])
    T, W = np.zeros((lay.ny, m)), np.full(lay.ny, 1.0 / lay.ny)
    C, L = np.ones((2, m)), np.ones((len(lay.rows), m))
    par = derivatives(key.stages[0], lay.rows)["hess"].map(m * n)
    soils = np.repeat(np.array([[getattr(sc.soil, f) for f in key.soil_inputs] for sc in p.robust.scenarios]).T,
                      m, axis=1)
    tp, _ = timed(lambda: par(np.tile(X, n), np.tile(T, n), W, 0.03, np.tile(C, n), np.tile(L, n), 1.0, soils), 5)
    maps = [derivatives(s, lay.rows)["hess"].map(m) for s in baked]
    tb, _ = timed(lambda: [f(X, T, W, 0.03, C, L, 1.0) for f in maps], 5)
    print()
    print(f"station Functions for N = {n}: soil fields as inputs (one set) against one set per scenario")
    print("| | build [s] | mapped Hessian over all stations and scenarios [ms] |")
    print("|---|---:|---:|")
    print(f"| soil as inputs ({', '.join(key.soil_inputs)}) | {one:.2f} | {1e3 * tp:.2f} |")
    print(f"| one set per scenario, soil baked in | {per:.2f} | {1e3 * tb:.2f} |")


if __name__ == "__main__":
    main()
