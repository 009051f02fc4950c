"""Benchmark: the schedule NLP against a brute-force grid search and a plain Opti build; cost growth.

Brute force (the baseline): every station picks (s_t, beta_t, s_d) from a
regular grid inside the bounds; a dynamic programme over the stations finds
the grid schedule of least objective that meets every constraint -- the same
objective (profile mismatch, rate smoothness, energy) and the same constraints
(traction, lateral, torque, sinkage per station; rate limits between
stations), evaluated on the same smooth models the NLP sees (the
:mod:`planner.schedule.stage` Functions, sinkages from the loads). Both schedules are
then scored by :func:`planner.schedule.schedule_objective` on the smooth model
(what both optimised) and on the exact model (what the verifier checks).

Times are wall-clock in this process. Both methods run once untimed first (the
first calls create the mapped casadi Functions); the NLP structure build is
reported separately. The NLP is then timed on a cold solve (multi-start, no
warm start) including the exact verification; the ratio brute / NLP is the
figure of merit.

Second anchor: the same NLP written the plain way (:func:`opti_solve`: casadi.Opti,
one station call per station, Opti's own derivatives) solved from the same
start with the same IPOPT options, against the library's build with mapped
per-station derivatives. Ramp: problems/depth-ramp.yaml at ``--long``
stations against the same spec with a constant target, with ``solver.compile`` off and on
(station derivatives by the SX virtual machine / compiled C; the compile time reported apart). Growth: build, cold
and warm solve times at ``--growth`` stations with the fitted exponent k of
time ~ n^k. The machine is shared: compare ratios measured in the same run,
and iteration counts (deterministic).

Usage: python scripts/bench_solve.py [--stations 10] [--grid 21 19 7] [--growth 10 30 100 300 1000]
       [--out docs/solver.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

from dynamics import presets
from dynamics.params import DEG
from planner.spec import targets
from planner.problem import Constraints, Interval, Problem, SolverOptions, Weights
from planner.schedule.grid_search import grid_search
from planner.schedule.nlp import NLP, ipopt_options, nlp_options, smoothness, station_function, structure_key
from planner.schedule import ScheduleSolver, schedule_objective
from planner.schedule.starts import initial_x
from planner.schedule.verify import verify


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
                target=targets.depth_ramp_target(y, x, depth_start=0.006, depth_end=0.012, width=0.07),
                constraints=Constraints(traction_margin=0.1, slip_angle_t=beta, rate_slip_angle_t=60 * DEG,
                                        rate_slip_ratio_t=1.0),
                weights=Weights(profile=1.0, smoothness=1e-2, energy=1e-3), **common),
    ]


def brute_force(problem: Problem, n_s: int, n_beta: int, n_d: int) -> tuple[np.ndarray, float]:
    """Grid dynamic programme on the smooth models (planner.schedule.grid_search); returns (3 x n schedule, DP objective)."""
    g = grid_search(problem, (n_s, n_beta, n_d), exact=False)
    return g.u, g.objective


def opti_solve(problem: Problem, x0: np.ndarray) -> dict:
    """The same NLP written the plain way: casadi.Opti, one symbolic stage call per station.

    Same variables (scaled sinkages), objective, rows, bounds and IPOPT options
    (cold runs) as :class:`planner.schedule.nlp.NLP`, but no mapped derivative
    Functions: Opti differentiates the n station calls itself (MX, expanded
    by nothing). Returns build and solve times [s], iterations and the objective.
    """
    solver = ScheduleSolver(problem)
    nlp, key = solver.nlp, solver.key
    lay = nlp.layout
    t0 = time.perf_counter()
    n, nv = lay.n, lay.nv
    P = lay.split(ca.DM(nlp.params(problem)))
    lbx, ubx, lbg, ubg = nlp.bounds(problem, {})
    w = problem.weights
    opti = ca.Opti()
    X = opti.variable(nv, n)
    stage = station_function(key)
    f = w.smoothness * smoothness(X, P["dt"], n)
    rows = []
    for k in range(n):
        coef = ca.vertcat(w.profile / n, w.energy * P["dxw"][k] / problem.speed)
        fk, gk = stage(X[:, k], P["target"][:, k], P["w"], P["speed"], coef, P["sharpness"])
        f = f + fk
        rows.append(gk)
    g = ca.vertcat(*rows, ca.vec(X[:3, 1:] - X[:3, :-1])) if n > 1 else ca.vertcat(*rows)
    opti.minimize(f)
    x = ca.vec(X)
    opti.subject_to(opti.bounded(lbx, x, ubx))
    opti.subject_to(opti.bounded(lbg, g, ubg))
    opti.set_initial(x, np.clip(x0, lbx, ubx))
    opti.solver("ipopt", {"print_time": False, "record_time": True, "detect_simple_bounds": True},
                {k.split(".", 1)[1]: v for k, v in ipopt_options(nlp_options(problem)).items()})
    sol = opti.solve_limited()
    build_solve = time.perf_counter() - t0
    st = opti.stats()
    t_solve = st.get("t_wall_total", math.nan)
    return {"build": build_solve - t_solve, "solve": t_solve, "iters": int(st["iter_count"]),
            "status": st["return_status"], "f": float(sol.value(f))}


def structured_solve(problem: Problem, x0: np.ndarray) -> dict:
    """The library's NLP (mapped per-station derivatives) from x0 with the same cold IPOPT options."""
    t0 = time.perf_counter()
    nlp = NLP(structure_key(problem), nlp_options(problem))        # a fresh build (the stage Functions are shared)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = nlp.run(x0, nlp.params(problem), nlp.bounds(problem, {}))
    return {"build": build, "solve": time.perf_counter() - t0, "iters": r["iter"], "status": r["status"], "f": r["f"]}


