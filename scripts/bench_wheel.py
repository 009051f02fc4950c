#!/usr/bin/env python3
"""Benchmark and accuracy table of the wheel models (issue 2, items 5-6).

Speed: wheel states per second on a batch of random valid states (default
10^5) for the closed form (casadi Function.map in the virtual machine, and
JIT-compiled C), the reference model, and a plain per-state Python loop over
the same closed-form Function (the baseline of the ratios). One process, one
thread (OMP_NUM_THREADS=1; serial maps), so the rates are per core.

Accuracy (``--accuracy``): closed form against reference over the issue's
grid (s in {-1, -0.5, 0, 0.2, 0.5, 0.8, 0.9}, beta in {0, 15, ..., 90} deg,
loads {5, 10, 20, 50} N) for every soil preset, as a markdown table.

    python scripts/bench_wheel.py [--states 100000] [--soil icra2019] [--accuracy]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from dynamics.branching import EXACT, Ops  # noqa: E402
from dynamics.presets import SOILS, soil, wheel  # noqa: E402
from dynamics.wheel import WHEEL_OUTPUTS, evaluate_wheel, wheel_function  # noqa: E402

JIT_OPTIONS = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"], "verbose": False}}


def random_states(n: int, given: str, wheel_, rng) -> np.ndarray:
    """(3, n) inputs: sinkage [m] or load [N], slip ratio, slip angle [rad]."""
    first = rng.uniform(0.05, 0.6, n) * wheel_.radius if given == "sinkage" else rng.uniform(5, 50, n)
    return np.vstack([first, rng.uniform(-1, 0.95, n), rng.uniform(-np.pi / 2, np.pi / 2, n)])


def jit_compiled(f: ca.Function) -> ca.Function:
    """The same function, JIT-compiled to C (gcc) -- same expression graph."""
    x = [ca.SX.sym(n) for n in f.name_in()]
    return ca.Function(f.name() + "_jit", x, f(*x), f.name_in(), f.name_out(),
                       {**JIT_OPTIONS, "allow_duplicate_io_names": True})


def rate(call, n: int, repeat: int = 3) -> float:
    """Best states per second over ``repeat`` runs of call() evaluating n states."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t)
    return n / best


def bench(soil_name: str, n: int, given: str, ops: Ops, seed: int = 0) -> list[tuple[str, float]]:
    s, w = soil(soil_name), wheel("k10-mini")
    x = random_states(n, given, w, np.random.default_rng(seed))
    cf = wheel_function(s, w, given=given, ops=ops)
    ref = wheel_function(s, w, given=given, ops=ops, model="reference")
    n_loop, n_ref = min(n, 3000), min(n, 10000)
    rows = []
    loop = lambda: [cf(*x[:, i]) for i in range(n_loop)]  # noqa: E731
    rows.append(("closed form, Python loop over Function", rate(loop, n_loop)))
    mapped = cf.map(n)
    rows.append(("closed form, Function.map (VM)", rate(lambda: mapped(*x), n)))
    t = time.perf_counter()
    jitted = jit_compiled(cf).map(n)
    compile_s = time.perf_counter() - t
    rows.append((f"closed form, Function.map, JIT C (compile {compile_s:.1f} s)", rate(lambda: jitted(*x), n)))
    ref_mapped = ref.map(n_ref)
    rows.append((f"reference, Function.map (VM), {n_ref} states", rate(lambda: ref_mapped(*x[:, :n_ref]), n_ref, 1)))
    return rows


def print_bench(args) -> None:
    for given in ("sinkage", "load"):
        for label, ops in (("exact", EXACT), ("smooth", Ops.smooth(1.0))):
            rows = bench(args.soil, args.states, given, ops)
            base = rows[0][1]
            print(f"\n### given {given}, {label} variant, soil {args.soil}, {args.states} states\n")
            print("| evaluation | states/s | ratio to Python loop |")
            print("|---|---:|---:|")
            for name, r in rows:
                print(f"| {name} | {r:,.0f} | {r / base:,.1f} |")


def accuracy_rows():
    w = wheel("k10-mini")
    s, b, load = (a.ravel() for a in np.meshgrid([-1, -0.5, 0, 0.2, 0.5, 0.8, 0.9], np.radians(np.arange(0, 91, 15)),
                                                  [5.0, 10.0, 20.0, 50.0], indexing="ij"))
    z = np.linspace(0.02, 1.0, 50) * w.radius
    for name, soil_ in SOILS.items():
        cf = evaluate_wheel(soil_, w, slip_ratio=s, slip_angle=b, load=load)
        ref = evaluate_wheel(soil_, w, slip_ratio=s, slip_angle=b, load=load, model="reference")
        ref_at_cf = evaluate_wheel(soil_, w, slip_ratio=s, slip_angle=b, sinkage=cf["sinkage"], model="reference")
        fz_max = evaluate_wheel(soil_, w, slip_ratio=s[:, None], slip_angle=b[:, None], sinkage=z[None, :],
                                model="reference")["Fz"].max(axis=1)
        ok = fz_max >= load
        err = {k: np.abs(cf[k] - ref[k])[ok] for k in WHEEL_OUTPUTS}
        rel = {k: (err[k] / np.maximum(np.abs(ref[k][ok]), 1e-12)) for k in WHEEL_OUTPUTS}
        yield dict(
            name=name, ok=int(ok.sum()), total=ok.size,
            sinkage=rel["sinkage"].max(), balance=(np.abs(ref_at_cf["Fz"] - load) / load)[ok].max(),
            **{f"{k}_abs": err[k].max() for k in ("Fx", "Fy", "torque", "bulldozing")},
            **{f"{k}_ratio": (err[k] / np.maximum(0.1 * np.abs(ref[k][ok]), 0.2)).max() for k in ("Fx", "Fy")},
            torque_ratio=(err["torque"] / np.maximum(0.1 * np.abs(ref["torque"][ok]), 0.2 * w.radius)).max(),
            ref_residual=(np.abs(ref["Fz"] - load) / load)[ok].max(),
        )


def print_accuracy() -> None:
    print("| soil | states carried | sinkage rel. | Fz balance | Fx abs [N] | Fy abs [N] | T abs [N m] "
          "| bulldozing abs [N] | worst err / issue bound (Fx, Fy, T) | reference |Fz-W|/W |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in accuracy_rows():
        print(f"| {r['name']} | {r['ok']}/{r['total']} | {r['sinkage']:.2%} | {r['balance']:.2%} | "
              f"{r['Fx_abs']:.3f} | {r['Fy_abs']:.3f} | {r['torque_abs']:.4f} | {r['bulldozing_abs']:.4f} | "
              f"{r['Fx_ratio']:.3f}, {r['Fy_ratio']:.3f}, {r['torque_ratio']:.3f} | {r['ref_residual']:.1e} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--states", type=int, default=100_000)
    p.add_argument("--soil", default="icra2019", choices=sorted(SOILS))
    p.add_argument("--accuracy", action="store_true", help="print the closed-form vs reference table instead")
    args = p.parse_args()
    if args.accuracy:
        print_accuracy()
    else:
        print_bench(args)


if __name__ == "__main__":
    main()
