"""plan_route: a kinodynamic transit route with OMPL (RRT / EST / KPIECE1), best of N seeded runs, shortened.

Search space: OMPL's SE(2) over the site rectangle; controls (rim speed
[m/s] in [0, max_speed], or [-max_speed, max_speed] with ``reverse``,
curvature [1/m] in [-max_curvature, max_curvature]) held for 1 to ``max_control_steps`` propagation steps; the
propagator is :meth:`planner.routes.propagate.TerrainRover.advance_time` (slip
from the wheel model on the local slope), the validity checker
:class:`planner.routes.validity.RouteChecker`. The propagation step is
``resolution / max_speed``, so OMPL checks a state at least every
``resolution`` metres of travel; the search checks with the padded checker
(:meth:`RouteChecker.padded`: every check widened by half a step's motion) so
that the route, re-verified with the plain checker at other points spaced
``resolution`` apart, passes. The goal is an SE(2) region (position within
``options.goal_tolerance`` m and heading within ``options.goal_tolerance_yaw`` rad of the
goal pose; a ``GoalSampleableRegion`` whose samples are the goal pose, for goal
biasing); a state within ``connect_radius`` of the goal from which a valid
Dubins curve (Reeds-Shepp with ``reverse``) reaches the goal pose also ends
the search, and the curve is appended (so routes usually end exactly on the
goal pose).

Each of ``runs`` runs re-seeds OMPL (``ou.RNG.setSeed``) from ``seed`` and the
run index, stops at its first exact solution or at ``time_limit`` seconds, and
its route is shortened (:mod:`planner.routes.shorten`, numpy Generator seeded
likewise), then re-traced and re-checked at ``resolution`` spacing; a run
whose route fails that check is discarded (never reported). The best route by
``objective`` ("length" or "duration") wins. The same arguments and seed give
the same route.

The final controls drive every piece at full rim speed (the geometry of a
piece does not depend on its speed; full speed is the fastest way along it).
Control planners in OMPL 2.0.1 ignore optimisation objectives and SST/PDST
cannot be constructed from Python, hence best-of-N plus shortcuts.
"""

from __future__ import annotations

import math
import time

import numpy as np

from dynamics.errors import ParameterError, check_range
from dynamics.params import Rover, Soil
from dynamics.rover import WHEEL_POSITIONS

from .keepout import KeepOut
from .options import RouteOptions
from .propagate import TerrainRover, wrap_angle
from .result import RoutePlan
from .shorten import Connector, merge, route_cost, set_pose, shortcut
from .site import Site
from .traction import traction_table
from .validity import RouteChecker

PLANNERS = ("RRT", "EST", "KPIECE1")
OBJECTIVES = ("length", "duration")


def _input_error(message: str) -> ValueError:
    err = ValueError(message)
    err.is_input_error = True  # type: ignore[attr-defined]
    return err


def _check_pose(name: str, pose) -> tuple[float, float, float]:
    if len(pose) != 3:
        raise ParameterError(f"{name} length", len(pose), "3 (x m, y m, yaw rad)")
    x, y, yaw = (float(v) for v in pose)
    for field, v in (("x", x), ("y", y), ("yaw", yaw)):
        check_range(f"{name}.{field}", v, unit="rad" if field == "yaw" else "m")
    return x, y, wrap_angle(yaw)


def _fmt(pose) -> str:
    return f"({pose[0]:.3f} m, {pose[1]:.3f} m, {math.degrees(pose[2]):.0f} deg)"


def _goal_region(ob, si, goal, tol_pos: float, tol_yaw: float, connect):
    """An SE(2) goal region (ob.GoalSampleableRegion subclass built here, not at module scope).

    ``connect(pose) -> pieces or None`` tries a valid Dubins / Reeds-Shepp curve from a pose
    to the goal pose; a state from which one exists counts as in the goal (its
    pieces are kept in ``tails``), so most routes end exactly at the goal pose.
    """
    gx, gy, gyaw = goal

    class PoseRegion(ob.GoalSampleableRegion):
        """distanceGoal = max(position error, heading error x tol_pos / tol_yaw) [m], threshold tol_pos;
        0 where ``connect`` succeeds."""

        def __init__(self):
            super().__init__(si)
            self.setThreshold(tol_pos)
            self.tails = {}

        def distanceGoal(self, state):
            x, y, yaw = state.getX(), state.getY(), state.getYaw()
            d = max(math.hypot(x - gx, y - gy), abs(wrap_angle(yaw - gyaw)) * tol_pos / tol_yaw)
            if d <= tol_pos or connect is None:
                return d
            key = (x, y, yaw)
            if key not in self.tails:
                self.tails[key] = connect(key)
            return 0.0 if self.tails[key] is not None else d

        def sampleGoal(self, state):
            state.setX(gx)
            state.setY(gy)
            state.setYaw(gyaw)

        def maxSampleCount(self):
            return 1

    return PoseRegion()


