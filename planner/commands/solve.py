"""``trenchplan solve SPEC.yaml --out DIR [--progress] [--trench-model reference|paper] [--compile]``: solve a
spec, write result.json, schedule.csv, PNGs.

``--trench-model`` overrides the spec's ``trench_model`` (default reference: the
authors' implementation); result.json records the reading used. ``--compile`` /
``--no-compile`` override the spec's ``solver.compile`` (the station derivatives
compiled to C once per structure and machine, :mod:`planner.schedule.compiled`).

A ``task:`` spec (cable_burial, ramp) is carried out pass by pass instead (:mod:`planner.tasks`):
result.json, terrain.npz and the task PNGs.

Exit status: 0 when the schedule is verified on the exact models
(``status == "success"``), 1 when the solve ended otherwise (infeasible,
not converged, verification failed: the files are still written and say why),
2 for bad input (an invalid spec, a missing file).
"""

from __future__ import annotations

import argparse
from logging import INFO

from planner.commands.common import add_trench_model_argument


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="YAML problem spec (see docs/planner_usage.md)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--progress", action="store_true",
                   help="show solver progress on stderr (a task: one line per completed step); also with -v")
    p.add_argument("--no-plots", action="store_true", help="write result.json and schedule.csv only")
    add_trench_model_argument(p, "the spec's trench_model, else reference")
    p.add_argument("--compile", action=argparse.BooleanOptionalAction, default=None,
                   help="compile the NLP's station derivatives to C with the system compiler (cached; "
                        "4-7 s once, then 1.2-3x faster solves); default: the spec's solver.compile, else off")


def run(args: argparse.Namespace) -> int:
    from planner.log import level
    from planner.run import solve_file

    # either kind of spec (a task: cable_burial | ramp, multi-pass); -v asks for the progress lines too
    result, paths = solve_file(args.spec, args.out, plots=not args.no_plots, progress=args.progress or level() <= INFO,
                               trench_model=args.trench_model, compile=args.compile)
    print(result.summary_line())
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0 if result.success else 1
