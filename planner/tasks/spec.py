"""YAML task specs (``task: cable_burial`` / ``task: ramp``): pydantic schema and the typed :class:`Task`.

A task spec shares soil, rover, trenching wheel, constraints, objective and
solver options with the single-pass spec (:mod:`planner.spec`: the same
classes, the same ranges) and adds the work site, the rover's start pose, the
working-pass layout, the transit options and the task itself. SI throughout,
angles in degrees in ``*_deg`` fields. Unknown keys, wrong types and
out-of-range values are one line naming the YAML path and the allowed range
(:class:`planner.spec.SpecError`, exit 2)::

    cable_burial:
      task: cable_burial
      soil: toyoura
      rover: k10-mini
      trenching_wheel: rear-right
      site: {x_range: [-1.2, 3.4], y_range: [-0.7, 0.8], spacing: 0.01, circles: [[1.0, 0.45, 0.12]]}
      start: {x: -0.8, y: 0.5, heading_deg: 0}
      cable: {route: [[0, 0], [1, -0.1], [2, 0]], diameter: 0.01, cover: 0.015}

See docs/multipass.md for every key.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from pydantic import field_validator, model_validator
from pydantic_core import PydanticCustomError

from dynamics.params import DEG, Rover, Soil
from dynamics.paths import arc_lengths, resample
from dynamics.trench import DEFAULT_TRENCH_MODEL
from planner.problem import Constraints, SolverOptions, Weights
from planner.result import _jsonable
from planner.routes.options import RouteOptions
from planner.routes.site import _segments_cross
from planner.errors import SpecError
from planner.spec.fields import Model, ranged, ranged_int
from planner.spec.options import ConstraintsSpec, ObjectiveSpec, SolverSpec
from planner.spec.schema import BaseSpec

Coord = ranged(-1e3, 1e3, unit="m")
Point = tuple[Coord, Coord]


def _ordered_range(v):
    if not v[0] < v[1]:
        raise PydanticCustomError("order", "need min < max")
    return v


def _polyline(pts, least: int, what: str):
    if len(pts) < least:
        raise PydanticCustomError("points", f"need at least {least} points [x, y] ({what})")
    for a, b in zip(pts, pts[1:]):
        if math.hypot(b[0] - a[0], b[1] - a[1]) < 1e-6:
            raise PydanticCustomError("points", "consecutive points must differ")
    return pts


#: Most height-map nodes a site may have (a 20 m x 20 m site at 1 cm; each map is 8 bytes a node and a
#: task keeps several): a site of kilometres at 2 mm asked numpy for terabytes, a MemoryError traceback.
MAX_SITE_NODES = 4_000_000


def _simple_polygon(pts):
    """A polygon with area whose edges do not cross (a bowtie footprint was solved as two triangles)."""
    n = len(pts)
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue  # neighbours through the closing edge
            if _segments_cross(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]):
                raise PydanticCustomError("polygon", f"edges {i} and {j} cross: allowed a simple polygon "
                                          "(edges meet only at their shared corners)")
    area = 0.5 * sum(pts[k][0] * pts[(k + 1) % n][1] - pts[(k + 1) % n][0] * pts[k][1] for k in range(n))
    if abs(area) < 1e-12:
        raise PydanticCustomError("polygon", "the points enclose no area (a polygon needs three not in a line)")
    return pts


class SiteSpec(Model):
    """The work site [m]: its rectangle, the height-map spacing, circular and polygonal obstacles."""

    x_range: tuple[Coord, Coord]
    y_range: tuple[Coord, Coord]
    spacing: ranged(0.002, 0.05, unit="m") = 0.01
    circles: list[tuple[Coord, Coord, ranged(0.0, 100.0, lo_open=True, unit="m")]] = []
    polygons: list[list[Point]] = []

    _order = field_validator("x_range", "y_range")(_ordered_range)

    @field_validator("polygons")
    @classmethod
    def _polygons(cls, polys):
        for p in polys:
            _simple_polygon(_polyline(p, 3, "a polygon"))
        return polys

    @model_validator(mode="after")
    def _nodes(self):
        (xl, xh), (yl, yh) = self.x_range, self.y_range
        n = (math.floor((xh - xl) / self.spacing) + 2) * (math.floor((yh - yl) / self.spacing) + 2)
        if n > MAX_SITE_NODES:
            raise PydanticCustomError(
                "site_nodes", f"x_range x y_range at spacing {self.spacing:g} m is {n:.3g} height-map nodes: "
                f"allowed at most {MAX_SITE_NODES:.3g} (a smaller site or a coarser spacing)")
        return self


class PoseSpec(Model):
    """A rover pose: centre (x, y) [m] and heading [deg] counter-clockwise from +x."""

    x: Coord
    y: Coord
    heading_deg: ranged(-360.0, 360.0, unit="deg") = 0.0


class PassesSpec(Model):
    """Working passes: speed of travel [m/s] and the schedule's station spacing along the pass [m]."""

    speed: ranged(0.0, 1.0, lo_open=True, unit="m/s") = 0.03
    station_spacing: ranged(0.01, 1.0, unit="m") = 0.05


