"""``trenchplan replan SPEC --truth-soil SOIL --out DIR [--every K] [--noise ...] [--seed S] [--estimate ...]``:
drive a spec's plan on a truth soil with a simulated rover that measures, re-estimates the soil and re-plans.

Writes replan.json (per segment: the estimate, measured and predicted values, the re-solved
schedule; the open- and closed-loop outcome on the truth soil), replan_trench.png and
replan_estimate.png (docs/robust.md). Exit status 0 when the closed loop holds every
constraint on the truth soil and reaches the target tolerance, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
from logging import INFO


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="single-pass YAML spec; its soil is the prior (the planner's belief)")
    p.add_argument("--truth-soil", required=True, metavar="SOIL",
                   help="the soil the simulated rover digs in: a preset or a soil YAML file")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--every", type=int, default=5, metavar="K",
                   help="re-estimate and re-plan after every K stations driven (default 5)")
    p.add_argument("--noise", metavar="sinkage=M,force=N,depth=M",
                   help="one-sigma noise of the measurements, SI: the trenching wheel's sinkage [m] and forces "
                        "[N], the trench depth [m] (default sinkage=0.0005,force=0.2,depth=0.0005; 0: none)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument("--estimate", metavar="KEY=SPREAD,...",
                   help="soil keys to estimate and their prior spreads, as robust.perturb writes them "
                        "(default k_phi=30%%,sinkage_exponent=0.1,friction_angle_deg=2)")
    p.add_argument("--no-plots", action="store_true", help="write replan.json only")
    p.add_argument("--progress", action="store_true", help="a line per update on stderr; also with -v")


def run(args: argparse.Namespace) -> int:
    from planner.log import level
    from planner.robust.replan_output import parse_estimate, parse_noise, replan_file

    result, paths = replan_file(args.spec, args.truth_soil, args.out, every=args.every, noise=parse_noise(args.noise),
                                seed=args.seed, estimate=parse_estimate(args.estimate), plots=not args.no_plots,
                                progress=args.progress or level() <= INFO)
    print(result.summary_line())
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0 if result.success else 1
