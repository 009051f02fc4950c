"""Benchmark of batch solving (planner.batch): parallel speed-up, Dask overhead, solver reuse, warm starts.

    python scripts/bench_batch.py [--stations 21] [--quick]

The sweep: problems/k10-rear.yaml with static loads, 4 soil friction angles x
10 target depths = 40 problems of 4 solver structures (the soil shapes the NLP,
the target is one of its parameters). Every number is a ratio within this run:

1. speed-up: wall time of the whole batch (worker start-up included) on 1 local
   worker over 2 local workers;
2. Dask overhead: the same 40 problems on a loopback LocalCluster of 2 worker
   processes; per problem, the time a worker stands idle between two problems
   (dispatch gap, from the records' start / end stamps) as a share of the mean
   problem time, against the local pool's; and the whole batch's wall time;
3. solver reuse: the 10 problems of one structure solved in this process with
   one built ScheduleSolver against a fresh build per problem (every planner
   lru_cache cleared first, so nothing built survives), and on a local worker
   that is replaced after every problem (a fresh process per problem, as a
   shell loop of ``trenchplan solve`` would do);
4. warm start: the 10 depths of one structure in order, each started from its
   neighbour's solution, against the default multi-start: time, iterations and
   the objective reached.

The load on the machine (other users) is printed with the numbers: the
speed-up needs two idle cores.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PHI = [30, 33, 36, 39]
#: Seconds from the call of run_batch to the first problem's start, by output folder (pool or cluster start-up).
STARTUP: dict[str, float] = {}
DEPTHS = [0.0060, 0.0065, 0.0070, 0.0075, 0.0080, 0.0085, 0.0090, 0.0095, 0.0100, 0.0105]


def sweep_text(stations: int, phi=PHI, depths=DEPTHS) -> str:
    return f"""sweep:
  name: bench
  base: {ROOT / 'problems' / 'k10-rear.yaml'}
  set:
    loads: static
    trench.stations: {stations}
  grid:
    soil.friction_angle_deg: {list(phi)}
    target.depth: {list(depths)}
