"""``trenchplan calibrate TRIALS.csv --wheel W --soil BASE --fit a,b,... --out soil.yaml``.

Weighted least-squares fit of the listed soil parameters to measured
single-wheel trials (:func:`planner.calibration.calibrate_file`). Writes the
fitted soil (usable as ``soil: {file: soil.yaml}`` in a spec and as
``--soil soil.yaml``), ``<stem>_report.md`` and two PNGs beside it; prints the
report. ``--progress`` (default when stderr is a terminal): a progress bar over
the fits and a line per start and per left-out slip angle on stderr. Exit
status 0; 1 if the fitted soil scores worse than the base soil on the exact model
(the files are written and the report says so first); 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    from planner.calibration import FIT_RANGES, FitSettings

    d = FitSettings()
    p.add_argument("trials", help="trials CSV (data/wheel_testbed_trials.csv has the columns)")
    p.add_argument("--wheel", required=True, help="wheel preset of the trials")
    p.add_argument("--soil", required=True, help="base soil: preset or soil YAML file")
    p.add_argument("--fit", required=True, metavar="NAME,...",
                   help="comma-separated soil parameters to fit: " + ", ".join(FIT_RANGES))
    p.add_argument("--out", required=True, metavar="SOIL.yaml", help="fitted soil file to write")
    p.add_argument("--name", help="name of the fitted soil (default: the file's stem)")
    p.add_argument("--starts", type=int, default=d.starts, help=f"multi-start count (default {d.starts})")
    p.add_argument("--sigma-force", type=float, default=d.sigma_force, metavar="N",
                   help=f"force weight 1/sigma^2 [N] (default {d.sigma_force:g})")
    p.add_argument("--sigma-sinkage-mm", type=float, default=d.sigma_sinkage * 1e3, metavar="MM",
                   help=f"sinkage weight 1/sigma^2 [mm] (default {d.sigma_sinkage * 1e3:g})")
    p.add_argument("--cross-validate", action="store_true",
                   help="also leave each slip angle out in turn (one more fit per slip angle)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="a progress bar and a line per start on stderr (default: when stderr is a terminal)")


def run(args: argparse.Namespace) -> int:
    from dynamics.errors import check_range
    from dynamics.presets import wheel
    from planner.calibration import FitSettings, calibrate_file
    from planner.commands.common import UsageError
    from planner.io import check_output_file
    from planner.spec.soil import soil_from_argument

    check_output_file(args.out, "--out", (".yaml", ".yml"))  # before any work

    if not 1 <= args.starts <= 100:
        raise UsageError(f"trenchplan calibrate: --starts = {args.starts}: allowed [1, 100]")
    for flag, v in (("--sigma-force", args.sigma_force), ("--sigma-sinkage-mm", args.sigma_sinkage_mm)):
        check_range(flag, v, 0.0, None, lo_open=True)  # finite and > 0: an infinite sigma drops its residuals
    settings = FitSettings(sigma_force=args.sigma_force, sigma_sinkage=args.sigma_sinkage_mm * 1e-3,
                           starts=args.starts)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    out = calibrate_file(args.trials, wheel(args.wheel), soil_from_argument(args.soil), names, args.out,
                         settings=settings, cross_validation=args.cross_validate, name=args.name,
                         progress=args.progress, base_label=args.soil)
    print(out["report"], end="")
    print(f"wrote {', '.join(str(p) for p in out['paths'].values())}")
    if not out["result"].improved:
        from planner.calibration import not_improved_text

        print(f"trenchplan calibrate: not an improvement: {not_improved_text(out['result'])}", file=sys.stderr)
        return 1
    return 0