def _ompl_run(is_valid, terrain: TerrainRover, site: Site, start, goal, *, tol, planner: str,
              ompl_seed: int, time_limit: float, max_speed: float, max_curvature: float,
              resolution: float, max_control_steps: int, connect_radius: float, max_checks: int | None,
              reverse: bool, reverse_cost: float = 1.0):
    """One seeded OMPL search: the raw route as pieces (gear, curvature, length) or None, its time [s], its checks."""
    from ompl import base as ob, control as oc, util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # re-seeding logs an error although it repeats results (shared/notes)
    ou.RNG.setSeed(ompl_seed)
    ou.setLogLevel(ou.LOG_WARN if level == ou.LOG_INFO or level == ou.LOG_DEBUG else level)
    space = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, site.x_range[0])
    bounds.setHigh(0, site.x_range[1])
    bounds.setLow(1, site.y_range[0])
    bounds.setHigh(1, site.y_range[1])
    space.setBounds(bounds)
    cspace = oc.RealVectorControlSpace(space, 2)
    cb = ob.RealVectorBounds(2)
    cb.setLow(0, -max_speed if reverse else 0.0)
    cb.setHigh(0, max_speed)
    cb.setLow(1, -max_curvature)
    cb.setHigh(1, max_curvature)
    cspace.setBounds(cb)
    ss = oc.SimpleSetup(cspace)

    def propagate(state, control, duration, result):
        x, y, yaw, _ = terrain.advance_time(state.getX(), state.getY(), state.getYaw(),
                                            control[0], control[1], duration)
        result.setX(x)
        result.setY(y)
        result.setYaw(yaw)

    checks = [0]

    def valid(state):
        checks[0] += 1
        return bool(is_valid(state.getX(), state.getY(), state.getYaw()))

    ss.setStatePropagator(propagate)
    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(resolution / max_speed)
    si.setMinMaxControlDuration(1, max_control_steps)
    s0 = space.allocState()
    set_pose(s0, start)
    ss.setStartState(s0)
    connector = Connector(ob, max_curvature=max_curvature, reverse=reverse, resolution=resolution,
                          reverse_cost=reverse_cost)

    def connect(pose):
        if math.hypot(pose[0] - goal[0], pose[1] - goal[1]) > connect_radius:
            return None
        return connector(is_valid, pose, goal)

    region = _goal_region(ob, si, goal, *tol, connect if connect_radius > 0 else None)
    ss.setGoal(region)
    ss.setPlanner(getattr(oc, planner)(si))
    t0 = time.perf_counter()
    if max_checks is None:
        ss.solve(time_limit)
    else:  # a check budget stops the search at the same point however loaded the machine is
        budget = ob.PlannerTerminationCondition(lambda: checks[0] >= max_checks)
        ss.solve(ob.plannerOrTerminationCondition(budget, ob.timedPlannerTerminationCondition(time_limit)))
    elapsed = time.perf_counter() - t0
    if not ss.haveExactSolutionPath():
        return None, elapsed, checks[0]
    path = ss.getSolutionPath()
    controls = [(c[0], c[1]) for c in path.getControls()]
    durations = list(path.getControlDurations())
    last = path.getStates()[-1]
    tail = region.tails.get((last.getX(), last.getY(), last.getYaw()))
    ss.clear()
    # pieces by re-running the same deterministic propagator
    pieces, pose = [], start
    for (u, k), d in zip(controls, durations):
        x, y, yaw, length = terrain.advance_time(*pose, u, k, d)
        pieces.append((1 if u > 0 else -1, float(k), length))  # u == 0: no motion, dropped by merge
        pose = (x, y, yaw)
    return merge(pieces + (tail or [])), elapsed, checks[0]


def _verify(checker: RouteChecker, poses: np.ndarray, goal, tol) -> str | None:
    """None if every pose is valid and the last one is in the goal region, else why."""
    for x, y, yaw in poses:
        why = checker.violation(x, y, yaw)
        if why is not None:
            return f"pose {_fmt((x, y, yaw))}: {why}"
    x, y, yaw = poses[-1]
    if math.hypot(x - goal[0], y - goal[1]) > tol[0] or abs(wrap_angle(yaw - goal[2])) > tol[1]:
        return f"ends at {_fmt((x, y, yaw))}, outside the goal region"
    return None


def _drive(terrain: TerrainRover, start, pieces: list, max_speed: float):
    """Poses, controls, durations, energy of the pieces driven at full rim speed; None if traction is lost."""
    pose, poses, controls, durations, energy = start, [start], [], [], 0.0
    for g, k, L in pieces:
        steps, t, e = terrain.advance_arc(*pose, g, k, L, max_speed)
        if t is None:
            return None
        poses.extend((x, y, wrap_angle(a)) for x, y, a in steps)
        pose = poses[-1]
        controls.append((g * max_speed, k))
        durations.append(t)
        energy += e
    return np.array(poses), np.array(controls).reshape(-1, 2), np.array(durations), energy