@dataclass(frozen=True)
class TransitOptions:
    """A task's transits (SI, radians): the route search, handed to :func:`planner.routes.plan_route`
    whole, the wheels' no-go thresholds between passes and the longest lead; the ``routes:`` section."""

    search: RouteOptions = RouteOptions()
    trench_depth: float = 0.015
    pile_height: float = 0.015
    max_lead: float = 1.2

    def to_dict(self) -> dict:
        """The ``routes`` of a task result's ``problem``: the spec section's keys, in its order (angles in rad)."""
        s = self.search
        return {"planner": s.planner, "runs": s.runs, "time_limit": s.time_limit, "max_checks": s.max_checks,
                "max_speed": s.max_speed, "max_curvature": s.max_curvature, "trench_depth": self.trench_depth,
                "pile_height": self.pile_height, "goal_tolerance": s.goal_tolerance,
                "goal_tolerance_yaw": s.goal_tolerance_yaw, "traction_margin": s.traction_margin,
                "max_lead": self.max_lead, "reverse_cost": s.reverse_cost}


_RO, _TO = RouteOptions(), TransitOptions()


class RoutesSpec(Model):
    """Transits (planner.routes, OMPL) and the no-go thresholds of the wheels between passes."""

    planner: Literal["RRT", "EST", "KPIECE1"] = _RO.planner
    runs: ranged_int(1, 50) = _RO.runs
    time_limit: ranged(0.0, 600.0, lo_open=True, unit="s") = _RO.time_limit
    # The budget that makes a seeded plan repeat: a run stops after this many validity checks however
    # loaded the machine is; time_limit is only a safety net behind it.
    max_checks: ranged_int(1000, 10**8) = _RO.max_checks
    max_speed: ranged(0.0, 2.0, lo_open=True, unit="m/s") = _RO.max_speed
    max_curvature: ranged(0.0, 100.0, lo_open=True, unit="1/m") = _RO.max_curvature
    trench_depth: ranged(0.0, 1.0, lo_open=True, unit="m") = _TO.trench_depth
    pile_height: ranged(0.0, 1.0, lo_open=True, unit="m") = _TO.pile_height
    goal_tolerance: ranged(0.0, 1.0, lo_open=True, unit="m") = _RO.goal_tolerance
    goal_tolerance_deg: ranged(0.0, 180.0, lo_open=True, unit="deg") = math.degrees(_RO.goal_tolerance_yaw)
    traction_margin: ranged(-1e4, 1e4, unit="N") = _RO.traction_margin
    max_lead: ranged(0.0, 10.0, lo_open=True, unit="m") = _TO.max_lead
    # A reverse metre counts this many forward ones when transits are chosen and shortened.
    reverse_cost: ranged(1.0, 100.0) = _RO.reverse_cost


class CableSpec(Model):
    """The cable: its route [[x, y], ...] [m], diameter [m], the cover [m] it needs above its top."""

    route: list[Point]
    diameter: ranged(0.0, 0.2, lo_open=True, unit="m")
    cover: ranged(0.0, 0.5, lo_open=True, unit="m")
    pile_side: Literal["left", "right", "outside"] = "left"
    trench_width: ranged(0.0, 1.0, lo_open=True, unit="m") | None = None
    depth_margin: ranged(0.0, 0.1, unit="m") = 0.003
    corridor_half_width: ranged(0.0, 0.5, unit="m") | None = None

    @field_validator("route")
    @classmethod
    def _route(cls, pts):
        return _polyline(pts, 2, "a polyline")


class CableLimits(Model):
    dig_passes: ranged_int(1, 100) = 6
    backfill_passes: ranged_int(1, 100) = 8


