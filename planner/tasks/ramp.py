"""``task: ramp``: pile soil into a footprint until its surface is within tolerance of the target.

Frame of the ramp: its ``axis`` (two points, by default the footprint's first
edge) gives the along coordinate s (from the first point) and the lateral n
(positive to the right of the axis). Target surface over the footprint:
z0 + target_height, or with a ``slope`` the wedge z0 + min(slope (s - s_min),
target_height) rising from the footprint's low end.

Passes run along borrow lines parallel to the axis, half a wheel width plus
10 mm beyond the footprint's edge, over the footprint's length: on ``borrow_side``
(left / right of the axis) or, with ``both``, alternately on either side.
Each pass's target is a :func:`planner.spec.targets.pile_target` on the footprint's
lateral band (relative to the wheel: positive right of travel) with the mean
deficit of the footprint at each station, so the schedule optimiser turns the
wheel to throw its spoil toward the footprint; the relaxation spreads it. The
borrow line deepens from pass to pass (each pass sinks from the floor the last
one left).

Done when the RMS of (surface - target) over the footprint's nodes is at most
``tolerance``; the result also reports the mean and the largest error.
"""

from __future__ import annotations

import numpy as np
from matplotlib.path import Path as MplPath

from dynamics.paths import resample
from dynamics.terrain import evaluate_height
from planner.spec.targets import lateral_grid, pile_target
from planner.tasks.cable import MAX_TARGET_FRACTION, MIN_TARGET
from planner.tasks.records import TaskFailed
from planner.tasks.work import TaskRun

#: Lateral clearance [m] between the wheel's side and the footprint's edge.
BORROW_CLEARANCE = 0.01


def _frame(axis):
    a0, a1 = np.asarray(axis[0], float), np.asarray(axis[1], float)
    u = (a1 - a0) / np.linalg.norm(a1 - a0)
    right = np.array([u[1], -u[0]])
    return a0, u, right


def plan_ramp(run: TaskRun) -> dict:
    """Carry out the ramp on ``run``; returns the ``footprint`` / target block of the result (raises TaskFailed)."""
    task, ramp = run.task, run.task.ramp
    wheel = task.rover.wheel
    a0, u, right = _frame(ramp.axis)
    poly = np.asarray(ramp.footprint, float)
    s_poly, n_poly = (poly - a0) @ u, (poly - a0) @ right
    s_min, s_max, n_min, n_max = s_poly.min(), s_poly.max(), n_poly.min(), n_poly.max()
    hm = run.height_map
    X, Y = np.meshgrid(hm.x_nodes, hm.y_nodes, indexing="ij")
    inside = MplPath(poly).contains_points(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    if inside.sum() < 3:
        raise TaskFailed("infeasible", f"ramp.footprint holds {int(inside.sum())} grid nodes: make it larger or "
                         f"site.spacing smaller")
    s_nodes = (X - a0[0]) * u[0] + (Y - a0[1]) * u[1]

    def target_rel(s):
        h = np.full_like(np.asarray(s, float), ramp.target_height)
        return h if ramp.slope is None else np.minimum(ramp.slope * (np.asarray(s) - s_min), ramp.target_height)

    target_z = run.z0 + target_rel(s_nodes)

    def errors(run_: TaskRun) -> np.ndarray:
        return (run_.height_map.z - target_z)[inside]

    def rms(run_: TaskRun) -> float:
        return float(np.sqrt(np.mean(errors(run_) ** 2)))

    gap = 0.5 * wheel.width + BORROW_CLEARANCE
    s_line = resample(np.array([[s_min, 0.0], [s_max, 0.0]]), task.station_spacing)[:, 0]
    n_lines = {"right": n_max + gap, "left": n_min - gap}
    sides = ["right", "left"] if ramp.borrow_side == "both" else [ramp.borrow_side]
    y = lateral_grid(wheel)
    cap = MAX_TARGET_FRACTION * wheel.radius
    n_samples = np.linspace(n_min, n_max, 9)

    def pile(path, direction, n_line):
        s_st = s_line if direction == "forward" else s_line[::-1]
        heights = []
        for sk in s_st:
            pts = a0 + sk * u + n_samples[:, None] * right
            ok = MplPath(poly).contains_points(pts)
            if not ok.any():
                heights.append(0.0)
                continue
            z = evaluate_height(run.height_map, pts[ok, 0], pts[ok, 1])
            zz0 = evaluate_height(run.initial_map, pts[ok, 0], pts[ok, 1])
            d = float(np.mean(zz0 + target_rel(np.full(ok.sum(), sk)) - z))
            heights.append(min(max(d, MIN_TARGET), cap) if d > 0.25 * ramp.tolerance else 0.0)
        # the footprint relative to a wheel on the line, right of travel positive
        lo, hi = n_min - n_line, n_max - n_line
        band = (lo, hi) if direction == "forward" else (-hi, -lo)
        return pile_target(y, [0.0] * len(path), band=band, heights=heights)

    def measure(run_, rec):
        e = errors(run_)
        return {"achieved_height_rms_error": float(np.sqrt(np.mean(e ** 2))), "achieved_height_mean_error":
                float(np.mean(e)), "achieved_height_max_error": float(np.max(np.abs(e)))}

    lines = {}
    for k in range(ramp.passes):
        if rms(run) <= ramp.tolerance:
            break
        side = sides[k % len(sides)]  # "both": the borrow trenches on either side deepen half as fast
        n_line = n_lines[side]
        lines[side] = a0 + s_line[:, None] * u + n_line * right
        try:
            run.working_pass("pile", lines[side], lambda path, direction, n=n_line: pile(path, direction, n), measure,
                             work="ramp")  # the borrow lines on either side and the footprint: one work
        except TaskFailed as exc:  # report with what is known
            exc.details = exc.details or {"footprint": [list(p) for p in ramp.footprint],
                                          "axis": [list(p) for p in ramp.axis], "target_height": ramp.target_height}
            raise
    e = errors(run)
    out = {"footprint": [list(p) for p in ramp.footprint], "axis": [list(p) for p in ramp.axis],
           "target_height": ramp.target_height, "slope": ramp.slope, "tolerance": ramp.tolerance,
           "height_rms_error": float(np.sqrt(np.mean(e ** 2))), "height_mean_error": float(np.mean(e)),
           "height_max_error": float(np.max(np.abs(e))),
           "borrow_lines": {k: np.round(v, 6).tolist() for k, v in lines.items()}}
    if out["height_rms_error"] > ramp.tolerance:
        raise TaskFailed("infeasible", f"ramp: the surface is {1e3 * out['height_rms_error']:.1f} mm RMS from the "
                         f"target (tolerance {1e3 * ramp.tolerance:.1f} mm) after {ramp.passes} passes "
                         f"(limits.passes)", out)
    return out


__all__ = ["plan_ramp", "BORROW_CLEARANCE"]
