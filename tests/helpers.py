"""Plain helpers several test modules share (fixtures live in conftest.py)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from dynamics import presets
from dynamics.params import DEG
from planner.spec import targets
from planner.problem import Constraints, Interval, Problem, SolverOptions

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
ROVER = presets.rover("k10-mini")
#: The lateral grid and four stations of the small schedule problems.
Y = targets.lateral_grid(ROVER.wheel, points=41)
X4 = (0.0, 0.01, 0.02, 0.03)


def footprint_points(pose, n=9, rover=ROVER):
    """A grid of points covering the rover's plan-view rectangle at a pose (edges included)."""
    x, y, yaw = pose
    a, b = 0.5 * rover.wheelbase + rover.wheel.radius, 0.5 * (rover.track + rover.wheel.width)
    u, v = np.meshgrid(np.linspace(-a, a, n), np.linspace(-b, b, n))
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([x + u.ravel() * c - v.ravel() * s, y + u.ravel() * s + v.ravel() * c])


def base_problem(**kw) -> Problem:
    """A 4-station, 10 mm x 60 mm trench on Toyoura sand by the K10 mini's rear-left wheel (fields overridable)."""
    args = dict(name="t", soil=presets.soil("toyoura"), rover=ROVER, trenching_wheel="rear-left", stations=X4,
                speed=0.03, target=targets.depth_width_target(Y, X4, depth=0.01, width=0.06),
                constraints=Constraints(traction_margin=0.5, slip_angle_t=Interval(0.0, 90 * DEG)),
                solver=SolverOptions(multistart=3))
    args.update(kw)
    return Problem(**args)


def run_cli(*args) -> subprocess.CompletedProcess:
    """``trenchplan ARGS`` in a fresh interpreter from the repository root (exit status, stdout, stderr)."""
    code = "import sys; from planner.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, cwd=ROOT,
                          env={"MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
