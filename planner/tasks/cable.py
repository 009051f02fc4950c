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

Stretches (:func:`pile_stretches`). With ``pile_side`` left or right the whole
route is one stretch; with ``outside`` the spoil goes on the outside of every
bend, the route cut half-way between neighbouring bends that turn opposite
ways. Each stretch is dug, then backfilled, as a route of its own (its passes
prolonged beyond its ends; ``limits.dig_passes`` and ``limits.backfill_passes``
count per stretch); the lay step lays the whole cable at once.

Dig pass target (remaining depth per station, relative to the floor the
trenching wheel meets): a one-side trench (:func:`planner.spec.targets.one_side_target`)
``trench_width`` wide with its flat bottom diameter + 4 mm, the spoil on the
stretch's side of the route (mirrored for passes driven the other way, so the
spoil stays on one physical side). Backfill passes run along the spoil ridge
(its median lateral position, measured) with a :func:`planner.spec.targets.pile_target`
over the trench: the deficit of cover per station, at least ``MIN_TARGET``. The
schedule optimiser then turns the wheel the other way (the sign of beta flips)
and pushes the pile back.

No wheel of a backfill pass may come over the laid cable's corridor (the pass's
station check, planner.tasks.leads). Each way of driving has its own backfill
line (:func:`backfill_offsets`): the ridge's offset, moved out where the rover's
wheels at that offset would meet the corridor, on the stations and on the
straight leads beyond them. At a bend towards the spoil (the ridge on its
inside) the wheel a wheelbase ``L`` ahead of the trenching one cuts across the
route beyond the bend by about ``L sin(turn)`` (59 mm for the shipped route's
11.3 deg bends): the line swings out by that much, beyond the trench model's
lateral reach (its grid, 90 mm from the wheel), so the trench there cannot be
refilled from that side; measured on the shipped route with its spoil on the
left: the route from 0.35 m to 1.03 m is out of reach whichever way the pass is
driven, and after 6 backfill passes the cover is still short (-8 mm). Hence
``pile_side: outside`` for routes that bend both ways (the shipped one).
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.paths import arc_lengths, centre_poses_for, extend, offset, resample, right_normals, wheel_poses
from dynamics.terrain import evaluate_height
from planner.routes.keepout import KeepOut, distance_to_polyline
from planner.spec.targets import lateral_grid, one_side_target, pile_target
from planner.tasks.geometry import LEAD_STEP, across, along_poses
from planner.tasks.records import OVER_LAID_CABLE, PassRecord, TaskFailed
from planner.tasks.work import TaskRun
from planner.tasks.working import station_target

#: Smallest remaining depth / deficit a pass target asks for [m] (below it the trench model's blends
#: are not accurate: docs/trench.md, smooth-variant limits).
MIN_TARGET = 0.002

#: Smallest depth a dig pass's target asks for [m]. A pass asked for only the last few millimetres
#: picks a shallow, soil-returning schedule (the grousers' set-aside soil refills the trench, Sec. II-B-4)
#: while its wheels still sink ~14 mm and the walls slide back: measured on the shipped example, 4 mm
#: targets left the floor where it was; with 10 mm each pass gains.
MIN_DIG_TARGET = 0.010

#: The work (docs/multipass.md, Own work) of every dig and backfill pass and of the laid cable's corridor.
WORK = "cable"

#: Largest depth or height one pass's target asks for, as a fraction of the wheel radius.
MAX_TARGET_FRACTION = 0.4

#: Clearance [m] a backfill line keeps beyond the farthest reach of the cable corridor's marks (round-off room).
CORRIDOR_MARGIN = 0.002

#: Rounds of :func:`backfill_offsets` (each moves the line out where a wheel still meets the corridor).
OFFSET_ROUNDS = 40


def _side_sign(side: str) -> float:
    """+1 for right of travel, -1 for left."""
    return 1.0 if side == "right" else -1.0