class RampGeometrySpec(Model):
    """The ramp: footprint polygon [m], height [m] (and slope [-] along ``axis``), tolerance [m]."""

    footprint: list[Point]
    axis: tuple[Point, Point] | None = None
    target_height: ranged(0.0, 0.5, lo_open=True, unit="m")
    slope: ranged(0.0, 1.0, lo_open=True) | None = None
    tolerance: ranged(0.0, 0.1, lo_open=True, unit="m") = 0.003
    borrow_side: Literal["left", "right", "both"] = "both"

    @field_validator("footprint")
    @classmethod
    def _footprint(cls, pts):
        return _simple_polygon(_polyline(pts, 3, "a polygon"))

    @field_validator("axis")
    @classmethod
    def _axis(cls, ax):
        if ax is not None:
            _polyline(list(ax), 2, "two points")
        return ax


class RampLimits(Model):
    passes: ranged_int(1, 100) = 10


class _TaskBase(BaseSpec):
    seed: ranged_int(0, 2**20) = 0
    trench_model: Literal["reference", "paper"] = DEFAULT_TRENCH_MODEL
    site: SiteSpec
    start: PoseSpec
    passes: PassesSpec = PassesSpec()
    routes: RoutesSpec = RoutesSpec()
    constraints: ConstraintsSpec = ConstraintsSpec()
    objective: ObjectiveSpec = ObjectiveSpec()
    solver: SolverSpec = SolverSpec()

    def _common(self) -> dict:
        soil, rover = self._soil_and_rover()
        s, r = self.site, self.routes
        return dict(
            name=self.name or Path(self._source).stem, description=(self.description or self._comment).strip(),
            soil=soil, rover=rover, trenching_wheel=self.trenching_wheel, seed=self.seed,
            trench_model=self.trench_model,
            x_range=s.x_range, y_range=s.y_range, spacing=s.spacing,
            circles=tuple(tuple(c) for c in s.circles), polygons=tuple(tuple(map(tuple, p)) for p in s.polygons),
            start=(self.start.x, self.start.y, self.start.heading_deg * DEG),
            speed=self.passes.speed, station_spacing=self.passes.station_spacing,
            routes=TransitOptions(
                replace(_RO, planner=r.planner, runs=r.runs, time_limit=r.time_limit, max_checks=r.max_checks,
                        max_speed=r.max_speed, max_curvature=r.max_curvature, goal_tolerance=r.goal_tolerance,
                        goal_tolerance_yaw=r.goal_tolerance_deg * DEG, traction_margin=r.traction_margin,
                        reverse_cost=r.reverse_cost),
                trench_depth=r.trench_depth, pile_height=r.pile_height, max_lead=r.max_lead),
            constraints=self.constraints.build(rover), weights=self.objective.build(), solver=self.solver.build())


def _inside_site(spec: "_TaskBase", points, path: str) -> None:
    """A SpecError naming ``path[i]`` for the first point outside the site rectangle."""
    (xl, xh), (yl, yh) = spec.site.x_range, spec.site.y_range
    for i, (x, y) in enumerate(points):
        if not (xl <= x <= xh and yl <= y <= yh):
            raise SpecError(f"{spec._source}: {path}[{i}] = [{x:g}, {y:g}]: allowed inside the site "
                            f"x [{xl:g}, {xh:g}] m, y [{yl:g}, {yh:g}] m", f"{path}[{i}]")


def _route_clear_of_itself(spec: "_TaskBase", points, reach: float, path: str) -> None:
    """A SpecError naming ``path`` where the route comes within ``reach`` [m] of itself farther along it.

    Two points of the route more than 2 ``reach`` apart along it but within ``reach`` of each other
    in the plane (a route that crosses itself, or doubles back beside itself) would put the rover's
    wheels in its own trench there: the passes' own work is judged by work, not by place
    (docs/multipass.md, Own work). The route is sampled at most ``reach / 8`` apart along its length.
    """
    q = resample(points, reach / 8)
    t, n = arc_lengths(q), len(q)
    best = (np.inf, 0, 0)
    for k in range(0, n, 512):  # in blocks of rows: a long route must not ask for an n x n matrix at once
        d = np.hypot(q[k:k + 512, None, 0] - q[None, :, 0], q[k:k + 512, None, 1] - q[None, :, 1])
        d = np.where(np.abs(t[k:k + 512, None] - t[None, :]) > 2 * reach, d, np.inf)
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)  # the closest such pair of the block
        if d[i, j] < best[0]:
            best = (float(d[i, j]), k + i, j)
    dist, i, j = best
    if dist < reach:
        i, j = min(i, j), max(i, j)
        at = [", ".join(f"{v:.3f}".replace("-0.000", "0.000") for v in q[k]) for k in (i, j)]
        raise SpecError(f"{spec._source}: {path} comes within {dist:.3f} m of itself at "
                        f"[{at[0]}] and [{at[1]}] m ({t[i]:.2f} and "
                        f"{t[j]:.2f} m along it): allowed a route whose parts more than {2 * reach:.2f} m apart "
                        f"along it stay {reach:.2f} m apart (the rover's track, a wheel's width and the trench's: "
                        f"its wheels would run in its own trench)", path)