def anchor_x0(problem: Problem) -> np.ndarray:
    """The full NLP's start the solver would use (the anchor multi-start's schedule)."""
    solver = ScheduleSolver(problem)
    starts, _anchored, _runs, _cert = solver._starts(problem, False)
    return initial_x(problem, solver.nlp.layout, starts[0])


def run_opti(ns=(10, 30, 100), which: int = 2) -> list[dict]:
    """Structured NLP against the plain Opti build, same start and options; times measured back to back."""
    out = []
    for n in ns:
        pr = bench_problems(n)[which]
        x0 = anchor_x0(pr)
        a = structured_solve(pr, x0)
        b = opti_solve(pr, x0)
        out.append({"name": pr.name, "n": n, "nlp": a, "opti": b})
        print(f"{pr.name} x {n}: structured build {a['build']:.2f} s, solve {a['solve']:.3f} s ({a['iters']} it, "
              f"f {a['f']:.6g}) | Opti build {b['build']:.2f} s, solve {b['solve']:.3f} s ({b['iters']} it, "
              f"f {b['f']:.6g}) | solve ratio {b['solve'] / a['solve']:.1f}x", flush=True)
    return out


def ramp_problems(n: int) -> list[Problem]:
    """problems/depth-ramp.yaml at n stations, and the same spec with a constant 12 mm target (issue 12)."""
    from planner.spec import load_problem

    pr = load_problem(Path(__file__).resolve().parents[1] / "problems" / "depth-ramp.yaml")
    x = tuple(np.linspace(pr.stations[0], pr.stations[-1], n))
    y = np.asarray(pr.target.y)
    ramp = targets.depth_ramp_target(y, x, depth_start=0.006, depth_end=0.012, width=0.05, bottom_width=0.02,
                               x_start=0.2, x_end=0.8)
    const = targets.depth_width_target(y, x, depth=0.012, width=0.05, bottom_width=0.02)
    return [dataclasses.replace(pr, name="depth-ramp", stations=x, target=ramp),
            dataclasses.replace(pr, name="depth-ramp, constant 12 mm", stations=x, target=const)]


def compile_times(problem: Problem) -> dict:
    """Seconds to compile the station derivative Functions of ``problem``'s structure into a fresh cache
    (``cold``) and to load them from it again (``warm``: code generation and hashing, no compiler)."""
    import tempfile

    from planner.schedule.compiled import compile_all
    from planner.schedule.nlp import station_derivatives

    fns = station_derivatives(structure_key(problem))
    with tempfile.TemporaryDirectory() as tmp:
        out = {}
        for run in ("cold", "warm"):
            t0 = time.perf_counter()
            got = compile_all(fns, Path(tmp), reverse=("value",))
            out[run] = time.perf_counter() - t0
        out["compiled"] = all(f.class_name() == "External" for f in got.values())
    return out