def backfill_offsets(run: TaskRun, line: np.ndarray, base: float, sigma: float, direction: str) -> np.ndarray:
    """Lateral distance [m] per vertex of ``line`` of a backfill line that keeps every wheel off the cable corridor.

    ``line`` (N, 2): the prolonged route, in its own order; the backfill line is its
    offset ``sigma * d`` (sigma: +1 right of the route, -1 left, the pile side) driven
    ``direction`` ("forward": in ``line``'s order). Every LEAD_STEP along the pass's
    centre poses (:func:`planner.tasks.geometry.along_poses`, as the station check) and
    along the straight prolongations its leads may drive (``routes.max_lead`` before
    the first pose and beyond the last), each lookup point of each of the four wheels
    (:meth:`planner.routes.KeepOut.lookup`) must lie farther from the cable's axis
    than the corridor's marks reach (:meth:`planner.routes.KeepOut.corridor_reach`)
    plus ``h / sqrt(2)`` (the node a lookup reads) plus :data:`CORRIDOR_MARGIN`: then
    neither the station check nor a lead can find a wheel there. Starting from
    ``base`` everywhere, each round adds to the two vertices of a segment where a
    pose falls short its largest shortfall (on a lead, ``D`` out: to the end vertex
    the shortfall times ``segment / (segment + D)``, turning the end segment away),
    then shapes ``d``:

    * ahead, in the direction of travel, ``d`` falls back to ``base`` no faster than
      ``exp(-s / L)`` (L the wheelbase): a wheel L ahead of the trenching one sits at
      about ``d + L dd/ds`` (small angles), so this decay keeps it at ``base`` or
      beyond, where a steeper return would swing it back over the cable;
    * behind, ``d`` rises no steeper than 1:1 (the rover turns away from the cable).

    At a bend towards the pile side (the trenching wheel on the inside) the wheel ahead
    of it would cross the route beyond the bend: there the line swings out, on the side
    of the bend the pass approaches it from. Returns the last round's ``d``; whether it
    clears is the pass's own station check (the line is refused naming the wheel).
    """
    rover, h = run.task.rover, run.task.spacing
    keepout = run.keepout()
    need = keepout.corridor_reach(rover.wheel) + h / math.sqrt(2) + CORRIDOR_MARGIN
    lookups, _ = KeepOut.lookup(rover.wheel)
    arcs, n = arc_lengths(line), len(line)
    ahead = 1 if direction == "forward" else -1
    n_lead = int(math.floor(run.task.routes.max_lead / LEAD_STEP))
    d = np.full(n, float(base))
    for _ in range(OFFSET_ROUNDS):
        path = offset(line, sigma * d)
        poses = centre_poses_for(rover, run.task.trenching_wheel, path[::ahead])
        samples = np.array(list(along_poses(poses)))  # k, f, x, y, heading
        # the straight prolongations a lead may drive (routes.max_lead before the first and beyond the last pose),
        # as segment -1 and n - 1 with f the distance out
        out = np.arange(1, n_lead + 1) * LEAD_STEP
        leads = [np.column_stack([np.full(n_lead, k), out, pose[0] + sign * out * math.cos(pose[2]),
                                  pose[1] + sign * out * math.sin(pose[2]), np.full(n_lead, pose[2])])
                 for k, sign, pose in ((-1, -1.0, poses[0]), (n - 1, 1.0, poses[-1]))]
        samples = np.vstack([samples] + leads)
        heading = np.column_stack([np.cos(samples[:, 4]), np.sin(samples[:, 4])])
        gap = np.full(len(samples), np.inf)
        for xy in wheel_poses(rover, samples[:, 2:5]).values():
            for u in lookups:
                p = xy + u * heading
                gap = np.minimum(gap, distance_to_polyline(p[:, 0], p[:, 1], run.cable_route))
        short = need - gap
        if np.all(short <= 0):
            break
        seg = samples[:, 0].astype(int)
        add = np.zeros(n)
        for k in np.nonzero(short > 0)[0]:
            if seg[k] in (-1, n - 1):  # a lead: turn the end segment away, its end vertex out by the shortfall's angle
                j = 0 if seg[k] < 0 else n - 1  # in the pass's order
                step = float(np.linalg.norm(poses[j, :2] - poses[1 if j == 0 else n - 2, :2]))
                raise_ = [(j, short[k] * step / (step + samples[k, 1]))]
            else:  # a station: the segment's vertices, in the pass's order
                raise_ = [(j, short[k]) for j in (seg[k], seg[k] + 1)]
            for j, v in raise_:
                i = j if ahead > 0 else n - 1 - j
                add[i] = max(add[i], v)
        d = d + add
        order = range(n) if ahead > 0 else range(n - 1, -1, -1)
        prev = None
        for i in order:  # ahead: back to base no faster than exp(-s / L)
            if prev is not None:
                decay = math.exp(-abs(arcs[i] - arcs[prev]) / rover.wheelbase)
                d[i] = max(d[i], base + (d[prev] - base) * decay)
            prev = i
        prev = None
        for i in reversed(list(order)):  # behind: rise no steeper than 1:1
            if prev is not None:
                d[i] = max(d[i], d[prev] - abs(arcs[i] - arcs[prev]))
            prev = i
    return d