class CableBurialSpec(_TaskBase):
    """``task: cable_burial``: dig along the route, lay the cable, backfill it under the cover."""

    task: Literal["cable_burial"]
    cable: CableSpec
    limits: CableLimits = CableLimits()

    def to_task(self) -> "Task":
        _inside_site(self, self.cable.route, "cable.route")
        c, common = self.cable, self._common()
        width = c.trench_width if c.trench_width is not None else c.diameter + 0.04
        if not width > c.diameter:
            raise SpecError(f"{self._source}: cable.trench_width = {width:g}: allowed (cable.diameter, 1] m "
                            f"(the cable must fit)", "cable.trench_width")
        rover = common["rover"]
        _route_clear_of_itself(self, c.route, rover.track + rover.wheel.width + width, "cable.route")
        cable = CableTask(route=tuple(map(tuple, c.route)), diameter=c.diameter, cover=c.cover,
                          pile_side=c.pile_side, trench_width=width, depth_margin=c.depth_margin,
                          corridor_half_width=(c.corridor_half_width if c.corridor_half_width is not None
                                               else 0.5 * c.diameter + 0.005),
                          dig_passes=self.limits.dig_passes, backfill_passes=self.limits.backfill_passes)
        return Task(kind="cable_burial", cable=cable, **common)


class RampSpec(_TaskBase):
    """``task: ramp``: pile soil into a footprint until its surface is within tolerance of the target."""

    task: Literal["ramp"]
    ramp: RampGeometrySpec
    limits: RampLimits = RampLimits()

    def to_task(self) -> "Task":
        _inside_site(self, self.ramp.footprint, "ramp.footprint")
        r = self.ramp
        axis = r.axis if r.axis is not None else (r.footprint[0], r.footprint[1])
        ramp = RampTask(footprint=tuple(map(tuple, r.footprint)), axis=tuple(map(tuple, axis)),
                        target_height=r.target_height, slope=r.slope, tolerance=r.tolerance,
                        borrow_side=r.borrow_side, passes=self.limits.passes)
        return Task(kind="ramp", ramp=ramp, **self._common())


#: ``task:`` values and their schema.
TASK_KINDS = {"cable_burial": CableBurialSpec, "ramp": RampSpec}


@dataclass(frozen=True)
class CableTask:
    """Cable burial (SI): route [m], diameter, cover, trench width, margins [m], pass limits."""

    route: tuple
    diameter: float
    cover: float
    pile_side: str
    trench_width: float
    depth_margin: float
    corridor_half_width: float
    dig_passes: int
    backfill_passes: int

    @property
    def required_depth(self) -> float:
        """Floor depth below the undisturbed surface [m]: diameter + cover + margin (the cable lies on the floor)."""
        return self.diameter + self.cover + self.depth_margin


@dataclass(frozen=True)
class RampTask:
    """Ramp (SI): footprint polygon, axis [m], target height [m], slope [-] or None, tolerance [m], pass limit."""

    footprint: tuple
    axis: tuple
    target_height: float
    slope: float | None
    tolerance: float
    borrow_side: str
    passes: int


@dataclass(frozen=True)
class Task:
    """A validated task, plain data in SI units (radians): what :func:`planner.tasks.plan_task` consumes."""

    kind: str
    name: str
    description: str
    soil: Soil
    rover: Rover
    trenching_wheel: str
    seed: int
    trench_model: str
    x_range: tuple
    y_range: tuple
    spacing: float
    circles: tuple
    polygons: tuple
    start: tuple
    speed: float
    station_spacing: float
    routes: TransitOptions
    constraints: Constraints
    weights: Weights
    solver: SolverOptions
    cable: CableTask | None = None
    ramp: RampTask | None = None

    def to_dict(self) -> dict:
        """Plain data (the ``problem`` of result.json); infinities as None."""
        out = asdict(self)
        out["routes"] = self.routes.to_dict()
        return _jsonable(out)


__all__ = ["MAX_SITE_NODES", "TASK_KINDS", "CableBurialSpec", "RampSpec", "Task", "CableTask", "RampTask", "TransitOptions"]
