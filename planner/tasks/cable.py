"""``task: cable_burial``: dig along the route until deep enough, lay the cable, backfill it under its cover.

Depths and heights are read off the height map, never assumed:

* floor at a route point: the lowest surface within +-diameter / 2 across the
  route (the cable settles into the lowest part of the trench under it);
* required floor: z0 - (diameter + cover + depth_margin) (the cable lies on the
  floor; backfill can at most restore the undisturbed level, no compaction);
* cable top: floor + diameter, recorded by the lay step (the cable is laid by
  hand or by a tool the model does not include: the step takes no time);
* cover: the highest point of the surface over the cable is not what protects
  it, the lowest is: min surface within +-diameter / 2 minus the cable top.

Dig pass target (remaining depth per station, relative to the floor the
trenching wheel meets): a one-side trench (:func:`planner.targets.one_side_target`)
``trench_width`` wide with its flat bottom diameter + 4 mm, the spoil on
``pile_side`` of the route (mirrored for passes driven the other way, so the
spoil stays on one physical side). Backfill passes run along the spoil ridge
(its median lateral position, measured) with a :func:`planner.targets.pile_target`
over the trench: the deficit of cover per station. The schedule optimiser then
turns the wheel the other way (the sign of beta flips) and pushes the pile back.
"""

from __future__ import annotations

import math

import numpy as np

from planner.targets import lateral_grid, one_side_target, pile_target
from planner.tasks.work import PassRecord, TaskFailed, TaskRun, across, arc_lengths, extend, offset, resample, station_target

#: Smallest remaining depth / deficit a pass target asks for [m] (below it the trench model's blends
#: are not accurate: docs/trench.md, smooth-variant limits).
MIN_TARGET = 0.002

#: Smallest depth a dig pass's target asks for [m]. A pass asked for only the last few millimetres
#: picks a shallow, soil-returning schedule (the grousers' set-aside soil refills the trench, Sec. II-B-4)
#: while its wheels still sink ~14 mm and the walls slide back: measured on the shipped example, 4 mm
#: targets left the floor where it was; with 10 mm each pass gains.
MIN_DIG_TARGET = 0.010

#: The work (planner.tasks.work, Own work) of every dig and backfill pass and of the laid cable's corridor.
WORK = "cable"

#: Largest depth or height one pass's target asks for, as a fraction of the wheel radius.
MAX_TARGET_FRACTION = 0.4


def _side_sign(side: str) -> float:
    """+1 for right of travel, -1 for left."""
    return 1.0 if side == "right" else -1.0