def run_ramp(n: int = 100, repeats: int = 1, compile: tuple[bool, ...] = (False, True)) -> list[dict]:
    """Ramp against constant target, same spec otherwise: cold solves of a built structure, back to back.

    ``compile``: the settings of ``solver.compile`` measured (station derivatives as SX / compiled C;
    the compiled libraries built and cached before the timed solves). ``repeats`` > 1 alternates all
    the solves that many times; each row keeps all its times (the iteration counts are deterministic).
    """
    probs = [dataclasses.replace(pr, solver=dataclasses.replace(pr.solver, compile=c))
             for c in compile for pr in ramp_problems(n)]
    solvers = [ScheduleSolver(pr) for pr in probs]
    for pr, solver in zip(probs, solvers):
        solver.solve(pr)                        # warm-up
    out = [{"name": pr.name, "n": n, "compile": pr.solver.compile, "times": []} for pr in probs]
    for _ in range(max(repeats, 1)):
        for pr, solver, row in zip(probs, solvers, out):
            t0 = time.perf_counter()
            res = solver.solve(pr)
            row["times"].append(time.perf_counter() - t0)
            st = res.solver
            row.update(t=min(row["times"]), iters=st.iterations, one_station=st.iterations_one_station,
                       full=st.iterations_full, refinement=st.iterations_refinement, status=res.status,
                       exact=st.exact_objective, sharpness=st.sharpness)
            print(f"{pr.name} x {n}, compile {'on' if pr.solver.compile else 'off'}: {row['times'][-1]:.3f} s, "
                  f"{st.iterations} iterations ({st.iterations_one_station} one-station + {st.iterations_full} full + "
                  f"{st.iterations_refinement} refinement), exact objective {st.exact_objective:.14g} ({res.status})",
                  flush=True)
    if True in compile:
        ct = compile_times(probs[0])
        for row in out:
            row["compile_time"] = ct
        print(f"compile: {ct['cold']:.2f} s into an empty cache, {ct['warm']:.2f} s from the cache"
              + ("" if ct["compiled"] else " (FELL BACK to the SX functions)"), flush=True)
    return out


def ramp_ratios(rows: list[dict], compile: bool = False) -> list[float]:
    """Ramp / constant time of each back-to-back repetition (rows of one ``compile`` setting)."""
    ramp, const = [r for r in rows if r.get("compile", False) == compile]
    return [a / b for a, b in zip(ramp["times"], const["times"])]


