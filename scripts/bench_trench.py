#!/usr/bin/env python
"""Benchmark the trench model: cross-sections per second, both readings, exact and smooth, batched.

Every rate is also given as a ratio to the baseline measured in the same run
(the exact model called once per cross-section through its casadi.Function),
so the numbers compare across machines. Usage:

    python scripts/bench_trench.py [--n 20000] [--grid 101] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dynamics.branching import EXACT, Ops  # noqa: E402
from dynamics.params import DEG  # noqa: E402
from dynamics.presets import soil, wheel  # noqa: E402
from dynamics.trench import TRENCH_MODELS, trench_function  # noqa: E402

SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")


def best_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="cross-sections per batch")
    ap.add_argument("--grid", type=int, default=101, help="lateral grid points per cross-section")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    n = args.n
    x = np.vstack([rng.uniform(0.005, 0.025, n), rng.uniform(-1, 0.95, n), rng.uniform(-90, 90, n) * DEG])
    grid = tuple(np.linspace(-0.15, 0.15, args.grid))

    rows = []
    n_single = min(n, 2000)
    base = None
    for model in TRENCH_MODELS:
        f_ex = trench_function(SOIL, WHEEL, grid, ops=EXACT, trench_model=model)

        def single():
            for i in range(n_single):
                f_ex(x[0, i], x[1, i], x[2, i])

        rate = n_single / best_time(single, args.repeat)
        base = base or rate  # the baseline: the default (reference) reading, exact, one call at a time
        rows.append((f"{model}: exact, one Function call per cross-section" + (" (baseline)" if rate == base else ""),
                     rate))
        for label, ops in (("exact", EXACT), ("smooth", Ops.smooth(1.0))):
            f = trench_function(SOIL, WHEEL, grid, ops=ops, trench_model=model)
            fm = f.map(n)
            rows.append((f"{model}: {label}, batched map({n})", n / best_time(lambda: fm(x[0], x[1], x[2]), args.repeat)))
            fmt = f.map(n, "thread", 2)
            rows.append((f"{model}: {label}, batched map({n}, thread, 2)",
                         n / best_time(lambda: fmt(x[0], x[1], x[2]), args.repeat)))
        # what the planner evaluates: the smooth profile and its Jacobian in (h0, s, beta)
        xs = ca.SX.sym("x", 3)
        f_sm = trench_function(SOIL, WHEEL, grid, ops=Ops.smooth(1.0), trench_model=model)
        z = f_sm(xs[0], xs[1], xs[2])[0]
        jac = ca.Function("jz", [xs], [z, ca.jacobian(z, xs)]).map(n)
        rows.append((f"{model}: smooth profile + Jacobian, batched map({n})",
                     n / best_time(lambda: jac(x), args.repeat)))

    print(f"trench cross-sections per second (grid of {args.grid} points, casadi {ca.__version__})")
    print("| variant | cross-sections / s | ratio to baseline |")
    print("|---|---|---|")
    for label, rate in rows:
        print(f"| {label} | {rate:,.0f} | {rate / base:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
