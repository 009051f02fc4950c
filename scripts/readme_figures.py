"""The README's pictures of the three kinds of job, from the shipped specs.

Solves problems/depth-ramp.yaml (a single-pass schedule), problems/cable-burial.yaml and
problems/ramp.yaml (multi-pass tasks) into a scratch folder and copies the figures the README
shows into docs/figures/: planner_depth-ramp_schedule.png, planner_depth-ramp_trench.png,
task_cable-burial_top.png, task_cable-burial_cover.png and task_ramp_top.png. The cable burial
takes several minutes.

Usage: python scripts/readme_figures.py [--only depth-ramp,cable-burial,ramp] [--out docs/figures]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

from planner.run import solve_file

ROOT = Path(__file__).resolve().parents[1]
#: spec name -> (the figure it writes, the name it has in docs/figures)
FIGURES = {
    "depth-ramp": [("schedule.png", "planner_depth-ramp_schedule.png"), ("trench.png", "planner_depth-ramp_trench.png")],
    "cable-burial": [("task_top.png", "task_cable-burial_top.png"), ("task_cover.png", "task_cable-burial_cover.png")],
    "ramp": [("task_top.png", "task_ramp_top.png")],
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(FIGURES), help="comma list of " + ", ".join(FIGURES))
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"), help="where the figures go")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n]
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        ap.error(f"--only: unknown {', '.join(unknown)}; allowed {', '.join(FIGURES)}")
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as scratch:
        for name in names:
            result, paths = solve_file(ROOT / "problems" / f"{name}.yaml", Path(scratch) / name)
            print(f"{name}: {result.status}")
            for produced, shipped in FIGURES[name]:
                shutil.copyfile(Path(scratch) / name / produced, out / shipped)
                print(f"  wrote {out / shipped}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