def plan_cable_burial(run: TaskRun) -> dict:
    """Carry out the cable burial on ``run``; returns the ``cable`` block of the result (raises TaskFailed)."""
    task, cable = run.task, run.task.cable
    wheel = task.rover.wheel
    route = resample(cable.route, task.station_spacing)
    # Passes run beyond the route's ends: a trench's end face slides in at the angle of repose, so the
    # full depth reaches the route's ends only if the cut goes on for depth / tan(phi) and a bit.
    reach = cable.required_depth / math.tan(task.soil.friction_angle) + 2 * task.spacing
    line = resample(extend(cable.route, reach), task.station_spacing)
    half = 0.5 * cable.diameter
    z0_route = across(run.initial_map, route, half, "mean")
    z_req = z0_route - cable.required_depth
    y = lateral_grid(wheel)
    cap = MAX_TARGET_FRACTION * wheel.radius
    block = {"route": np.round(route, 6).tolist(), "cover_required": cable.cover,
             "required_floor_depth": cable.required_depth}  # what is known so far, also for a failure
    bottom = min(cable.diameter + 0.004, 0.9 * cable.trench_width)

    def work(*args):
        try:
            run.working_pass(*args, work=WORK)  # dig and backfill passes work one trench and its spoil
        except TaskFailed as exc:  # a pass that cannot be done: report with what is known
            exc.details = exc.details or dict(block)
            raise

    def floor(run_: TaskRun) -> np.ndarray:
        return across(run_.height_map, route, half, "min")

    # -- dig -----------------------------------------------------------------------
    def on_line(values):
        """Route values carried to the (prolonged) line's stations: the nearest route point's."""
        arc_r, arc_l = arc_lengths(route), arc_lengths(line) - reach
        return np.interp(arc_l, arc_r, values)

    def dig_target(path, direction):
        f = floor(run)
        remaining = on_line(np.clip(f - z_req, MIN_DIG_TARGET, cap))
        if direction == "reverse":
            remaining = remaining[::-1]
        side = cable.pile_side if direction == "forward" else ("left" if cable.pile_side == "right" else "right")
        base = one_side_target(y, [0.0] * len(path), depth=float(remaining[0]), width=cable.trench_width,
                               bottom_width=bottom, pile_side=side)
        rows = [one_side_target(y, [0.0], depth=float(d), width=cable.trench_width, bottom_width=bottom,
                                pile_side=side).z[0] for d in remaining]
        return station_target(base, rows)

    def dig_measure(run_, rec):
        f = floor(run_)
        return {"achieved_depth": (z0_route - f).tolist(), "required_depth": cable.required_depth,
                "shortfall_max": float(max(np.max(f - z_req), 0.0))}

    for k in range(cable.dig_passes):
        if np.all(floor(run) <= z_req + 1e-9):
            break
        work("dig", line, dig_target, dig_measure)
    short = floor(run) - z_req
    if np.any(short > 1e-9):
        i = int(np.argmax(short))
        raise TaskFailed("infeasible", f"dig: the trench floor is still {1e3 * short[i]:.1f} mm short of the required "
                         f"{1e3 * cable.required_depth:.1f} mm at ({route[i, 0]:.2f} m, {route[i, 1]:.2f} m) after "
                         f"{cable.dig_passes} dig passes (limits.dig_passes)", block)

    # -- lay -----------------------------------------------------------------------
    floor_at_lay = floor(run)
    top_z = floor_at_lay + cable.diameter
    block.update(top_z=top_z.tolist(), floor_depth=(z0_route - floor_at_lay).tolist())
    run.cable_route, run.cable_half_width, run.cable_work = route, cable.corridor_half_width, WORK
    lay_path = np.column_stack([route, np.zeros(len(route))])
    run.lay(PassRecord("lay", lay_path, f"cable laid on the trench floor along {len(route)} route points",
                       achieved={"top_z": top_z.tolist()}))

    # -- backfill ------------------------------------------------------------------
    sigma = _side_sign(cable.pile_side)

    def cover(run_: TaskRun) -> np.ndarray:
        return across(run_.height_map, route, half, "min") - top_z

    def ridge_offset() -> float:
        """Median lateral distance [m] of the spoil ridge from the route, on the pile side."""
        d = np.linspace(0.5 * cable.trench_width, 0.5 * cable.trench_width + 0.12, 49)
        nr = offset(route, 1.0) - route
        pts = route[:, None, :] + sigma * d[None, :, None] * nr[:, None, :]
        from dynamics.terrain import evaluate_height

        z = evaluate_height(run.height_map, pts[..., 0], pts[..., 1])
        return float(np.median(d[np.argmax(z, axis=1)]))

    def backfill_measure(run_, rec):
        c = cover(run_)
        return {"achieved_cover": c.tolist(), "cover_required": cable.cover, "cover_min": float(c.min())}

    for k in range(cable.backfill_passes):
        if np.all(cover(run) >= cable.cover - 1e-9):
            break
        dist = max(ridge_offset(), 0.5 * cable.trench_width + 0.5 * wheel.width)
        fill_line = offset(line, sigma * dist)

        def fill_target(path, direction, dist=dist):
            deficit = np.clip(cable.cover - cover(run), 0.0, cap)
            deficit = on_line(np.where(deficit > 0, np.maximum(deficit, MIN_TARGET), 0.0))
            if direction == "reverse":
                deficit = deficit[::-1]
            # the trench lies at -sigma dist (right positive) of a wheel driving the route's way
            centre = -sigma * dist * (1.0 if direction == "forward" else -1.0)
            band = (centre - 0.5 * cable.trench_width, centre + 0.5 * cable.trench_width)
            return pile_target(y, [0.0] * len(path), band=band, heights=deficit)

        work("backfill", fill_line, fill_target, backfill_measure)
    c = cover(run)
    if np.any(c < cable.cover - 1e-9):
        i = int(np.argmin(c))
        raise TaskFailed("infeasible", f"backfill: the cable has {1e3 * c[i]:.1f} mm of cover of the required "
                         f"{1e3 * cable.cover:.1f} mm at ({route[i, 0]:.2f} m, {route[i, 1]:.2f} m) after "
                         f"{cable.backfill_passes} backfill passes (limits.backfill_passes)",
                         dict(block, cover=c.tolist()))
    return dict(block, cover=c.tolist())


__all__ = ["plan_cable_burial", "MIN_TARGET", "MIN_DIG_TARGET", "MAX_TARGET_FRACTION"]