def pile_stretches(route, pile_side: str) -> list[tuple[np.ndarray, str]]:
    """The cable route (M, 2) [m] split into stretches of one spoil side: [(vertices (K, 2), side), ...].

    ``pile_side`` "left" or "right": one stretch, the whole route. "outside": the spoil
    on the outside of every bend (right of a left turn, left of a right turn), so that
    the backfill line runs on the outside of each bend: on the inside the rover's wheel
    a wheelbase ahead of (or behind) the trenching wheel would cut across the route
    beyond the bend (:func:`backfill_offsets`). Where two neighbouring bends turn
    opposite ways the route is cut half-way (by arc length) between them; the straight
    ends take the side of their nearest bend; a route without bends is one stretch on
    the left.
    """
    pts = np.asarray(route, dtype=float)
    if pile_side != "outside":
        return [(pts, pile_side)]
    u = np.diff(pts, axis=0)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    turn = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]  # sine of the turn at vertex i + 1, left positive
    bends = [(i + 1, "right" if t > 0 else "left") for i, t in enumerate(turn) if abs(t) > 1e-9]
    if not bends:
        return [(pts, "left")]
    arcs = arc_lengths(pts)
    # cut half-way (by arc length) between neighbouring bends that turn opposite ways
    cuts = [0.5 * (arcs[i] + arcs[j]) for (i, a), (j, b) in zip(bends[:-1], bends[1:]) if a != b]
    sides = [bends[0][1]] + [b for (_, a), (_, b) in zip(bends[:-1], bends[1:]) if a != b]
    out, lo = [], 0.0
    for side, hi in zip(sides, cuts + [arcs[-1]]):
        inner = pts[(arcs > lo + 1e-12) & (arcs < hi - 1e-12)]
        out.append((np.vstack([_point_at(pts, arcs, lo), inner, _point_at(pts, arcs, hi)]), side))
        lo = hi
    return out


def _point_at(pts: np.ndarray, arcs: np.ndarray, s: float) -> np.ndarray:
    """The polyline's point at arc length ``s`` [m]."""
    return np.array([np.interp(s, arcs, pts[:, 0]), np.interp(s, arcs, pts[:, 1])])


