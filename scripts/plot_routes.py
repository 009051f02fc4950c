"""The README's route figure: a transit around obstacles and across a trench's end, top view.

A 2.6 x 2.0 m Toyoura-sand site: a 12 mm deep open trench with its spoil piles
and the cable laid in it (no wheel may touch them: no trenching wheel is exempt),
a polygonal wall beyond the trench's end and a circle on the way back; the K10
mini rover goes from below the trench to above it, best of 3 RRT runs.

Usage: python scripts/plot_routes.py [--out docs/figures/routes_example.png]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from dynamics import presets
from dynamics.terrain import HeightMap
from planner.io import atomic_savefig
from planner.routes import KeepOut, RouteOptions, Site, plan_route
from planner.routes.plot import plot_top_view


def example():
    """(site, keepout, start, goal) of the figure."""
    hm0 = HeightMap.flat((0.0, 2.6), (0.0, 2.0), 0.01)
    X, Y = np.meshgrid(hm0.x_nodes, hm0.y_nodes, indexing="ij")
    trench = (np.abs(Y - 0.8) <= 0.04) & (X >= 0.3) & (X <= 1.3)
    pile = (np.abs(np.abs(Y - 0.8) - 0.07) <= 0.03) & (X >= 0.3) & (X <= 1.3)
    z = np.where(trench, -0.012, 0.0) + np.where(pile, 0.008, 0.0)
    keepout = KeepOut(HeightMap(0.0, 0.0, 0.01, z), hm0.z, trench_depth=0.005, pile_height=0.005,
                      cable_route=[(0.3, 0.8), (1.3, 0.8)], cable_half_width=0.05)
    site = Site((0.0, 2.6), (0.0, 2.0), circles=[(1.0, 1.35, 0.1)],
                polygons=[[(1.45, 0.5), (1.6, 0.55), (1.6, 1.1), (1.45, 1.05)]])
    return site, keepout, (0.5, 0.4, 0.0), (0.5, 1.35, math.pi)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # the repository's figure wherever the script is run from, as the other scripts do
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "figures" / "routes_example.png"))
    args = ap.parse_args(argv)
    site, keepout, start, goal = example()
    rover, soil = presets.rover("k10-mini"), presets.soil("toyoura")
    options = RouteOptions(runs=3, time_limit=120.0, max_checks=150000, resolution=0.01, goal_tolerance=0.05,
                           reverse_cost=1.0)
    plan = plan_route(site, keepout, rover, soil, start, goal, options, seed=0)
    print(plan.message, f"energy {plan.energy:.1f} J" if plan.ok else "")
    if not plan.ok:
        return 1
    fig = plot_top_view(site, keepout, rover, {"RRT best of 3": plan},
                        title="Transit around the trench, its piles, the cable corridor and two obstacles")
    atomic_savefig(fig, args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