def _why_no_route(checker: RouteChecker, site: Site, seed: int, n: int = 2000) -> str:
    """Share of random site poses each check rejects (for the infeasible message)."""
    rng = np.random.default_rng(seed)
    counts = {"footprint": 0, "wheel": 0, "traction": 0}
    for x, y, yaw in zip(rng.uniform(*site.x_range, n), rng.uniform(*site.y_range, n),
                         rng.uniform(-math.pi, math.pi, n)):
        why = checker.violation(x, y, yaw)
        if why is not None:
            counts[why.split(" ")[0] if not why.startswith("rover") else "footprint"] += 1
    parts = [f"{k} {100 * v / n:.0f} %" for k, v in counts.items() if v]
    return "invalid random poses: " + (", ".join(parts) if parts else "none")


def plan_route(site: Site, keepout: KeepOut, rover: Rover, soil: Soil, start, goal,
               options: RouteOptions = RouteOptions(), *, trenching_wheel=None, seed: int = 0) -> RoutePlan:
    """Plan a transit from ``start`` to ``goal`` (poses (x m, y m, yaw rad)); see the module doc.

    Parameters
    ----------
    site : Site
        Work-site rectangle and obstacles; must lie on ``keepout.height_map``.
    keepout : KeepOut
        Terrain (slopes), open trenches, piles and the cable corridor.
    rover, soil : dynamics.params.Rover, dynamics.params.Soil
        Wheel geometry and the wheel model's slip and traction on this soil.
    options : RouteOptions
        How to search (planner, runs, budgets, speed and curvature limits, goal tolerance...).
    trenching_wheel : str, sequence of str, or None
        Position ("front-left", ...) of the wheel allowed in trenches, piles and
        the corridor (None: no wheel is). A sequence exempts several wheels: e.g.
        the trenching wheel and its rocker partner (:func:`dynamics.rover.rocker_partner`),
        which rides in the trench behind it at the end of a dig pass.
    seed : int
        >= 0; the same seed repeats the plan exactly. Runs use OMPL seeds
        ``1 + 1000 seed + run``.

    Returns
    -------
    RoutePlan
        ``status`` "success" with the verified route, or "infeasible" with the reason.
    """
    planner, runs, time_limit, max_checks = options.planner, options.runs, options.time_limit, options.max_checks
    objective, max_speed, max_curvature = options.objective, options.max_speed, options.max_curvature
    resolution, max_control_steps = options.resolution, options.max_control_steps
    shortcut_iterations, connect_radius = options.shortcut_iterations, options.connect_radius
    traction_margin, reverse, reverse_cost = options.traction_margin, options.reverse, options.reverse_cost
    t_start = time.perf_counter()
    if planner not in PLANNERS:
        raise _input_error(f"planner = '{planner}' is unknown: allowed {', '.join(PLANNERS)}")
    if objective not in OBJECTIVES:
        raise _input_error(f"objective = '{objective}' is unknown: allowed {', '.join(OBJECTIVES)}")
    exempt = () if trenching_wheel is None else (
        (trenching_wheel,) if isinstance(trenching_wheel, str) else tuple(trenching_wheel))
    for w in exempt:
        if w not in WHEEL_POSITIONS:
            raise _input_error(f"trenching_wheel = '{w}' is unknown: allowed {', '.join(WHEEL_POSITIONS)}")
    check_range("seed", seed, 0, 2**20)
    check_range("runs", runs, 1, 999)
    check_range("time_limit", time_limit, 0, None, lo_open=True, unit="s")
    check_range("goal_tolerance", options.goal_tolerance, 0, None, lo_open=True, unit="m")
    check_range("goal_tolerance_yaw", options.goal_tolerance_yaw, 0, math.pi, lo_open=True, unit="rad")
    check_range("max_speed", max_speed, 0, None, lo_open=True, unit="m/s")
    check_range("max_curvature", max_curvature, 0, None, lo_open=True, unit="1/m")
    check_range("resolution", resolution, 0, None, lo_open=True, unit="m")
    check_range("max_control_steps", max_control_steps, 1, None)
    check_range("shortcut_iterations", shortcut_iterations, 0, None)
    check_range("connect_radius", connect_radius, 0, None, unit="m")
    if max_checks is not None:
        check_range("max_checks", max_checks, 1, None)
    check_range("traction_margin", traction_margin, unit="N")
    check_range("reverse_cost", reverse_cost, 1.0, 100.0)
    start, goal = _check_pose("start", start), _check_pose("goal", goal)
    (mxl, mxh), (myl, myh) = keepout.height_map.bounds
    if not (mxl <= site.x_range[0] and site.x_range[1] <= mxh):
        raise ParameterError("site.x_range", site.x_range[1] if site.x_range[1] > mxh else site.x_range[0],
                             f"[{mxl:g}, {mxh:g}] m (the height map)", "m")
    if not (myl <= site.y_range[0] and site.y_range[1] <= myh):
        raise ParameterError("site.y_range", site.y_range[1] if site.y_range[1] > myh else site.y_range[0],
                             f"[{myl:g}, {myh:g}] m (the height map)", "m")
    tol = (float(options.goal_tolerance), float(options.goal_tolerance_yaw))

    table = traction_table(soil, rover)
    terrain = TerrainRover(rover, keepout.height_map, table, resolution)
    checker = RouteChecker(site, keepout, terrain, exempt_wheels=exempt, traction_margin=traction_margin)
    strict = checker.padded(resolution, max_curvature)
    near = 3.0 * resolution

    def search_valid(x, y, yaw):
        """The padded check; within a few steps of start or goal (which may sit near an edge) the plain one."""
        if strict.is_valid(x, y, yaw):
            return True
        return ((math.hypot(x - start[0], y - start[1]) <= near or math.hypot(x - goal[0], y - goal[1]) <= near)
                and checker.is_valid(x, y, yaw))
    stats = {"planner": planner, "seed": seed, "runs": 0, "ompl_time": 0.0, "shortcut_time": 0.0,
             "raw_lengths": [], "lengths": [], "best_run": None, "checks": []}

    def infeasible(message):
        return RoutePlan("infeasible", message, planning_time=time.perf_counter() - t_start, stats=stats)

    for name, pose in (("start", start), ("goal", goal)):
        why = checker.violation(*pose)
        if why is not None:
            return infeasible(f"{name} {_fmt(pose)} is invalid: {why}")

    best, best_cost = None, math.inf
    for run in range(runs):
        raw, elapsed, n_checks = _ompl_run(search_valid, terrain, site, start, goal, tol=tol, planner=planner,
                                 ompl_seed=1 + 1000 * seed + run, time_limit=time_limit,
                                 max_speed=max_speed, max_curvature=max_curvature,
                                 resolution=resolution, max_control_steps=max_control_steps,
                                 connect_radius=connect_radius, max_checks=max_checks, reverse=reverse,
                                 reverse_cost=reverse_cost)
        stats["ompl_time"] += elapsed
        stats["checks"].append(n_checks)  # state validity checks of each run's search (max_checks: its budget)
        if raw is None:
            stats["raw_lengths"].append(math.nan)
            stats["lengths"].append(math.nan)
            continue
        stats["raw_lengths"].append(sum(L for _, _, L in raw))
        t0 = time.perf_counter()
        short = shortcut(search_valid, start, raw, max_curvature=max_curvature, reverse=reverse,
                         resolution=resolution, reverse_cost=reverse_cost,
                         iterations=shortcut_iterations, rng=np.random.default_rng([seed, run]),
                         ompl_base=__import__("ompl.base", fromlist=["base"]))
        stats["shortcut_time"] += time.perf_counter() - t0
        driven = None
        for pieces in (short, raw):  # the shortened route if it re-checks, else the raw one
            driven = _drive(terrain, start, pieces, max_speed)
            if driven is not None and _verify(checker, driven[0], goal, tol) is None:
                break
            driven = None
        if driven is None:
            stats["lengths"].append(math.nan)
            continue
        stats["runs"] += 1
        length = sum(L for _, _, L in pieces)
        stats["lengths"].append(length)
        cost = route_cost(pieces, reverse_cost) if objective == "length" else \
            float(np.sum(driven[2] * np.where(driven[1][:, 0] < 0, reverse_cost, 1.0)))
        if cost < best_cost:
            best, best_cost, stats["best_run"] = (pieces, driven), cost, run
    if best is None:
        budget = f"{time_limit:g} s" + ("" if max_checks is None else f" or {max_checks} checks")
        return infeasible(f"no route found by {planner} in {runs} run(s) of {budget} from {_fmt(start)} "
                          f"to {_fmt(goal)} (start and goal valid; {_why_no_route(checker, site, seed)})")
    pieces, (poses, controls, durations, energy) = best
    length = float(sum(L for _, _, L in pieces))
    return RoutePlan("success", f"route of {length:.3f} m in {durations.sum():.1f} s by {planner} "
                     f"(best of {stats['runs']}/{runs} runs)", poses, controls, durations,
                     float(durations.sum()), length, float(energy), time.perf_counter() - t_start, stats)


__all__ = ["PLANNERS", "OBJECTIVES", "RouteOptions", "plan_route"]
