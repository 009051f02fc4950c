"""Benchmark: OMPL transit routes (planner.routes) -- how planning time grows, and the planners compared.

Sections (``--only`` picks some; each is one function in :data:`SECTIONS` returning a
:class:`Table`, so task-level timings can be added as further sections):

* ``length``: a straight transit of 1, 2, 4, 8 m on an open level site;
* ``obstacles``: a 2 m transit past 0, 1, 2, 4, 8 circular obstacles;
* ``planners``: RRT (the baseline), EST and KPIECE1 on the same two scenes (2 m past
  two obstacles; across an open trench with its cable corridor), as ratios to RRT;
* ``tasks``: each shipped task (problems/cable-burial.yaml, problems/ramp.yaml) planned end to
  end (:func:`planner.tasks.plan_task`), and where its time goes: OMPL transits (whole
  ``plan_route`` calls), the working passes' schedule NLPs (``planner.schedule.solve``, with the
  exact verification) and the terrain updates (``dynamics.multipass.working_pass``: carving and
  relaxation); the rest is leads, measurements and bookkeeping;
* ``task-length``: the shipped cable burial's settings on a straight route of 1, 2, 4, 8 m.

Every measurement is a full :func:`planner.routes.plan_route` call (tables,
masks, OMPL search, shortcuts, verification) on the K10 mini rover on Toyoura
sand, ``runs`` seeded runs (best kept) and repeated over ``--seeds`` seeds;
the tables give the median wall-clock and CPU (process) time, the wall-clock
time inside OMPL's solve and in the shortcut pass (the rest: wheel tables,
masks, verification), and the median route length of the successful seeds. The machine is shared, so absolute
times move with its load; the ratios within one run are the figure of merit.
Each search stops at its first solution or after ``--max-checks`` validity checks.

Usage: python scripts/bench_routes.py [--seeds 3] [--only length,obstacles,planners] [--quick] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's packages, not an installed copy

from dynamics import presets  # noqa: E402
from dynamics.terrain import HeightMap  # noqa: E402
from planner.io import atomic_write_json  # noqa: E402
from planner.routes import KeepOut, RouteOptions, Site, plan_route  # noqa: E402

ROVER = presets.rover("k10-mini")
SOIL = presets.soil("toyoura")


@dataclass
class Table:
    """One benchmark section: a titled table of plain values (printed as markdown, saved as JSON)."""

    title: str
    columns: list
    rows: list = field(default_factory=list)
    notes: str = ""

    def markdown(self) -> str:
        def fmt(v):
            return f"{v:.3g}" if isinstance(v, float) else str(v)

        lines = [f"### {self.title}", "", "| " + " | ".join(self.columns) + " |",
                 "|" + "---|" * len(self.columns)]
        lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in self.rows]
        return "\n".join(lines + ([""] + [self.notes] if self.notes else []))


def measure(scene: dict, seeds: int, options: RouteOptions) -> dict:
    """Median wall / CPU time [s] and route length [m] over seeds 0..seeds-1 (lengths of successes only)."""
    wall, cpu, length, ok, ompl, short = [], [], [], 0, [], []
    for seed in range(seeds):
        t0, c0 = time.perf_counter(), time.process_time()
        plan = plan_route(scene["site"], scene["keepout"], ROVER, SOIL, scene["start"], scene["goal"], options,
                          seed=seed)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        ompl.append(plan.stats.get("ompl_time", math.nan))
        short.append(plan.stats.get("shortcut_time", math.nan))
        if plan.ok:
            ok += 1
            length.append(plan.length)
    return {"wall": statistics.median(wall), "cpu": statistics.median(cpu), "ompl": statistics.median(ompl),
            "shortcut": statistics.median(short),
            "length": statistics.median(length) if length else math.nan, "solved": f"{ok}/{seeds}"}


def open_scene(distance: float, circles=()) -> dict:
    """A straight transit of ``distance`` m along y = 0.7 on a (distance + 0.8) x 1.4 m level site."""
    site = Site((0.0, distance + 0.8), (0.0, 1.4), circles=list(circles))
    return {"site": site, "keepout": KeepOut.flat(site.x_range, site.y_range, 0.01),
            "start": (0.4, 0.7, 0.0), "goal": (0.4 + distance, 0.7, 0.0)}


def obstacle_circles(n: int, distance: float = 2.0) -> list:
    """n circles of radius 6 cm spread over the middle half of the route, alternately 12 cm above and
    below its line (clear of the start and goal footprints; from about 4 on, a cluster to go round)."""
    xs = 0.4 + distance * (0.25 + 0.5 * (np.arange(n) + 0.5) / max(n, 1))
    return [(float(x), 0.7 + (0.12 if k % 2 else -0.12), 0.06) for k, x in enumerate(xs)]


def trench_scene() -> dict:
    """Across a 12 mm deep open trench (x 0.7..1.3 at y = 0.7) with the cable laid in it."""
    hm0 = HeightMap.flat((0.0, 2.0), (0.0, 1.4), 0.01)
    X, Y = np.meshgrid(hm0.x_nodes, hm0.y_nodes, indexing="ij")
    z = np.where((np.abs(Y - 0.7) <= 0.04) & (X >= 0.7) & (X <= 1.3), -0.012, 0.0)
    keepout = KeepOut(HeightMap(0.0, 0.0, 0.01, z), hm0.z, trench_depth=0.005,
                      cable_route=[(0.7, 0.7), (1.3, 0.7)], cable_half_width=0.05)
    return {"site": Site((0.0, 2.0), (0.0, 1.4)), "keepout": keepout,
            "start": (1.0, 0.35, math.pi / 2), "goal": (1.0, 1.05, math.pi / 2)}


def _sweep(title: str, label: str, unit_label: str, values, scene_of, args) -> Table:
    """One row per value: the scene ``scene_of(value)`` measured with RRT, CPU time as a ratio to the first."""
    table = Table(title, [label, "solved", "wall [s]", "CPU [s]", "OMPL [s]", "shortcuts [s]", "route [m]",
                          f"CPU / CPU({unit_label})"])
    base = None
    for v in values:
        m = measure(scene_of(v), args.seeds, args.options)
        base = base or m["cpu"]
        table.rows.append([v, m["solved"], m["wall"], m["cpu"], m["ompl"], m["shortcut"], m["length"],
                           m["cpu"] / base])
    return table


def bench_length(args) -> Table:
    return _sweep("Planning time against route length (open level site, RRT)", "distance [m]", "1 m",
                  [1.0, 2.0] if args.quick else [1.0, 2.0, 4.0, 8.0], open_scene, args)


def bench_obstacles(args) -> Table:
    return _sweep("Planning time against obstacle count (2 m transit, RRT)", "obstacles", "0",
                  [0, 2] if args.quick else [0, 1, 2, 4, 8],
                  lambda n: open_scene(2.0, obstacle_circles(n)), args)


def bench_planners(args) -> Table:
    table = Table("Planners compared (ratios to RRT in the same run)",
                  ["scene", "planner", "solved", "CPU [s]", "route [m]", "CPU / RRT", "route / RRT"])
    scenes = {"2 m, 2 obstacles": open_scene(2.0, obstacle_circles(2)), "across a trench": trench_scene()}
    for name, scene in scenes.items():
        base = None
        for planner in ("RRT", "EST", "KPIECE1"):
            m = measure(scene, args.seeds, replace(args.options, planner=planner))
            base = base or m
            table.rows.append([name, planner, m["solved"], m["cpu"], m["length"], m["cpu"] / base["cpu"],
                               m["length"] / base["length"]])
    return table


def _task_row(task) -> list:
    from planner.tasks import plan_task

    t0, c0 = time.perf_counter(), time.process_time()
    result = plan_task(task)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    part = result.totals.get("planning_time", {})
    ompl, nlp, terrain = (part.get(k, math.nan) for k in ("ompl", "nlp", "terrain"))
    return [result.status, result.totals.get("passes", 0), result.totals.get("transits", 0), wall, cpu, ompl, nlp,
            terrain, wall - ompl - nlp - terrain]


_TASK_COLUMNS = ["status", "passes", "transits", "wall [s]", "CPU [s]", "OMPL [s]", "NLPs [s]", "terrain [s]",
                 "rest [s]"]


def bench_tasks(args) -> Table:
    from planner.tasks import load_task

    table = Table("Task planning time by part (one plan per shipped task)", ["task"] + _TASK_COLUMNS,
                  notes="OMPL: whole plan_route calls; NLPs: planner.schedule.solve per working pass (starts, "
                        "IPOPT, exact verification); terrain: dynamics.multipass.working_pass (carve + relax).")
    root = Path(__file__).resolve().parents[1] / "problems"
    for name in (["cable-burial"] if args.quick else ["cable-burial", "ramp"]):
        table.rows.append([name] + _task_row(load_task(root / f"{name}.yaml")))
    return table


def bench_task_length(args) -> Table:
    from dataclasses import replace

    from planner.tasks import load_task

    base = load_task(Path(__file__).resolve().parents[1] / "problems" / "cable-burial.yaml")
    table = Table("Cable burial planning time against route length (straight route, shipped settings)",
                  ["route [m]"] + _TASK_COLUMNS + ["wall / wall(1 m)"])
    first = None
    for length in ([1.0, 2.0] if args.quick else [1.0, 2.0, 4.0, 8.0]):
        task = replace(base, x_range=(-1.2, length + 1.3), y_range=(-0.7, 0.9), circles=(), polygons=(),
                       start=(-0.95, 0.65, 0.0), cable=replace(base.cable, route=((0.0, 0.0), (length, 0.0))))
        row = _task_row(task)
        first = first or row[3]
        table.rows.append([length] + row + [row[3] / first])
    return table


#: name -> function(args) -> Table; add a section here.
SECTIONS = {"length": bench_length, "obstacles": bench_obstacles, "planners": bench_planners,
            "tasks": bench_tasks, "task-length": bench_task_length}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeds per measurement (median reported)")
    ap.add_argument("--only", default=",".join(SECTIONS), help=f"sections, comma-separated: {', '.join(SECTIONS)}")
    ap.add_argument("--quick", action="store_true", help="fewer points per section (a smoke run)")
    ap.add_argument("--max-checks", type=int, default=400000, help="validity-check budget per search")
    ap.add_argument("--runs", type=int, default=1, help="seeded runs per plan (best kept)")
    ap.add_argument("--out", help="also write the tables as JSON here")
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.only.split(",") if s.strip()]
    for s in names:
        if s not in SECTIONS:
            print(f"--only = '{s}' is unknown: allowed {', '.join(SECTIONS)}", file=sys.stderr)
            return 2
    if args.seeds < 1:
        print(f"--seeds = {args.seeds} is out of range: allowed [1, inf)", file=sys.stderr)
        return 2
    # the goal region 5 cm and 10 deg, a reverse metre as a forward one
    args.options = RouteOptions(runs=args.runs, time_limit=600.0, max_checks=args.max_checks, resolution=0.01,
                                goal_tolerance=0.05, reverse_cost=1.0)
    plan_route(**{**open_scene(0.5), "rover": ROVER, "soil": SOIL, "options": args.options})  # warm-up: tables, imports
    tables = []
    for s in names:
        tables.append(SECTIONS[s](args))
        print(tables[-1].markdown(), "\n", flush=True)
    if args.out:
        atomic_write_json(args.out, {"sections": [asdict(t) for t in tables], "seeds": args.seeds,
                                     "options": asdict(args.options)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