def plan_cable_burial(run: TaskRun) -> dict:
    """Carry out the cable burial on ``run``; returns the ``cable`` block of the result (raises TaskFailed)."""
    task, cable = run.task, run.task.cable
    wheel = task.rover.wheel
    route = resample(cable.route, task.station_spacing)
    # Passes run beyond the route's ends: a trench's end face slides in at the angle of repose, so the
    # full depth reaches the route's ends only if the cut goes on for depth / tan(phi) and a bit. A stretch
    # of one spoil side (pile_stretches) is a route of its own: its passes run beyond its ends too.
    reach = cable.required_depth / math.tan(task.soil.friction_angle) + 2 * task.spacing
    half = 0.5 * cable.diameter
    z0_route = across(run.initial_map, route, half, "mean")
    z_req = z0_route - cable.required_depth
    y = lateral_grid(wheel)
    cap = MAX_TARGET_FRACTION * wheel.radius
    block = {"route": np.round(route, 6).tolist(), "cover_required": cable.cover,
             "required_floor_depth": cable.required_depth}  # what is known so far, also for a failure
    bottom = min(cable.diameter + 0.004, 0.9 * cable.trench_width)
    stretches = []
    for part, side in pile_stretches(cable.route, cable.pile_side):
        pts = resample(part, task.station_spacing)
        stretches.append({"route": pts, "line": resample(extend(part, reach), task.station_spacing), "side": side,
                          "z_req": across(run.initial_map, pts, half, "mean") - cable.required_depth})
    if len(stretches) > 1:
        block["stretches"] = [{"side": st["side"], "from": np.round(st["route"][0], 6).tolist(),
                               "to": np.round(st["route"][-1], 6).tolist()} for st in stretches]

    def work(*args):
        try:
            run.working_pass(*args, work=WORK)  # dig and backfill passes work one trench and its spoil
        except TaskFailed as exc:  # a pass that cannot be done: report with what is known
            exc.details = exc.details or dict(block)
            raise

    def floor(run_: TaskRun, pts=route) -> np.ndarray:
        return across(run_.height_map, pts, half, "min")

    def on_line(st, values):
        """A stretch's route values carried to its (prolonged) line's stations: the nearest route point's."""
        arc_r, arc_l = arc_lengths(st["route"]), arc_lengths(st["line"]) - reach
        return np.interp(arc_l, arc_r, values)

    def where(pts, i):
        return f"({pts[i, 0]:.2f} m, {pts[i, 1]:.2f} m)"

    # -- dig -----------------------------------------------------------------------
    def dig_target_of(st):
        def dig_target(path, direction):
            remaining = on_line(st, np.clip(floor(run, st["route"]) - st["z_req"], MIN_DIG_TARGET, cap))
            if direction == "reverse":
                remaining = remaining[::-1]
            side = st["side"] if direction == "forward" else ("left" if st["side"] == "right" else "right")
            base = one_side_target(y, [0.0] * len(path), depth=float(remaining[0]), width=cable.trench_width,
                                   bottom_width=bottom, pile_side=side)
            rows = [one_side_target(y, [0.0], depth=float(d), width=cable.trench_width, bottom_width=bottom,
                                    pile_side=side).z[0] for d in remaining]
            return station_target(base, rows)
        return dig_target

    def dig_measure(run_, rec):
        f = floor(run_)
        return {"achieved_depth": (z0_route - f).tolist(), "required_depth": cable.required_depth,
                "shortfall_max": float(max(np.max(f - z_req), 0.0))}

    for st in stretches:
        for k in range(cable.dig_passes):
            if np.all(floor(run, st["route"]) <= st["z_req"] + 1e-9):
                break
            work("dig", st["line"], dig_target_of(st), dig_measure)
        short = floor(run, st["route"]) - st["z_req"]
        if np.any(short > 1e-9):
            i = int(np.argmax(short))
            raise TaskFailed("infeasible", f"dig: the trench floor is still {1e3 * short[i]:.1f} mm short of the "
                             f"required {1e3 * cable.required_depth:.1f} mm at {where(st['route'], i)} after "
                             f"{cable.dig_passes} dig passes (limits.dig_passes)", block)

    # -- lay -----------------------------------------------------------------------
    floor_at_lay = floor(run)
    top_z = floor_at_lay + cable.diameter
    for st in stretches:
        st["top_z"] = floor(run, st["route"]) + cable.diameter
    block.update(top_z=top_z.tolist(), floor_depth=(z0_route - floor_at_lay).tolist())
    run.cable_route, run.cable_half_width, run.cable_work = route, cable.corridor_half_width, WORK
    lay_path = np.column_stack([route, np.zeros(len(route))])
    run.lay(PassRecord("lay", lay_path, f"cable laid on the trench floor along {len(route)} route points",
                       achieved={"top_z": top_z.tolist()}))

    # -- backfill ------------------------------------------------------------------
    def cover(run_: TaskRun, st=None) -> np.ndarray:
        if st is None:
            return floor(run_) - top_z
        return floor(run_, st["route"]) - st["top_z"]

    def ridge_offset(st) -> float:
        """Median lateral distance [m] of the spoil ridge from a stretch's route, on its pile side."""
        pts, sigma = st["route"], _side_sign(st["side"])
        d = np.linspace(0.5 * cable.trench_width, 0.5 * cable.trench_width + 0.12, 49)
        nr = right_normals(pts)
        grid = pts[:, None, :] + sigma * d[None, :, None] * nr[:, None, :]
        z = evaluate_height(run.height_map, grid[..., 0], grid[..., 1])
        return float(np.median(d[np.argmax(z, axis=1)]))

    def backfill_measure(run_, rec):
        c = cover(run_)
        return {"achieved_cover": c.tolist(), "cover_required": cable.cover, "cover_min": float(c.min())}

    def fill_target_of(st, dist):
        sigma = _side_sign(st["side"])

        def fill_target(path, direction):
            # every station asks for at least MIN_TARGET: a station already covered that asked for nothing would
            # let the schedule throw the soil away from the trench there (a later pass undoing an earlier one)
            deficit = on_line(st, np.maximum(np.clip(cable.cover - cover(run, st), 0.0, cap), MIN_TARGET))
            d = dist[direction]
            if direction == "reverse":
                deficit, d = deficit[::-1], d[::-1]
            # the trench lies at -sigma d (right positive) of a wheel driving the route's way; where the line swings
            # out beyond the lateral grid, the band is the grid's last trench width towards the trench
            centre = -sigma * d * (1.0 if direction == "forward" else -1.0)
            edge = y[-1] - 0.5 * cable.trench_width
            centre = np.clip(centre, -edge, edge)
            band = (float(np.min(centre)) - 0.5 * cable.trench_width, float(np.max(centre)) + 0.5 * cable.trench_width)
            return pile_target(y, [0.0] * len(path), band=band, heights=deficit)
        return fill_target

    def distance_to(st) -> float:
        ends = st["line"][[0, -1]]
        return float(np.min(np.hypot(ends[:, 0] - run.pose[0], ends[:, 1] - run.pose[1])))

    passes = {id(st): 0 for st in stretches}
    while True:
        open_ = [st for st in stretches if np.any(cover(run, st) < cable.cover - 1e-9)
                 and passes[id(st)] < cable.backfill_passes]
        if not open_:
            break
        st = min(open_, key=distance_to)  # the nearest stretch that still lacks cover
        passes[id(st)] += 1
        sigma, line = _side_sign(st["side"]), st["line"]
        base = max(ridge_offset(st), 0.5 * cable.trench_width + 0.5 * wheel.width)
        # each way of driving has its own line: it swings out before the bends it meets with the wheel ahead
        dist = {direction: backfill_offsets(run, line, base, sigma, direction) for direction in ("forward", "reverse")}
        lines = {direction: offset(line, sigma * d) for direction, d in dist.items()}
        try:
            work("backfill", lines, fill_target_of(st, dist), backfill_measure)
        except TaskFailed as exc:
            if OVER_LAID_CABLE in exc.causes:
                exc.message = f"backfill: no backfill line keeps every wheel off the laid cable: {exc.message}"
                exc.args = (exc.message,)
            raise
    c = cover(run)
    if np.any(c < cable.cover - 1e-9):
        i = int(np.argmin(c))
        raise TaskFailed("infeasible", f"backfill: the cable has {1e3 * c[i]:.1f} mm of cover of the required "
                         f"{1e3 * cable.cover:.1f} mm at {where(route, i)} after "
                         f"{cable.backfill_passes} backfill passes (limits.backfill_passes)",
                         dict(block, cover=c.tolist()))
    return dict(block, cover=c.tolist())


__all__ = ["plan_cable_burial", "pile_stretches", "backfill_offsets", "MIN_TARGET", "MIN_DIG_TARGET", "MAX_TARGET_FRACTION"]
