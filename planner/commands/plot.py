"""``trenchplan plot DIR/result.json [--out DIR] [--stations I,J,...]``: redraw the PNGs of a result.

A single-pass result (schedule, sections, ...) or a multi-pass task's (top view, sections, cover or
height, pass strip; read with its terrain.npz).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def _indices(text: str) -> list[int]:
    from planner.commands.common import UsageError

    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--stations = {text!r}: expected comma-separated station indices, e.g. 0,10,20") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("result", help="result.json written by trenchplan solve (a single-pass or a task result)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the folder of result.json)")
    p.add_argument("--stations", type=str, default=None,
                   help="station indices for the cross-section figure (default: 4 spread along the trench)")


def run(args: argparse.Namespace) -> int:
    from planner.commands.common import UsageError
    from planner.output import read_any_result
    from planner.plots import write_plots
    from planner.tasks.result import TaskResult

    stations = _indices(args.stations) if args.stations else None
    result = read_any_result(args.result)
    out = args.out if args.out is not None else Path(args.result).parent  # "" is refused, not "."
    if isinstance(result, TaskResult):
        if stations is not None:
            raise UsageError("--stations applies to single-pass results; a task's sections are drawn at a quarter, "
                             "half and three quarters of its route")
        from planner.tasks.plots import write_task_plots

        paths = write_task_plots(result, out)
    else:
        paths = write_plots(result, out, stations=stations)
    if not paths:
        print(f"{args.result}: no stations to plot ({result.status}: {result.message})")
        return 1
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0
