"""``trenchplan batch <spec files | folders | sweep.yaml> --out DIR``: solve many problems, locally or on Dask.

Exit status: 0 when every problem is verified (``success``), 1 when any ended
otherwise (infeasible, not converged, an invalid spec inside the batch, a
timeout: each is recorded in DIR/summary.csv with its reason and the others
are solved), 2 for bad command-line input (no such path, Dask not installed),
130 / 143 when interrupted by SIGINT / SIGTERM (what finished is kept; a rerun
goes on from there).
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", nargs="+", metavar="SPEC", help="spec files, folders of *.yaml specs, sweep files")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder: DIR/<name>/ per problem, DIR/summary.csv")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: the number of cores)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="solve on this Dask scheduler's workers")
    where.add_argument("--dask-local", action="store_true", help="solve on a Dask LocalCluster started for the run")
    p.add_argument("--timeout", type=float, metavar="S", help="stop a problem after S seconds (recorded as timeout)")
    p.add_argument("--force", action="store_true", help="solve again the problems an earlier run finished")
    p.add_argument("--plots", action="store_true", help="also write each problem's PNGs (as trenchplan solve)")
    p.add_argument("--warm-start", action="store_true",
                   help="start each problem from the worker's last solution of the same structure")


def run(args: argparse.Namespace) -> int:
    from planner.batch import run_batch
    from planner.interrupts import Interrupted

    try:
        report = run_batch(args.inputs, args.out, workers=args.workers, scheduler=args.scheduler,
                           dask_local=args.dask_local, timeout=args.timeout, force=args.force, plots=args.plots,
                           warm_start=args.warm_start)
    except Interrupted:
        print(f"finished problems are kept in {args.out}; run the same command again to go on", file=sys.stderr)
        raise  # planner.cli.main: one line, exit status 130 (SIGINT) or 143 (SIGTERM)
    print(report.summary_line())
    for rec in report.records:
        if rec["status"] != "success":
            print(f"  {rec['name']}: {rec['status']} -- {rec['message']}")
    print(f"wrote {', '.join(str(p) for p in report.paths.values())}")
    return 0 if report.all_success else 1