def markdown_ramp(rows: list[dict]) -> str:
    lines = ["### Ramp against constant target (problems/depth-ramp.yaml at "
             f"{rows[0]['n']} stations; cold solves back to back)", "",
             "| target | solver.compile | status | time [s] (repetitions) | IPOPT iterations: all (one-station + full + "
             "refinement) | exact objective | sharpness returned |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        times = ", ".join(f"{t:.3f}" for t in r["times"])
        lines.append(f"| {r['name']} | {'on' if r['compile'] else 'off'} | {r['status']} | {times} | {r['iters']} "
                     f"({r['one_station']} + {r['full']} + {r['refinement']}) | {r['exact']:.14g} | "
                     f"{r['sharpness']:g} |")
    lines.append("")
    for c in sorted({r["compile"] for r in rows}):
        ratios = ", ".join(f"{q:.2f}x" for q in ramp_ratios(rows, c))
        lines.append(f"Ramp / constant time per repetition, compile {'on' if c else 'off'}: {ratios}.")
    if "compile_time" in rows[0]:
        ct = rows[0]["compile_time"]
        lines.append(f"Compiling the station derivatives (`solver.compile: true`, once per structure, cached): "
                     f"{ct['cold']:.2f} s into an empty cache, {ct['warm']:.2f} s to load them from it (not in the "
                     "times above)." + ("" if ct["compiled"] else " No compiler: the SX functions were used."))
    lines += ["", "One-station: the anchor stations solved alone "
              "(cheap); full: the full NLP from the starts; refinement: back-off, sharpness continuation levels "
              "and the grid search's refinement (warm, full-size).", ""]
    return "\n".join(lines)


def _timed(f, *args, **kw):
    """(f(*args, **kw), its wall-clock time [s])."""
    t0 = time.perf_counter()
    out = f(*args, **kw)
    return out, time.perf_counter() - t0


def run_growth(ns=(10, 30, 100, 300, 1000), which: int = 0) -> dict:
    """Cold and warm solve time against the number of stations, and the fitted growth exponents."""
    rows = []
    for n in ns:
        pr = bench_problems(n)[which]
        solver, build = _timed(ScheduleSolver, pr)
        res, cold = _timed(solver.solve, pr)
        res2, warm = _timed(solver.solve, pr, warm_start=res.warm_start)
        rows.append({"n": n, "build": build, "cold": cold, "warm": warm, "status": res.status,
                     "iters": res.solver.iterations, "iters_warm": res2.solver.iterations})
        print(f"{pr.name} x {n}: build {build:.2f} s, cold {cold:.3f} s ({res.solver.iterations} it, {res.status}), "
              f"warm {warm:.3f} s ({res2.solver.iterations} it)", flush=True)
    fit = {k: float(np.polyfit(np.log([r["n"] for r in rows]), np.log([r[k] for r in rows]), 1)[0])
           for k in ("build", "cold", "warm")}
    print("growth exponents (time ~ n^k): " + ", ".join(f"{k} {v:.2f}" for k, v in fit.items()), flush=True)
    return {"name": bench_problems(10)[which].name, "rows": rows, "exponent": fit}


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
                     f"{r['jx_bf']:.5g} | {r['t_nlp']:.3f} | {r['t_bf']:.2f} | {r['t_bf'] / r['t_nlp']:.1f}x | "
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


def markdown_opti(rows: list[dict]) -> str:
    lines = ["### Structure-exploiting NLP against the plain Opti build (same NLP, start, IPOPT options; "
             "cold runs back to back)", "",
             "| problem | stations | iterations (both) | objective (both) | build [s] NLP / Opti | solve [s] NLP / Opti "
             "| per iteration [ms] NLP / Opti | Opti / NLP solve |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        a, b = r["nlp"], r["opti"]
        same = "" if a["iters"] == b["iters"] else f" / {b['iters']}"
        lines.append(f"| {r['name']} | {r['n']} | {a['iters']}{same} | {a['f']:.6g} | {a['build']:.2f} / {b['build']:.2f} "
                     f"| {a['solve']:.3f} / {b['solve']:.3f} | {1e3 * a['solve'] / max(a['iters'], 1):.1f} / "
                     f"{1e3 * b['solve'] / max(b['iters'], 1):.1f} | {b['solve'] / a['solve']:.1f}x |")
    lines += ["", "Opti: `casadi.Opti`, one call of the station's SX Function (objective share and rows) per "
              "station, simple bounds detected, derivatives by Opti's own AD; the NLP: the same station "
              "Function's value, gradient, Jacobian and Hessian mapped over the stations (`planner.schedule.nlp`). "
              "Both reuse the station Functions already built (build = the NLP around them).", ""]
    return "\n".join(lines)


def markdown_growth(g: dict) -> str:
    lines = [f"### Cost growth ({g['name']}, cold solve = multi-start, NLP, continuation, grid search, "
             "verification; warm = re-solve from the result's warm start)", "",
             "| stations | build [s] | cold [s] (iterations) | warm [s] (iterations) |", "|---|---|---|---|"]
    for r in g["rows"]:
        lines.append(f"| {r['n']} | {r['build']:.2f} | {r['cold']:.3f} ({r['iters']}) | {r['warm']:.3f} "
                     f"({r['iters_warm']}) |")
    e = g["exponent"]
    lines += ["", f"Growth exponent k of time ~ n^k (least squares on log-log): build {e['build']:.2f}, "
              f"cold {e['cold']:.2f}, warm {e['warm']:.2f}.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stations", type=int, default=10)
    ap.add_argument("--grid", type=int, nargs=3, default=(21, 19, 7), metavar=("S", "BETA", "SD"))
    ap.add_argument("--long", type=int, default=100, help="stations of the long solve")
    ap.add_argument("--growth", type=int, nargs="+", default=(10, 30, 100, 300, 1000), help="stations of the growth runs")
    ap.add_argument("--ramp-repeats", type=int, default=3, help="back-to-back repetitions of the ramp comparison")
    ap.add_argument("--ramp-only", action="store_true", help="only the ramp against constant target (printed)")
    ap.add_argument("--out", default=None, help="put the markdown table into this file (between markers)")
    a = ap.parse_args(argv)
    if a.ramp_only:
        print(markdown_ramp(run_ramp(a.long, a.ramp_repeats)))
        return 0
    rows = run(a.stations, tuple(a.grid))
    long = [run_long(a.long, 0), run_long(a.long, 2)]
    ramp = run_ramp(a.long, a.ramp_repeats)
    opti = run_opti((a.stations, 30, a.long))
    growth = run_growth(tuple(a.growth))
    md = "\n".join([markdown(rows, long, a.stations, tuple(a.grid)), markdown_ramp(ramp), markdown_opti(opti),
                    markdown_growth(growth)])
    print(md)
    if a.out:
        write_section(a.out, md)
    return 0


START, END = "<!-- bench_solve:start -->", "<!-- bench_solve:end -->"


def write_section(path: str, md: str) -> None:
    """Replace the benchmark section of ``path`` (between the markers), or write the file."""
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
