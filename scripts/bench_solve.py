"""Benchmark: the schedule NLP against a brute-force grid search, plus a 100-station solve.

Brute force (the baseline): every station picks (s_t, beta_t, s_d) from a
regular grid inside the bounds; a dynamic programme over the stations finds
the grid schedule of least objective that meets every constraint -- the same
objective (profile mismatch, rate smoothness, energy) and the same constraints
(traction, lateral, torque, sinkage per station; rate limits between
stations), evaluated on the same smooth models the NLP sees (the
:mod:`planner.stage` Functions, sinkages from the loads). Both schedules are
then scored by :func:`planner.schedule.schedule_objective` on the smooth model
(what both optimised) and on the exact model (what the verifier checks).

Times are wall-clock in this process. Both methods run once untimed first (the
first calls create the mapped casadi Functions); the NLP structure build is
reported separately. The NLP is then timed on a cold solve (multi-start, no
warm start) including the exact verification; the ratio brute / NLP is the
figure of merit.

Usage: python scripts/bench_solve.py [--stations 10] [--grid 21 19 7] [--out docs/solver.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

from dynamics import presets
from dynamics.params import DEG
from planner import targets
from planner.problem import Constraints, Interval, Problem, SolverOptions, Weights
from planner.schedule import ScheduleSolver, grid_evaluation, schedule_objective, station_objective, station_penalty
from planner.verify import verify


def bench_problems(n: int) -> list[Problem]:
    """Three problems a user would pose (K10 mini rover, Earth gravity)."""
    rover = presets.rover("k10-mini")
    x = tuple(np.linspace(0.0, 0.3, n))
    y = targets.lateral_grid(rover.wheel)
    common = dict(rover=rover, stations=x, speed=0.03, solver=SolverOptions(multistart=4))
    beta = Interval(0.0, 90 * DEG)
    return [
        Problem(name="v-trench-rear", soil=presets.soil("toyoura"), trenching_wheel="rear-left",
                target=targets.depth_width_target(y, x, depth=0.012, width=0.07),
                constraints=Constraints(traction_margin=0.5, slip_angle_t=beta), **common),
        Problem(name="cable-one-side", soil=presets.soil("toyoura"), trenching_wheel="rear-right",
                target=targets.one_side_target(y, x, depth=0.010, width=0.06, pile_side="right"),
                constraints=Constraints(traction_margin=0.5, slip_angle_t=beta), **common),
        Problem(name="depth-ramp-lunar", soil=presets.soil("lunar"), trenching_wheel="rear-left",
                target=targets.ramp_target(y, x, depth_start=0.006, depth_end=0.012, width=0.07),
                constraints=Constraints(traction_margin=0.1, slip_angle_t=beta, rate_slip_angle_t=60 * DEG,
                                        rate_slip_ratio_t=1.0),
                weights=Weights(profile=1.0, smoothness=1e-2, energy=1e-3), **common),
    ]


def brute_force(problem: Problem, n_s: int, n_beta: int, n_d: int) -> tuple[np.ndarray, float]:
    """Grid dynamic programme; returns (3 x n schedule, DP objective)."""
    c = problem.constraints
    s = np.linspace(max(c.slip_ratio_t.lo, -1.0), min(c.slip_ratio_t.hi, 0.95), n_s)
    b = np.linspace(c.slip_angle_t.lo, c.slip_angle_t.hi, n_beta)
    d = np.linspace(c.slip_ratio_d.lo, min(c.slip_ratio_d.hi, 0.95), n_d)
    S, B, D = np.meshgrid(s, b, d, indexing="ij")
    grid = np.vstack([S.ravel(), B.ravel(), D.ravel()])
    ev = grid_evaluation(problem, grid, exact=False)
    local = station_objective(problem, ev)                              # n x G
    feasible = station_penalty(problem, ev) <= 0
    local = np.where(feasible[None, :], local, np.inf)
    n = problem.n_stations
    if n == 1:
        j = int(np.argmin(local[0]))
        return grid[:, [j]], float(local[0, j])
    dt = np.diff(problem.t)
    T = dt.sum()
    limits = np.array([c.rate_slip_ratio_t, c.rate_slip_angle_t, c.rate_slip_ratio_d])
    ws = problem.weights.smoothness
    cost = local[0].copy()
    back = np.zeros((n, grid.shape[1]), dtype=np.int32)
    for k in range(1, n):
        delta = grid[:, None, :] - grid[:, :, None]                     # 3 x G(prev) x G(next)
        trans = ws * np.sum(delta**2, axis=0) / dt[k - 1] / T
        ok = np.all(np.abs(delta) <= (limits * dt[k - 1])[:, None, None] + 1e-12, axis=0)
        total = np.where(ok, cost[:, None] + trans, np.inf)             # prev x next
        back[k] = np.argmin(total, axis=0)
        cost = total[back[k], np.arange(grid.shape[1])] + local[k]
    j = int(np.argmin(cost))
    best = float(cost[j])
    path = [j]
    for k in range(n - 1, 0, -1):
        j = int(back[k, j])
        path.append(j)
    return grid[:, path[::-1]], best


def run(n: int, grid: tuple[int, int, int]) -> list[dict]:
    rows = []
    for pr in bench_problems(n):
        t0 = time.perf_counter()
        solver = ScheduleSolver(pr)
        build = time.perf_counter() - t0
        solver.solve(pr)                        # warm-up: first calls create the mapped Functions
        t0 = time.perf_counter()
        res = solver.solve(pr)                  # timed: a cold solve (no warm start) of a built structure
        t_nlp = time.perf_counter() - t0
        u_nlp = np.vstack([res.column("s_t"), res.column("beta_t_deg") * DEG, res.column("s_d")])
        brute_force(pr, 3, 3, 2)                # warm-up of the same Functions
        t0 = time.perf_counter()
        u_bf, j_dp = brute_force(pr, *grid)
        t_bf = time.perf_counter() - t0
        rep = verify(pr, *u_bf) if np.all(np.isfinite(u_bf)) else None
        rows.append({
            "name": pr.name, "status": res.status, "build": build, "t_nlp": t_nlp, "t_bf": t_bf,
            "j_nlp": schedule_objective(pr, *u_nlp)["objective"], "j_bf": schedule_objective(pr, *u_bf)["objective"],
            "jx_nlp": schedule_objective(pr, *u_nlp, exact=True)["objective"],
            "jx_bf": schedule_objective(pr, *u_bf, exact=True)["objective"],
            "bf_verified": "yes" if rep is not None and rep.passed else "no",
            "runs": res.solver.multistart_runs, "iters": res.solver.iterations,
        })
        print(f"{pr.name}: NLP {rows[-1]['j_nlp']:.5g} in {t_nlp:.3f} s [{res.status}] | brute force "
              f"{rows[-1]['j_bf']:.5g} in {t_bf:.2f} s | ratio {t_bf / t_nlp:.1f}x", flush=True)
    return rows


def run_long(n: int = 100, which: int = 2) -> dict:
    pr = bench_problems(n)[which]
    t0 = time.perf_counter()
    solver = ScheduleSolver(pr)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.solve(pr)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = solver.solve(pr)
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    res2 = solver.solve(pr, warm_start=res.warm_start)
    warm = time.perf_counter() - t0
    single = dataclasses.replace(pr, solver=SolverOptions(multistart=1))
    solver1 = ScheduleSolver(single)
    solver1.solve(single)
    t0 = time.perf_counter()
    res1 = solver1.solve(single)
    one = time.perf_counter() - t0
    out = {"name": pr.name, "n": n, "build": build, "first": first, "cold": cold, "warm": warm, "single_start": one, "status": res.status,
           "status_warm": res2.status, "iters": res.solver.iterations, "iters_warm": res2.solver.iterations,
           "runs": res.solver.multistart_runs, "ipopt_single": res1.solver.wall_time, "status_single": res1.status}
    print(f"{n} stations {pr.name}: build {build:.2f} s, cold solve {cold:.3f} s ({res.solver.multistart_runs} starts, "
          f"{res.status}), one start {one:.3f} s, warm re-solve {warm:.3f} s ({res2.status})", flush=True)
    return out


def markdown(rows: list[dict], long: dict, n: int, grid) -> str:
    lines = [
        "Objectives are J of the NLP (smooth models, as both methods optimise it) and, in the 'exact' "
        "columns, the same J on the exact models; the brute force is a dynamic programme over the grid "
        "with the same objective, rate limits and station constraints (its optimum equals "
        "`schedule_objective` of its schedule).",
        "",
        f"### Benchmark (`python scripts/bench_solve.py`, {n} stations, brute-force grid "
        f"{grid[0]} s_t x {grid[1]} beta_t x {grid[2]} s_d = {grid[0] * grid[1] * grid[2]} points per station)",
        "",
        "| problem | NLP status | NLP objective | brute-force objective | NLP exact | brute exact | NLP time [s] "
        "| brute time [s] | ratio | NLP starts / iterations | NLP build [s] | brute schedule verified |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['name']} | {r['status']} | {r['j_nlp']:.5g} | {r['j_bf']:.5g} | {r['jx_nlp']:.5g} | "
                     f"{r['jx_bf']:.5g} | {r['t_nlp']:.3f} | {r['t_bf']:.2f} | {r['t_bf'] / r['t_nlp']:.0f}x | "
                     f"{r['runs']} / {r['iters']} | {r['build']:.2f} | {r['bf_verified']} |")
    lines += ["", "| 100-station problem | status | build [s] | first solve [s] | cold solve [s] (starts) "
              "| single start [s] | warm re-solve [s] (iterations) |", "|---|---|---|---|---|---|---|"]
    for lg in long:
        lines.append(f"| {lg['name']} x {lg['n']} | {lg['status']} | {lg['build']:.2f} | {lg['first']:.3f} | "
                     f"{lg['cold']:.3f} ({lg['runs']}) | {lg['single_start']:.3f} | {lg['warm']:.3f} "
                     f"({lg['iters_warm']}) |")
    lines += ["", "Build: the NLP structure (the per-station derivative Functions are shared by every n and "
              "were built by the first 10-station problem). First solve: includes creating the mapped "
              "Functions of the grid evaluation. Solve times include the exact-grid multi-start selection, "
              "the anchor-station NLPs and the exact verification.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stations", type=int, default=10)
    ap.add_argument("--grid", type=int, nargs=3, default=(21, 19, 7), metavar=("S", "BETA", "SD"))
    ap.add_argument("--long", type=int, default=100, help="stations of the long solve")
    ap.add_argument("--out", default=None, help="put the markdown table into this file (between markers)")
    a = ap.parse_args(argv)
    rows = run(a.stations, tuple(a.grid))
    long = [run_long(a.long, 0), run_long(a.long, 2)]
    md = markdown(rows, long, a.stations, tuple(a.grid))
    print(md)
    if a.out:
        write_section(a.out, md)
    return 0


START, END = "<!-- bench_solve:start -->", "<!-- bench_solve:end -->"


def write_section(path: str, md: str) -> None:
    """Replace the benchmark section of ``path`` (between the markers), or write the file."""
    from pathlib import Path

    from planner.io import atomic_write_text

    block = f"{START}\n{md}\n{END}"
    p = Path(path)
    text = p.read_text() if p.exists() else ""
    if START in text and END in text:
        text = text[:text.index(START)] + block + text[text.index(END) + len(END):]
    else:
        text = (text.rstrip() + "\n\n" if text else "") + block + "\n"
    atomic_write_text(p, text)


if __name__ == "__main__":
    sys.exit(main())