"""


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def batch(sweep: Path, out: Path, **kw) -> tuple[float, list[dict]]:
    from planner.batch import run_batch

    t, t_unix = time.perf_counter(), time.time()
    rep = run_batch([sweep], out, force=True, progress=False, summary_plots=False, **kw)
    wall = time.perf_counter() - t
    starts = [r["started_at"] for r in rep.records if r.get("started_at")]
    STARTUP[str(out)] = (min(starts) - t_unix) if starts else float("nan")
    bad = [r for r in rep.records if r["status"] not in ("success", "infeasible")]
    if bad:
        print(f"  warning: {len(bad)} problem(s) ended {sorted({r['status'] for r in bad})}", file=sys.stderr)
    return wall, rep.records


def gaps(records: list[dict]) -> list[float]:
    """Idle time of each worker between the end of one problem and the start of its next [s]."""
    by: dict[str, list[dict]] = {}
    for r in records:
        by.setdefault(r["worker"], []).append(r)
    out = []
    for rs in by.values():
        rs.sort(key=lambda r: r["started_at"])
        out += [b["started_at"] - a["finished_at"] for a, b in zip(rs, rs[1:])]
    return out


def clear_planner_caches() -> None:
    """Forget every built CasADi Function and NLP of the planner (each lru_cache of its loaded modules)."""
    for name, mod in list(sys.modules.items()):
        if name.startswith("planner."):
            for v in vars(mod).values():
                if callable(getattr(v, "cache_clear", None)):
                    v.cache_clear()


def in_process(specs: list[Path]) -> dict:
    from planner.schedule import ScheduleSolver
    from planner.spec import load_problem

    problems = [load_problem(p) for p in specs]
    out: dict = {}
    # fresh build per problem
    t_fresh = []
    for p in problems:
        clear_planner_caches()
        t = time.perf_counter()
        ScheduleSolver(p).solve(p)
        t_fresh.append(time.perf_counter() - t)
    # one built solver for all
    clear_planner_caches()
    t = time.perf_counter()
    solver = ScheduleSolver(problems[0])
    build = time.perf_counter() - t
    t_reuse, cold = [], []
    for p in problems:
        t = time.perf_counter()
        cold.append(solver.solve(p))
        t_reuse.append(time.perf_counter() - t)
    # warm start from the neighbour (the previous depth)
    t_warm, warm = [], []
    prev = None
    for p in problems:
        t = time.perf_counter()
        r = solver.solve(p, warm_start=prev.warm_start if prev is not None and prev.success else None)
        t_warm.append(time.perf_counter() - t)
        warm.append(r)
        prev = r
    out.update(t_fresh=t_fresh, t_reuse=t_reuse, build=build, t_warm=t_warm, cold=cold, warm=warm)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stations", type=int, default=21, help="stations per problem (default 21)")
    ap.add_argument("--quick", action="store_true", help="2 x 4 problems instead of 4 x 10 (a smoke run)")
    args = ap.parse_args()
    phi, depths = (PHI[:2], DEPTHS[::3][:4]) if args.quick else (PHI, DEPTHS)
    n = len(phi) * len(depths)
    tmp = Path(tempfile.mkdtemp(prefix="bench_batch_"))
    sweep = tmp / "bench.yaml"
    sweep.write_text(sweep_text(args.stations, phi, depths))
    print(f"# bench_batch: {n} problems ({len(phi)} soils x {len(depths)} depths, {args.stations} stations); {load()}")

    t1, r1 = batch(sweep, tmp / "w1", workers=1)
    print(f"local pool, 1 worker : {t1:7.2f} s   ({load()})")
    t2, r2 = batch(sweep, tmp / "w2", workers=2)
    print(f"local pool, 2 workers: {t2:7.2f} s   speed-up {t1 / t2:.2f}x   ({load()})")
    cpu1, cpu2 = sum(r["cpu_time_s"] for r in r1), sum(r["cpu_time_s"] for r in r2)
    lanes2 = {}
    for r in r2:
        lanes2[r["worker"]] = lanes2.get(r["worker"], 0.0) + r["cpu_time_s"]
    su1, su2 = STARTUP[str(tmp / "w1")], STARTUP[str(tmp / "w2")]
    print(f"  CPU time of the problems: {cpu1:.1f} s (1 worker), {cpu2:.1f} s (2 workers; busiest worker "
          f"{max(lanes2.values()):.1f} s); wall time in the workers {sum(r['wall_time_s'] for r in r1):.1f} s, "
          f"{sum(r['wall_time_s'] for r in r2):.1f} s")
    print(f"  projection for 2 idle cores (start-up + CPU time of the busiest worker): "
          f"{(su1 + cpu1) / (su2 + max(lanes2.values())):.2f}x")
    built1, built2 = sum(r["solver_built"] for r in r1), sum(r["solver_built"] for r in r2)
    print(f"  solvers built: {built1} (1 worker), {built2} (2 workers) for {len(phi)} structures")

    try:
        import distributed  # noqa: F401
        have_dask = True
    except ImportError:
        have_dask = False
    if have_dask:
        td, rd = batch(sweep, tmp / "dask", workers=2, dask_local=True)
        mean_local = statistics.mean(r["wall_time_s"] for r in r2)
        mean_dask = statistics.mean(r["wall_time_s"] for r in rd)
        g_local, g_dask = statistics.mean(gaps(r2)), statistics.mean(gaps(rd))
        print(f"dask LocalCluster, 2 : {td:7.2f} s   whole batch {100 * (td / t2 - 1):+.1f} % vs local pool "
              f"(cluster start-up included)   ({load()})")
        su_l, su_d = STARTUP[str(tmp / "w2")], STARTUP[str(tmp / "dask")]
        print(f"  start-up to the first problem: local {su_l:.2f} s, dask {su_d:.2f} s; after it: local "
              f"{t2 - su_l:.2f} s, dask {td - su_d:.2f} s ({100 * ((td - su_d) / (t2 - su_l) - 1):+.1f} %)")
        print(f"  dispatch gap per problem: local {1e3 * g_local:.1f} ms ({100 * g_local / mean_local:.2f} % of the "
              f"mean problem, {mean_local:.3f} s), dask {1e3 * g_dask:.1f} ms ({100 * g_dask / mean_dask:.2f} % of "
              f"{mean_dask:.3f} s)")
        same = all(a["status"] == b["status"] and abs(a["objective"] - b["objective"]) <= 1e-6 * max(1, abs(a["objective"]))
                   for a, b in zip(r2, rd) if a["objective"] is not None)
        print(f"  same objectives as the local pool: {same}")

    # reuse: one structure (the first soil)
    specs = sorted((tmp / "w1").glob("bench-*/spec.yaml"))[:len(depths)]
    ip = in_process(specs)
    fresh, reuse = sum(ip["t_fresh"]), sum(ip["t_reuse"]) + ip["build"]
    print(f"reuse, in process ({len(specs)} problems of one structure): fresh build each {fresh:.2f} s, one built "
          f"solver {reuse:.2f} s (build {ip['build']:.2f} s): gain {fresh / reuse:.2f}x")
    sub = tmp / "one.yaml"
    sub.write_text(sweep_text(args.stations, phi[:1], depths))
    tf, _ = batch(sub, tmp / "fresh", workers=1, max_tasks=1)
    tr, _ = batch(sub, tmp / "reuse", workers=1)
    print(f"reuse, local worker: a fresh process per problem {tf:.2f} s, one worker {tr:.2f} s: gain {tf / tr:.2f}x")

    cold, warm = ip["cold"], ip["warm"]
    it_c, it_w = sum(r.solver.iterations for r in cold), sum(r.solver.iterations for r in warm)
    dobj = max(abs(w.solver.objective - c.solver.objective) / max(abs(c.solver.objective), 1e-12)
               for c, w in zip(cold, warm))
    worse = sum(w.solver.objective > c.solver.objective * (1 + 1e-6) + 1e-9 for c, w in zip(cold, warm))
    print(f"warm start from the neighbour depth: {sum(ip['t_warm']):.2f} s vs {sum(ip['t_reuse']):.2f} s multi-start "
          f"({sum(ip['t_reuse']) / sum(ip['t_warm']):.2f}x), iterations {it_w} vs {it_c}; objective: largest "
          f"relative difference {dobj:.2e}, worse in {worse} of {len(cold)}; status "
          f"{sum(w.success for w in warm)}/{len(warm)} vs {sum(c.success for c in cold)}/{len(cold)} success")
    print(f"# {load()}")
    return 0


if __name__ == "__main__":  # the guard matters: the workers are spawned
    sys.exit(main())
