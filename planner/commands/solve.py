"""``trenchplan solve SPEC.yaml --out DIR [--progress]``: solve a spec, write result.json, schedule.csv, PNGs.

Exit status: 0 when the schedule is verified on the exact models
(``status == "success"``), 1 when the solve ended otherwise (infeasible,
not converged, verification failed: the files are still written and say why),
2 for bad input (an invalid spec, a missing file).
"""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="YAML problem spec (see docs/planner_usage.md)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--progress", action="store_true", help="show solver progress on stderr")
    p.add_argument("--no-plots", action="store_true", help="write result.json and schedule.csv only")


def run(args: argparse.Namespace) -> int:
    from planner.output import solve_spec_file, summary_line

    result, paths = solve_spec_file(args.spec, args.out, progress=args.progress, plots=not args.no_plots)
    print(summary_line(result))
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0 if result.success else 1
