"""The state of a task as it is carried out: terrain, rover pose, the passes so far; working passes and transits.

A task is a thin layer over the single-pass solver: every working pass is a
:class:`planner.problem.Problem` whose stations are arc lengths along the pass
and whose target is built from the terrain the pass meets, solved by
:func:`planner.schedule.solve` (and so verified on the exact models), then
carried out on the height map by :func:`dynamics.multipass.working_pass`.
Between working passes the rover transits with :func:`planner.routes.plan_route`.

Pass geometry. A working pass is the trenching wheel's path (``wheel_path``,
stations every ``station_spacing``). To get onto it the rover needs a pose from
which it can drive straight onto the pass: the wheels of a rover that works
the same line again roll in their own earlier ruts, which the transit checker
rightly forbids. So each pass has a **lead-in**: the rover's pose at the
pass's first station moved back along its heading, in 1 cm steps, until the
transit checker accepts it (at most ``routes.max_lead``), and a **lead-out**
likewise forward from its last station. Leads are straight, driven at the
transit speed, and checked (every centimetre) against the site and the
obstacles (the whole rover footprint) and against every keep-out but the
pass's own tracks. Transits and leads do not change the terrain (the routes
planner reads the height map; only working passes carve it).

Own work. Every working pass works one **work**, named by a key (the
``work`` of :meth:`TaskRun.working_pass`): ``"cable"`` for every dig and
backfill pass of a cable burial (the dig passes deepen one trench along one
line; the backfill passes, each on its own line along the spoil ridge, push
that trench's spoil back into it), ``"ramp"`` for every pile pass of a ramp
(the borrow lines on either side and the footprint they fill); by default the
pass's line itself (its coordinates: passes along the same line are one work).
After each pass the nodes it turned into trench or pile are labelled with its
work (:attr:`TaskRun.made_by`; a node that is neither any more loses its
label). The laid cable's corridor belongs to the cable's work.

Leads and the keep-out. The pass's **own tracks** (:meth:`TaskRun.own_nodes`)
are the trench and pile nodes that the transit checker's wheel lookups see from
the rover's four wheels over the pass's own stations
(:meth:`planner.routes.KeepOut.seen_nodes`: within the lookups' dilation radius
of the paths of the lookup points: for the K10 mini on a 10 mm grid up to 63 mm
beside a wheel's centre and 87 mm beyond it at the first and last stations),
i.e. what the pass drives over anyway (its line's trench and ruts from earlier
passes, the spoil it works), but those another work made; and the trench and
pile nodes the pass's own work made that the lookups see from the wheels over
the straight prolongations of the first and last poses (``routes.max_lead``
each way: where the pass's line goes on into its own work, as a stretch of a
cable route whose neighbouring stretch was dug first, planner.tasks.cable);
for the lead-out also every node the pass itself turned into trench or pile.
(A node no pass made, as on a map edited by hand, counts as the pass's own
where the stations see it, not beyond them.) The cable corridor is never the
pass's own on its leads.

Stations. Along the pass's stations (every ``LEAD_STEP``, all four wheels,
the trenching wheel too) no wheel may meet a trench or pile that is not the
pass's own, nor the laid cable's corridor (under every pass, the cable's own
backfill passes too: they work beside the cable, never over it). A direction
that would fails with which wheel meets what and where ("dig pass 2: no way
along the line: forward: wheel front-right enters the open trench, not the
pass's own work, with the rover at (0.200 m, -0.240 m), 0.01 m along the pass;
reverse: ..."; "backfill pass 4: no way along the line: forward: wheel
front-right enters the cable corridor, over the laid cable, with the rover at
..."); the other direction is tried. A cable's backfill lines are laid out so
that no wheel comes there (:func:`planner.tasks.cable.backfill_offsets`).
Own work is by work, not by place, so a line that met its own work elsewhere
would drive through it: a cable route that crosses itself or comes back beside
itself within the rover's reach (its track, a wheel's width and the trench's)
is refused when the spec is read (planner.tasks.spec).

Leads. At every pose of a lead no wheel may meet (with the transit checker's
conservative lookup) a trench or pile node that is not the pass's own, nor the
cable corridor: another trench or pile already dug beside or across the lead,
a corridor it would cross. A lead that would is stopped short of it: if the
transit checker accepts the last pose before it, the lead ends there (shorter
than the usual ``LEAD_MARGIN`` beyond the first accepted pose; the record's
message says so); otherwise that direction has no lead. The other keep-out does
not grow during the pass (what the pass turns into trench or pile is its own);
the lead-out's length, though, depends on the ruts and spoil the pass leaves, so
it is found after the pass. Of the directions, those whose lead-in is full are
tried first; with no lead-in either way the task fails naming the pass, the
wheel, the keep-out and where ("dig pass 2: no way along the line: forward: no
clear lead-in within 1.2 m (wheel rear-left enters the open trench, not the
pass's own tracks, with the rover at ...)"). A pass whose lead-out is found
blocked after it is undone (the height map as before it; its transit is not
driven) and the other direction tried; with neither, the task fails the same
way ("...: forward: no clear lead-out within 1.2 m (rover footprint hits
obstacle circle 0)").

Order. Each working pass can be driven either way along its line; of the
directions whose rover footprint clears the obstacles and whose stations meet
no other work (and, first, whose lead-in is full, above), the one whose lead-in
pose is nearest to the rover (Reeds-Shepp distance with the rover's turning
radius, OMPL's ``ReedsSheppStateSpace``) is planned first, the other if that
transit fails or its lead-out turns out blocked: a greedy nearest-start order
that turns dig and backfill passes into back-and-forth runs instead of
returning to the same end. (Formerly a direction whose lead-out met any
keep-out within ``routes.max_lead`` ranked last; the map's edge counts as
keep-out, so a lead-out that needs 0.13 m but would run off the site within
1.6 m sent the rover round to the other end: on the shipped cable burial its
first stretch's three dig passes all ran east, 12.28 m of transits, 5.47 m in
reverse, 534 s, 1750 J; now 5 dig passes back and forth, 7 transits of 6.44 m,
0.60 m in reverse, 401 s, 1401 J: docs/multipass.md.)
The transits are searched in that order first with a tenth of the check
budget (``QUICK_CHECKS`` x ``routes.max_checks`` per OMPL run): a search none of
whose runs reaches that budget (each found its route, or gave up on
``time_limit``) is the very search the full budget would give (the same seeds,
the same route) and is used; one that does is put back and, when no
direction's quick search has given a pass, searched again with the full budget,
in the same order. So a lead-in that cannot be reached costs a tenth of the
budget when the other direction's transit is quick, not the whole budget; the
order changes only where the nearest direction's transit needs more than a tenth
of the budget and the other's less (the other is driven), never on the shipped
tasks (their plans are the same as before).

Planning time. Every record's ``timing`` [s] says what was spent on it, and
the records add up to the task's ``totals.planning_time``: a transit's
``ompl`` is its own :func:`planner.routes.plan_route` call; a working pass's
``nlp`` and ``terrain`` are its schedule and its carving, and its ``ompl`` is
the transits tried for it that were not driven (the nearest direction's
transit that failed, or one whose pass was undone because its lead-out was
blocked; the undone pass's ``nlp`` and ``terrain`` are added to the pass
driven instead). With more than one direction tried the pass's
``timing.transit_attempts`` lists them (direction, outcome, ``ompl`` [s],
validity checks per OMPL run, the budget, and ``deferred`` for a quick search
put back, above). A transit that fails is not quick: each of its runs searches
until its check budget (or ``time_limit``). On the shipped cable burial
backfill pass 7's nearest lead-in (reverse, at (1.357 m, -0.151 m): the first
stretch's east end, among the ruts and spoil rows where the second stretch
begins) cannot be reached: with the full budget first that was 2 runs of
300 000 checks, about 22 s of the task's 24.5 s of OMPL time, booked on no
record; with the quick search first 2 runs of 30 000 checks, 2.1 s, and the
forward transit (1789 and 3078 checks) is driven as before (README, Where the
planning time goes).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from dynamics.multipass import PassOutcome, working_pass
from dynamics.paths import arc_lengths, centre_poses_for, extend, offset, resample, right_normals, wheel_poses  # noqa: F401
from dynamics.terrain import HeightMap, evaluate_height
from planner.problem import Problem, Target
from planner.tasks.spec import Task

#: Step [m] of the lead-in / lead-out search and of the footprint check along a pass.
LEAD_STEP = 0.01

#: A lead goes this far [m] beyond the first pose the transit checker accepts (every pose up to it
#: accepted too): the route search checks its states with a padded, stricter checker except within a
#: few steps of its start and goal, so a transit must not start or end on the edge of a rut.
LEAD_MARGIN = 0.05

#: Share of ``routes.max_checks`` a direction's transit is first searched with (module doc, Order): an
#: unreachable lead-in costs this share of the full budget before the other direction is tried.
QUICK_CHECKS = 0.1


@dataclass
class PassRecord:
    """One step of a task (SI): a working pass, a transit, or the lay-cable step.

    ``kind``: dig | lay | backfill | pile | transit. ``path``: (M, 3) rover centre
    poses [x, y, heading] (a working pass: lead-in, stations, lead-out).
    ``stations``: the working pass's schedule (arc s [m], t [s], s_t, beta_t_deg,
    s_d, sinkage [m]) and ``achieved`` what the terrain shows after it (floor depth
    or height per station, see the task). ``duration`` [s], ``energy`` [J],
    ``soil_moved`` [m^3], ``timing`` [s] by part (ompl, nlp, terrain; a
    working pass's ompl: the transits tried for it and not driven, module doc, Planning time).
    """

    kind: str
    path: np.ndarray
    message: str = ""
    wheel_path: np.ndarray | None = None
    stations: list = field(default_factory=list)
    achieved: dict = field(default_factory=dict)
    duration: float = 0.0
    energy: float = 0.0
    soil_moved: float = 0.0
    lead: tuple = (0.0, 0.0)
    direction: str = "forward"
    timing: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "message": self.message,
               "path": np.round(self.path, 6).tolist(), "duration": self.duration, "energy": self.energy,
               "soil_moved": self.soil_moved, "timing": self.timing}
        if self.kind != "transit":
            out["direction"] = self.direction
        if self.wheel_path is not None:
            out["wheel_path"] = np.round(self.wheel_path, 6).tolist()
        if self.kind in ("dig", "backfill", "pile"):
            out["lead_in"], out["lead_out"] = self.lead
            out["stations"] = self.stations
        out.update(self.achieved)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> PassRecord:
        """The inverse of :meth:`to_dict` (a record read back from result.json); unknown keys are ``achieved``."""
        known = {"kind", "message", "path", "duration", "energy", "soil_moved", "timing", "direction",
                 "wheel_path", "lead_in", "lead_out", "stations"}
        wheel_path = data.get("wheel_path")
        return cls(kind=data["kind"], path=np.asarray(data["path"], float).reshape(-1, 3),
                   message=data.get("message", ""),
                   wheel_path=None if wheel_path is None else np.asarray(wheel_path, float),
                   stations=list(data.get("stations", [])),
                   achieved={k: v for k, v in data.items() if k not in known},
                   duration=float(data.get("duration", 0.0)), energy=float(data.get("energy", 0.0)),
                   soil_moved=float(data.get("soil_moved", 0.0)),
                   lead=(float(data.get("lead_in", 0.0)), float(data.get("lead_out", 0.0))),
                   direction=data.get("direction", "forward"), timing=dict(data.get("timing", {})))


#: A :class:`TaskFailed` cause: some way of driving a pass was refused because a wheel would come over the laid
#: cable's corridor (the cable task words its failure after it).
OVER_LAID_CABLE = "over-laid-cable"


class TaskFailed(Exception):
    """A task that cannot be completed: ``status`` (infeasible, not-converged, ...) and a one-line message.

    ``causes``: what the failure came from, for the callers that word it (e.g. :data:`OVER_LAID_CABLE`).
    """

    def __init__(self, status: str, message: str, details: dict | None = None, causes=()):
        super().__init__(message)
        self.status, self.message, self.details = status, message, details or {}
        self.causes = frozenset(causes)


def along_poses(poses: np.ndarray):
    """(k, f, x, y, heading) every LEAD_STEP along centre poses (N, 3): segment k, fraction f in [0, 1].

    The heading turns the short way between neighbouring poses (headings from
    arctan2 jump by 2 pi where a path runs along -x; a plain linear blend would
    sweep the rover through a half turn between two stations 1 cm apart).
    """
    for k, (a, b) in enumerate(zip(poses[:-1], poses[1:])):
        n = max(1, math.ceil(np.linalg.norm(b[:2] - a[:2]) / LEAD_STEP))
        turn = math.remainder(b[2] - a[2], 2 * math.pi)
        for i in range(n + 1):
            f = i / n
            x, y = a[:2] + (b[:2] - a[:2]) * f
            yield k, f, float(x), float(y), float(a[2] + turn * f)


def across(height_map: HeightMap, path, half_width: float, reduce: str, n: int = 9) -> np.ndarray:
    """Surface [m] at each vertex reduced (min / max / mean) over ``n`` points across it within +-half_width."""
    p = np.asarray(path, dtype=float)
    nr = right_normals(p)
    d = np.linspace(-half_width, half_width, n)
    pts = p[:, None, :] + d[None, :, None] * nr[:, None, :]
    z = evaluate_height(height_map, pts[..., 0], pts[..., 1])
    return getattr(np, reduce)(z, axis=1)


class TaskRun:
    """A task being carried out: the terrain, the rover's pose and the records so far."""

    def __init__(self, task: Task, on_record=None):
        """``on_record(record)``, if given, is called with each step as it is completed (progress)."""
        from planner.routes import Footprint, Site

        self.task = task
        self.on_record = on_record
        self.site = Site(task.x_range, task.y_range, circles=task.circles, polygons=task.polygons)
        self.footprint = Footprint.of(task.rover)
        h = task.spacing  # the map reaches one node beyond the site (no round-off at its edges)
        self.height_map = HeightMap.flat((task.x_range[0] - h, task.x_range[1] + h),
                                         (task.y_range[0] - h, task.y_range[1] + h), h)
        self.z0 = np.array(self.height_map.z)
        self.pose = tuple(float(v) for v in task.start)
        self.records: list[PassRecord] = []
        self.cable_route: np.ndarray | None = None
        self.cable_half_width = 0.0
        self.cable_work = None  # the work that laid the cable: its passes work beside the corridor
        self.timing = {"ompl": 0.0, "nlp": 0.0, "terrain": 0.0}
        self.n_working = 0
        self.snapshots: list = []  # (label, z) after each working pass, for the pass-by-pass strip
        # The work each trench or pile node belongs to (module doc, Own work): 1 + the index in ``works``
        # of the work of the pass that turned it into trench or pile; 0 for none.
        self.works: list = []
        self.made_by = np.zeros(self.height_map.z.shape, dtype=np.int32)
        why = self.site.footprint_violation(self.footprint, *self.pose)
        if why is not None:
            raise TaskFailed("infeasible", f"start pose ({self.pose[0]:g} m, {self.pose[1]:g} m): rover footprint {why}")

    # -- terrain and keep-out -------------------------------------------------------
    @property
    def initial_map(self) -> HeightMap:
        hm = self.height_map
        return HeightMap(hm.x0, hm.y0, hm.spacing, self.z0)

    def keepout(self):
        from planner.routes import KeepOut

        r = self.task.routes
        return KeepOut(self.height_map, self.z0, trench_depth=r.trench_depth, pile_height=r.pile_height,
                       cable_route=self.cable_route, cable_half_width=self.cable_half_width)

    def checker(self):
        """The transit validity checker on the current terrain (no wheel may enter trenches, piles, the corridor)."""
        from planner.routes.propagate import TerrainRover
        from planner.routes.traction import traction_table
        from planner.routes.validity import RouteChecker

        t = self.task
        terrain = TerrainRover(t.rover, self.height_map, traction_table(t.soil, t.rover), 0.005)
        return RouteChecker(self.site, self.keepout(), terrain, exempt_wheels=(),
                            traction_margin=t.routes.traction_margin)

    def work_id(self, work) -> int:
        """The label (>= 1) of ``work`` (any hashable key naming what a pass works) in :attr:`made_by`."""
        if work not in self.works:
            self.works.append(work)
        return self.works.index(work) + 1

    def own_nodes(self, poses: np.ndarray, before: np.ndarray | None = None, work=None) -> np.ndarray:
        """The pass's own tracks: the node mask (nx, ny) its stations and leads may run over (module doc).

        The nodes the transit checker's trench and pile lookups see from the rover's wheels
        over the pass's centre ``poses`` (N, 3) (:meth:`planner.routes.KeepOut.seen_nodes`:
        what the pass itself drives over) but those that another work's passes made (with
        ``work``, the key of this pass's work: :meth:`work_id`); and, with ``before`` (the
        trench-or-pile node mask before the pass), the nodes the pass itself turned into
        trench or pile.
        """
        ko, rover = self.keepout(), self.task.rover
        own = np.zeros(ko.height_map.z.shape, dtype=bool)
        for xy in wheel_poses(rover, poses).values():
            own |= ko.seen_nodes(rover.wheel, np.column_stack([xy, poses[:, 2]]))
        if work is not None:
            mine = self.made_by == self.work_id(work)
            own &= (self.made_by == 0) | mine
            # straight on beyond the first and last stations (as far as a lead may go): the trench and spoil
            # this work made there, where the pass's line goes on into its own work (a stretch of a cable
            # route whose neighbouring stretch was dug first)
            n = self.task.routes.max_lead
            for pose, sign in ((poses[0], -1.0), (poses[-1], 1.0)):
                ends = np.array([pose, [pose[0] + sign * n * math.cos(pose[2]), pose[1] + sign * n * math.sin(pose[2]),
                                        pose[2]]])
                for xy in wheel_poses(rover, ends).values():
                    own |= ko.seen_nodes(rover.wheel, np.column_stack([xy, ends[:, 2]])) & mine
        if before is not None:
            trench, pile = ko.node_masks()
            own |= (trench | pile) & ~before
        return own

    def mark_work(self, before: np.ndarray, work) -> None:
        """After a pass of ``work``: label the nodes it turned into trench or pile (``before``: the mask before it).

        Nodes that are no longer trench or pile lose their label; the others keep theirs.
        """
        trench, pile = self.keepout().node_masks()
        now = trench | pile
        self.made_by[~now] = 0
        self.made_by[now & ~before] = self.work_id(work)

    def lead_checker(self, own: np.ndarray, base, corridor: bool = True):
        """``base`` (the transit checker) with the pass's ``own`` nodes exempt from its keep-out: the leads' check.

        ``corridor=False``: without the cable corridor (a pass's stations are checked against the
        trench and pile of other works first, then against the corridor, each said in its own words).
        """
        from planner.routes.validity import RouteChecker

        keepout = replace(base.keepout, exempt=own) if corridor else replace(base.keepout, exempt=own, cable_route=None)
        return RouteChecker(self.site, keepout, base.terrain,
                            exempt_wheels=base.exempt_wheels, traction_margin=base.traction_margin)

    # -- geometry of a pass ---------------------------------------------------------
    def footprint_clear(self, poses: np.ndarray) -> str | None:
        """None if the rover footprint clears the site and obstacles along the poses (every LEAD_STEP), else why."""
        for _, _, x, y, yaw in along_poses(poses):
            why = self.site.footprint_violation(self.footprint, x, y, yaw)
            if why is not None:
                return f"rover footprint {why} at ({x:.3f} m, {y:.3f} m)"
        return None

    def stations_clear(self, poses: np.ndarray, other, whose: str | None = "not the pass's own work") -> str | None:
        """None if no wheel meets ``other``'s keep-out along the pass's centre ``poses`` (every LEAD_STEP), else why.

        ``other`` is the :meth:`lead_checker` (the pass's own tracks exempt): a trench or pile
        of another work, or the cable corridor, under the pass's stations. ``whose``: said
        after what the wheel meets (None: nothing).
        """
        arcs = arc_lengths(poses[:, :2])
        for k, f, x, y, yaw in along_poses(poses):
            why = other.wheel_violation(x, y, yaw)
            if why is not None:
                return (f"{why}{', ' + whose if whose else ''}, with the rover at ({x:.3f} m, {y:.3f} m), "
                        f"{arcs[k] + f * (arcs[k + 1] - arcs[k]):.2f} m along the pass")
        return None

    def blocked(self, pose, sign: int, other, n: int) -> tuple[int | None, str | None]:
        """First step k in 1..n (LEAD_STEP each, back: sign -1, on: +1) at which a wheel meets ``other``'s keep-out.

        (k, why) or (None, None); ``other`` is the :meth:`lead_checker` (the pass's own tracks exempt).
        """
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        for k in range(1, n + 1):
            d = k * LEAD_STEP
            why = other.wheel_violation(x + sign * d * c, y + sign * d * s, yaw)
            if why is not None:
                where = "before the first" if sign < 0 else "beyond the last"
                return k, (f"{why}, not the pass's own tracks, with the rover at "
                           f"({x + sign * d * c:.3f} m, {y + sign * d * s:.3f} m), {d:.2f} m {where} station")
        return None, None

    def lead(self, pose, sign: int, checker, other=None) -> tuple[float, str | None, str]:
        """Shortest straight lead [m] from ``pose`` (back: sign -1, on: +1) to a pose the transit checker accepts.

        (lead, None, note) or (nan, why, ""). With ``other`` (:meth:`lead_checker`) no wheel
        on the lead may meet a keep-out that is not the pass's own: the lead stops short of
        it, ending on the last pose before it if the transit checker accepts that one
        (shorter than LEAD_MARGIN beyond the first accepted pose; ``note`` says so).
        """
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        n = int(math.floor(self.task.routes.max_lead / LEAD_STEP))
        margin = int(round(LEAD_MARGIN / LEAD_STEP))
        k_block, why_block = self.blocked(pose, sign, other, n) if other is not None else (None, None)
        limit = n if k_block is None else k_block - 1
        last, first_ok = None, None
        for k in range(limit + 1):
            d = k * LEAD_STEP
            p = (x + sign * d * c, y + sign * d * s, yaw)
            why = self.site.footprint_violation(self.footprint, *p)
            if why is not None:
                return math.nan, f"rover footprint {why}", ""
            last = checker.violation(*p)
            if last is None:
                first_ok = k if first_ok is None else first_ok
                if k - first_ok >= margin:
                    return d, None, ""
            else:
                first_ok = None
        if k_block is None:
            return math.nan, last, ""
        if first_ok is not None:
            return limit * LEAD_STEP, None, f"shortened to {limit * LEAD_STEP:.2f} m: {why_block}"
        return math.nan, why_block, ""

    @staticmethod
    def _along(pose, d: float):
        x, y, yaw = pose
        return (x + d * math.cos(yaw), y + d * math.sin(yaw), yaw)

    def _rs_distance(self, a, b) -> float:
        from ompl import base as ob

        from planner.routes.shorten import set_pose

        space = ob.ReedsSheppStateSpace(1.0 / self.task.routes.max_curvature)
        sa, sb = space.allocState(), space.allocState()
        set_pose(sa, a)
        set_pose(sb, b)
        return float(space.distance(sa, sb))

    # -- transits -----------------------------------------------------------------
    def transit(self, goal, max_checks: int | None = None):
        """Plan a transit from the rover's pose to ``goal``: (the record, or why there is none; the RoutePlan or None).

        The plan's OMPL time is added to :attr:`timing`; the record's ``timing`` holds it too
        (a caller that does not keep the record books that time elsewhere: :meth:`working_pass`).
        ``max_checks``: the search's check budget per run (None: ``routes.max_checks``).
        """
        from planner.routes import plan_route

        t, r = self.task, self.task.routes
        if math.hypot(goal[0] - self.pose[0], goal[1] - self.pose[1]) <= r.goal_tolerance and \
                abs(math.remainder(goal[2] - self.pose[2], 2 * math.pi)) <= r.goal_tolerance_yaw:
            return PassRecord("transit", np.array([self.pose]), "already there"), None
        plan = plan_route(self.site, self.keepout(), t.rover, t.soil, self.pose, goal,
                          goal_tolerance=(r.goal_tolerance, r.goal_tolerance_yaw), trenching_wheel=None,
                          seed=t.seed + len(self.records), runs=r.runs, time_limit=r.time_limit,
                          max_checks=r.max_checks if max_checks is None else max_checks,
                          planner=r.planner, traction_margin=r.traction_margin, max_speed=r.max_speed,
                          max_curvature=r.max_curvature, reverse_cost=r.reverse_cost)
        self.timing["ompl"] += plan.planning_time
        if not plan.ok:
            return plan.message, plan
        return PassRecord("transit", plan.path, plan.message, duration=plan.duration,
                          energy=float(plan.energy or 0.0), timing={"ompl": plan.planning_time}), plan

    # -- working passes -------------------------------------------------------------
    def working_pass(self, kind: str, line, make_target, measure, *, reversible: bool = True,
                     work=None) -> PassRecord:
        """Plan and carry out one working pass along ``line`` (the trenching wheel's path, either direction).

        ``line``: (N, 2) [m], driven either way; or a dict direction ("forward", "reverse") ->
        (N, 2), each in the forward order, when the two ways of driving need lines of their own
        (a cable's backfill: :func:`planner.tasks.cable.backfill_offsets`).
        ``make_target(wheel_path, direction) -> Target`` builds the pass's target from the
        current terrain (lateral y right of travel); ``measure(run) -> dict`` is what the
        terrain shows after it (stored in the record's ``achieved``). ``work`` (a hashable
        key) names what the pass works (module doc, Own work): passes of one work may drive
        over each other's trenches and piles; None: the line itself (its coordinates).
        """
        t = self.task
        lines = dict(line) if isinstance(line, dict) else {"forward": line, "reverse": line}
        if not reversible:
            lines.pop("reverse", None)
        if work is None:
            work = ("line", np.round(np.asarray(next(iter(lines.values())), dtype=float), 9).tobytes())
        label = f"{kind} pass {self.n_working + 1}"
        candidates, reasons, causes = [], [], set()
        checker = self.checker()
        for direction, forward_order in lines.items():
            path = np.asarray(forward_order, dtype=float)[::-1 if direction == "reverse" else 1]
            poses = centre_poses_for(t.rover, t.trenching_wheel, path)
            why = self.footprint_clear(poses)
            if why is not None:
                reasons.append(f"{direction}: {why}")
                continue
            own = self.own_nodes(poses, work=work)
            other = self.lead_checker(own, checker)
            # another work's trench or pile under the stations, then the laid cable's corridor (kept out
            # under every pass, the cable's own backfill passes too: no wheel drives over the laid cable)
            plain = other if self.cable_route is None else self.lead_checker(own, checker, corridor=False)
            why = self.stations_clear(poses, plain)
            if why is None and self.cable_route is not None:
                why = self.stations_clear(poses, other, whose="over the laid cable")
                if why is not None:
                    causes.add(OVER_LAID_CABLE)
            if why is not None:
                reasons.append(f"{direction}: {why}")
                continue
            d_in, why_in, note_in = self.lead(tuple(poses[0]), -1, checker, other)
            if why_in is not None:
                reasons.append(f"{direction}: no clear lead-in within {t.routes.max_lead:g} m ({why_in})")
                continue
            pre = self._along(tuple(poses[0]), -d_in)
            tier = int(bool(note_in))  # a direction with a full lead-in first
            candidates.append((tier, self._rs_distance(self.pose, pre), direction, path, poses, d_in, note_in, pre))
        if not candidates:
            raise TaskFailed("infeasible", f"{label}: no way along the line: " + "; ".join(reasons), causes=causes)
        candidates.sort(key=lambda c: c[:2])
        done = None
        # Work spent on directions not taken (a transit that failed; a transit planned and a pass carried out
        # whose lead-out then turned out blocked): booked on this pass's record, so that the records' timings
        # add up to the task's (module doc, Planning time).
        spent, attempts = {"ompl": 0.0, "nlp": 0.0, "terrain": 0.0}, []
        # Each direction's transit is first searched with a small check budget (module doc, Order): a result
        # no run of which reached that budget is the one the full budget gives, and is used; the others are
        # searched again with the full budget, in the same order, once no direction's quick search was.
        quick = max(1, int(t.routes.max_checks * QUICK_CHECKS))
        queue = [(c, quick) for c in candidates]
        while queue:
            candidate, budget = queue.pop(0)
            _, _, direction, path, poses, d_in, note_in, pre = candidate
            transit, plan = self.transit(pre, max_checks=budget)
            attempt = {"direction": direction, "ompl": 0.0 if plan is None else plan.planning_time,
                       "checks": [] if plan is None else list(plan.stats.get("checks", [])), "max_checks": budget}
            attempts.append(attempt)
            if budget < t.routes.max_checks and max(attempt["checks"], default=0) >= budget:
                # a run stopped on the small budget: not conclusive (found or not), again with the full budget, later
                attempt["outcome"] = "deferred"
                spent["ompl"] += attempt["ompl"]
                queue.append((candidate, t.routes.max_checks))
                continue
            if not isinstance(transit, PassRecord):
                attempt["outcome"] = "transit failed"
                spent["ompl"] += attempt["ompl"]
                reasons.append(f"{direction}: transit failed: {transit}")
                continue
            before = dict(self.timing)
            done = self._carry_out(label, kind, path, direction, poses, make_target, work)
            if isinstance(done, str):  # its lead-out is blocked: undone (the terrain as before it), the other way next
                attempt["outcome"] = "lead-out blocked"
                spent["ompl"] += attempt["ompl"]
                for part in ("nlp", "terrain"):
                    spent[part] += self.timing[part] - before[part]
                reasons.append(f"{direction}: no clear lead-out within {t.routes.max_lead:g} m ({done})")
                queue = [q for q in queue if q[0][2] != direction]
                continue
            attempt["outcome"] = "driven"
            break
        if not isinstance(done, tuple):
            raise TaskFailed("infeasible", f"{label}: " + "; ".join(reasons))
        if len(transit.path) > 1:
            self.add(transit)
        arcs, result, energy, outcome, nlp_time, terrain_time, d_out, note_out = done
        post = self._along(tuple(poses[-1]), d_out)
        full = np.vstack([[pre], poses, [post]])
        why = self.footprint_clear(full)
        if why is not None:  # the leads themselves (the stations were checked above)
            raise TaskFailed("infeasible", f"{label}: lead: {why}")
        self.pose = post
        self.n_working += 1
        stations = [{"s": float(a), "t": float(a / t.speed), "s_t": float(st.s_t), "beta_t_deg": float(st.beta_t_deg),
                     "s_d": float(st.s_d), "sinkage": float(st.sinkage), "planned_depth": float(st.depth)}
                    for a, st in zip(arcs, result.stations)]
        notes = "".join(f"; {name} {note}" for name, note in (("lead-in", note_in), ("lead-out", note_out)) if note)
        rec = PassRecord(kind, full, f"{label} ({direction}): {result.message}{notes}", wheel_path=path,
                         stations=stations,
                         duration=float(arcs[-1] / t.speed + (d_in + d_out) / t.routes.max_speed),
                         energy=float(energy), soil_moved=float(outcome.displaced_volume), lead=(d_in, d_out),
                         direction=direction,
                         timing={"ompl": spent["ompl"], "nlp": nlp_time + spent["nlp"],
                                 "terrain": terrain_time + spent["terrain"],
                                 "relax_iterations": outcome.relax.iterations})
        if len(attempts) > 1:
            rec.timing["transit_attempts"] = attempts
        rec.achieved = measure(self, rec)
        self.add(rec)
        self.snapshots.append((f"{self.n_working}: {kind} ({direction})", np.array(self.height_map.z)))
        return rec

    def _carry_out(self, label: str, kind: str, path, direction: str, poses: np.ndarray, make_target, work):
        """Schedule and carry out one way of a working pass on the terrain, then find its lead-out.

        The schedule tuple (arcs, result, energy, outcome, nlp_time, terrain_time, d_out,
        note_out) with the terrain and the work labels updated; or, if the lead-out is
        blocked, why (a string) with the pass undone: the height map as before it (nothing
        else is changed before the lead-out is known). A schedule the solver cannot give
        raises TaskFailed.
        """
        from planner.schedule import schedule_objective, solve

        t = self.task
        arcs = arc_lengths(path)
        target = make_target(path, direction)  # the schedule on the terrain this pass meets
        problem = self.pass_problem(f"{t.name}-{kind}-{self.n_working + 1}", arcs, target)
        t0 = time.perf_counter()
        result = solve(problem)
        nlp_time = time.perf_counter() - t0
        self.timing["nlp"] += nlp_time
        # A verified schedule is what a pass needs: whether it reaches the pass's own target is judged
        # on the map by the task (a dig pass asked for more than one pass can dig still deepens).
        if result.status not in ("success", "target-not-reached"):
            raise TaskFailed("infeasible" if result.status == "infeasible" else result.status,
                             f"{label}: the schedule solver says {result.status}: {result.message}")
        s_t, s_d = result.column("s_t"), result.column("s_d")
        beta_t = np.clip(np.radians(result.column("beta_t_deg")), -0.5 * np.pi, 0.5 * np.pi)  # deg round trip
        energy = schedule_objective(problem, s_t, beta_t, s_d, exact=True)["energy"]
        trench, pile = self.keepout().node_masks()
        before = trench | pile
        t0 = time.perf_counter()
        outcome: PassOutcome = working_pass(self.height_map, t.soil, t.rover, poses, t.trenching_wheel, s_t, beta_t,
                                            s_d, model=t.solver.model, trench_model=t.trench_model)
        terrain_time = time.perf_counter() - t0
        self.timing["terrain"] += terrain_time
        undo, self.height_map = self.height_map, outcome.height_map
        checker = self.checker()
        d_out, why_out, note_out = self.lead(tuple(poses[-1]), +1, checker,
                                             self.lead_checker(self.own_nodes(poses, before, work), checker))
        if why_out is not None:
            self.height_map = undo
            return why_out
        self.mark_work(before, work)
        return arcs, result, energy, outcome, nlp_time, terrain_time, d_out, note_out

    def pass_problem(self, name: str, arcs: np.ndarray, target: Target) -> Problem:
        t = self.task
        return Problem(name=name, soil=t.soil, rover=t.rover, trenching_wheel=t.trenching_wheel,
                       stations=tuple(float(a) for a in arcs), speed=t.speed, target=target,
                       constraints=t.constraints, weights=t.weights, solver=t.solver,
                       trench_model=t.trench_model, description=f"working pass of task {t.name}")

    def lay(self, record: PassRecord) -> None:
        self.add(record)

    def add(self, record: PassRecord) -> None:
        """Append a completed step (and report it to ``on_record``)."""
        self.records.append(record)
        if self.on_record is not None:
            self.on_record(record)

    # -- totals --------------------------------------------------------------------
    def totals(self) -> dict:
        working = [r for r in self.records if r.kind in ("dig", "backfill", "pile")]
        return {"time": float(sum(r.duration for r in self.records)),
                "energy": float(sum(r.energy for r in self.records)),
                "soil_moved": float(sum(r.soil_moved for r in self.records)),
                "passes": len(working),
                "transits": sum(1 for r in self.records if r.kind == "transit"),
                "planning_time": dict(self.timing)}


def station_target(base: Target, rows) -> Target:
    """``base`` with one target row per station (the weights and grid kept)."""
    return replace(base, z=tuple(tuple(float(v) for v in row) for row in rows))


__all__ = ["PassRecord", "TaskFailed", "TaskRun", "resample", "extend", "offset", "right_normals", "arc_lengths",
           "across", "station_target", "LEAD_STEP"]
