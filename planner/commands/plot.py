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
    from planner.run import read_any_result, write_any_plots

    stations = _indices(args.stations) if args.stations else None
    result = read_any_result(args.result)
    out = args.out if args.out is not None else Path(args.result).parent  # "" is refused, not "."
    paths = write_any_plots(result, out, stations=stations)
    if not paths:
        print(f"{args.result}: no stations to plot ({result.status}: {result.message})")
        return 1
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0
