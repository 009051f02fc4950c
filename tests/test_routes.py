"""Routes with OMPL (issue 9 part 2): obstacles, keep-out areas, trenching wheel, seeds, infeasibility, slopes.

Sites are small and time limits short; every route is checked on its dense path
(and on the midpoints between its poses) by geometry independent of the
planner's own checks (matplotlib's point-in-polygon, the height map's
bilinear surface through casadi, plain distances).
"""

import math
import pickle
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.path import Path

from dynamics import presets
from dynamics.rover import WHEEL_POSITIONS, wheel_x, wheel_y
from dynamics.terrain import HeightMap, evaluate_height
from planner.routes import KeepOut, RouteOptions, RoutePlan, Site, plan_route
from planner.routes.propagate import TerrainRover
from planner.routes.traction import traction_table

from helpers import footprint_points

ROVER = presets.rover("k10-mini")
SOIL = presets.soil("toyoura")  # traction on level ground up to ~9 deg with this wheel model
# a check budget, not a time limit, ends each search: results do not depend on the machine's load
#: A quick search for the tests' small sites (the goal region 5 cm and 10 deg; a reverse metre as a forward one).
FAST = RouteOptions(runs=1, time_limit=120.0, max_checks=60000, resolution=0.01, max_control_steps=40,
                    shortcut_iterations=100, goal_tolerance=0.05, reverse_cost=1.0)


def dense(path: np.ndarray) -> np.ndarray:
    """The path's poses and the midpoints between them (yaw interpolated the short way)."""
    mid = 0.5 * (path[1:] + path[:-1])
    dyaw = (path[1:, 2] - path[:-1, 2] + math.pi) % (2 * math.pi) - math.pi
    mid[:, 2] = path[:-1, 2] + 0.5 * dyaw
    return np.vstack([path, mid])


def wheel_patch_points(pose, position, n=5):
    """Points over one wheel's plan-view rectangle (2 r x b) at a pose."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    fx, ry = wheel_x(ROVER, position), wheel_y(ROVER, position)
    cx, cy = x + fx * c + ry * s, y + fx * s - ry * c
    r, b = ROVER.wheel.radius, ROVER.wheel.width
    u, v = np.meshgrid(np.linspace(-r, r, n), np.linspace(-b / 2, b / 2, n))
    return np.column_stack([cx + u.ravel() * c - v.ravel() * s, cy + u.ravel() * s + v.ravel() * c])


def assert_clear_of_obstacles(plan, site):
    assert plan.ok, plan.message
    steps = np.hypot(*np.diff(plan.path[:, :2], axis=0).T)
    assert steps.max() <= 0.0101  # the path is dense: at most one resolution between poses
    for pose in dense(plan.path):
        pts = footprint_points(pose)
        assert np.all((pts[:, 0] >= site.x_range[0]) & (pts[:, 0] <= site.x_range[1]))
        assert np.all((pts[:, 1] >= site.y_range[0]) & (pts[:, 1] <= site.y_range[1]))
        for cx, cy, r in site.circles:
            assert np.hypot(pts[:, 0] - cx, pts[:, 1] - cy).min() > r
        for poly in site.polygons:
            assert not Path(poly).contains_points(pts).any()


@pytest.mark.slow
def test_route_around_a_circle_and_a_polygon():
    site = Site((0.0, 2.0), (0.0, 1.2), circles=[(0.75, 0.6, 0.1)],
                polygons=[[(1.2, 0.45), (1.3, 0.5), (1.3, 0.75), (1.2, 0.7)]])
    start, goal = (0.3, 0.6, 0.0), (1.7, 0.6, 0.0)
    plan = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.01), ROVER, SOIL, start, goal, FAST)
    assert_clear_of_obstacles(plan, site)
    # it had to go around: the straight line hits both, so the route is longer than the gap
    assert plan.length > 1.4 + 0.05
    assert np.allclose(plan.path[0], start)
    end = plan.path[-1]
    assert math.hypot(end[0] - goal[0], end[1] - goal[1]) <= 0.05
    assert abs((end[2] - goal[2] + math.pi) % (2 * math.pi) - math.pi) <= math.radians(10)
    # plain data that pickles, consistent with its own controls
    back = pickle.loads(pickle.dumps(plan))
    assert isinstance(back, RoutePlan) and np.array_equal(back.path, plan.path)
    assert plan.durations.sum() == pytest.approx(plan.duration)
    assert np.all(np.abs(plan.controls[:, 0]) <= 0.1 + 1e-12)
    assert np.all(np.abs(plan.controls[:, 1]) <= 5.0 + 1e-12)
    assert plan.energy > 0 and plan.duration > plan.length / 0.1  # slip slows the rover below rim speed


@pytest.mark.slow
def test_controls_reproduce_the_path():
    site = Site((0.0, 2.0), (0.0, 1.4), circles=[(1.0, 0.7, 0.1)])
    plan = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.01), ROVER, SOIL,
                      (0.4, 0.7, 0.0), (1.6, 0.7, 0.0), FAST)
    assert plan.ok, plan.message
    terrain = TerrainRover(ROVER, KeepOut.flat(site.x_range, site.y_range, 0.01).height_map,
                           traction_table(SOIL, ROVER), 0.01)
    pose = tuple(plan.path[0])
    for (u, k), d in zip(plan.controls, plan.durations):
        *pose, _ = terrain.advance_time(*pose, u, k, d)
    assert np.allclose(pose[:2], plan.path[-1, :2], atol=2e-3)


def test_forward_only_route_has_no_reversing():
    site = Site((0.0, 2.0), (0.0, 2.0), circles=[(1.0, 1.0, 0.1)])
    plan = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.01), ROVER, SOIL,
                      (0.4, 1.0, 0.0), (1.6, 1.0, 0.0), replace(FAST, reverse=False))
    assert_clear_of_obstacles(plan, site)
    assert np.all(plan.controls[:, 0] > 0)
    fwd = np.cos(plan.path[:-1, 2]) * np.diff(plan.path[:, 0]) + np.sin(plan.path[:-1, 2]) * np.diff(plan.path[:, 1])
    assert fwd.min() > 0  # every step moves along the heading


def trench_site():
    """A 2 x 1.4 m site with a 12 mm deep, 8 cm wide trench along y = 0.7 from x = 0.7 to 1.3 and the cable in it."""
    hm0 = HeightMap.flat((0.0, 2.0), (0.0, 1.4), 0.01)
    X, Y = np.meshgrid(hm0.x_nodes, hm0.y_nodes, indexing="ij")
    z = np.where((np.abs(Y - 0.7) <= 0.04) & (X >= 0.7) & (X <= 1.3), -0.012, 0.0)
    hm = HeightMap(hm0.x0, hm0.y0, hm0.spacing, z)
    cable = np.array([[0.7, 0.7], [1.3, 0.7]])
    return Site((0.0, 2.0), (0.0, 1.4)), hm, hm0.z, cable


@pytest.mark.slow
def test_no_wheel_enters_the_trench_or_the_cable_corridor():
    site, hm, z0, cable = trench_site()
    keepout = KeepOut(hm, z0, trench_depth=0.005, pile_height=0.005, cable_route=cable, cable_half_width=0.05)
    # across the trench: straight would put wheels into it
    plan = plan_route(site, keepout, ROVER, SOIL, (1.0, 0.35, math.pi / 2), (1.0, 1.05, math.pi / 2), FAST)
    assert plan.ok, plan.message
    for pose in dense(plan.path):
        for p in WHEEL_POSITIONS:
            pts = wheel_patch_points(pose, p)
            depth = evaluate_height(hm, pts[:, 0], pts[:, 1])
            assert depth.min() >= -0.005, (pose, p)
            seg_t = np.clip((pts[:, 0] - 0.7) / 0.6, 0, 1)
            dist = np.hypot(pts[:, 0] - (0.7 + 0.6 * seg_t), pts[:, 1] - 0.7)
            assert dist.min() > 0.05, (pose, p)


@pytest.mark.slow
def test_trenching_wheel_is_allowed_in_the_trench():
    site, hm, z0, _ = trench_site()
    keepout = KeepOut(hm, z0, trench_depth=0.005)
    # the front-right wheel sits at the trench's start (x = 0.7, y = 0.7), its rocker partner behind it on
    # undisturbed ground: the centre is half a wheelbase back and half a track to the left
    start = (0.72 - 0.5 * ROVER.wheelbase, 0.7 + 0.5 * ROVER.track, 0.0)
    goal = (0.45, 0.35, -math.pi / 2)
    refused = plan_route(site, keepout, ROVER, SOIL, start, goal, FAST)
    assert refused.status == "infeasible"
    assert "start" in refused.message and "front-right enters the open trench" in refused.message
    plan = plan_route(site, keepout, ROVER, SOIL, start, goal, FAST, trenching_wheel="front-right")
    assert plan.ok, plan.message
    # the other three wheels stay out of it all along
    for pose in dense(plan.path):
        for p in ("front-left", "rear-left", "rear-right"):
            pts = wheel_patch_points(pose, p)
            assert evaluate_height(hm, pts[:, 0], pts[:, 1]).min() >= -0.005


@pytest.mark.slow
def test_same_seed_same_route():
    site = Site((0.0, 2.0), (0.0, 1.4), circles=[(1.0, 0.7, 0.1)])
    keepout = KeepOut.flat(site.x_range, site.y_range, 0.01)
    args = (site, keepout, ROVER, SOIL, (0.4, 0.7, 0.0), (1.6, 0.7, 0.0))
    a = plan_route(*args, replace(FAST, runs=2), seed=3)
    b = plan_route(*args, replace(FAST, runs=2), seed=3)
    assert a.ok and b.ok
    assert np.array_equal(a.path, b.path) and np.array_equal(a.controls, b.controls)
    assert np.array_equal(a.durations, b.durations)


def test_goal_inside_an_obstacle_is_infeasible_with_the_reason():
    site = Site((0.0, 1.4), (0.0, 0.9), circles=[(1.1, 0.45, 0.1)])
    plan = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.01), ROVER, SOIL,
                      (0.3, 0.6, 0.0), (1.1, 0.6, 0.0), FAST)
    assert plan.status == "infeasible" and plan.energy is None and plan.path.shape == (0, 3)
    assert plan.message.startswith("goal") and "hits obstacle circle 0" in plan.message


def test_walled_off_goal_is_infeasible_with_the_reason():
    wall = [(0.7, -0.1), (0.8, -0.1), (0.8, 1.0), (0.7, 1.0)]
    site = Site((0.0, 1.4), (0.0, 0.9), polygons=[wall])
    plan = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.01), ROVER, SOIL,
                      (0.3, 0.6, 0.0), (1.1, 0.6, 0.0), replace(FAST, max_checks=5000))
    assert plan.status == "infeasible"
    assert "no route found by RRT" in plan.message and "start and goal valid" in plan.message


def slope_map(angle_deg):
    """A 2 x 1.4 m map with a ridge across x in [0.6, 1.4] rising at angle_deg on both flanks, for y < 0.8 only."""
    hm0 = HeightMap.flat((0.0, 2.0), (0.0, 1.4), 0.01)
    X, Y = np.meshgrid(hm0.x_nodes, hm0.y_nodes, indexing="ij")
    t = math.tan(math.radians(angle_deg))
    ridge = np.clip(0.4 - np.abs(X - 1.0), 0.0, 0.3) * t * (Y < 0.8)
    return HeightMap(hm0.x0, hm0.y0, hm0.spacing, ridge)


@pytest.mark.slow
def test_too_steep_slope_is_avoided():
    site = Site((0.0, 2.0), (0.0, 1.4))
    hm = slope_map(25.0)  # toyoura holds ~9 deg in the model
    limit = max(th for th, m in zip(traction_table(SOIL, ROVER).slope, traction_table(SOIL, ROVER).margin)
                if m >= 0)
    keepout = KeepOut(hm)
    plan = plan_route(site, keepout, ROVER, SOIL, (0.3, 0.3, 0.0), (1.7, 0.3, 0.0), FAST)
    assert plan.ok, plan.message
    L = ROVER.wheelbase
    for x, y, yaw in dense(plan.path):
        c, s = math.cos(yaw), math.sin(yaw)
        front = evaluate_height(hm, [x + L / 2 * c + 0.15 * s, x + L / 2 * c - 0.15 * s],
                                [y + L / 2 * s - 0.15 * c, y + L / 2 * s + 0.15 * c]).mean()
        rear = evaluate_height(hm, [x - L / 2 * c + 0.15 * s, x - L / 2 * c - 0.15 * s],
                               [y - L / 2 * s - 0.15 * c, y - L / 2 * s + 0.15 * c]).mean()
        assert abs(math.atan2(front - rear, L)) <= limit + 1e-9
    assert plan.path[:, 1].max() > 0.8  # it went round the ridge's end, not over it


@pytest.mark.slow
def test_too_steep_everywhere_is_reported():
    site = Site((0.0, 1.6), (0.0, 1.2))
    hm0 = HeightMap.flat((0.0, 1.6), (0.0, 1.2), 0.02)
    X, _ = np.meshgrid(hm0.x_nodes, hm0.y_nodes, indexing="ij")
    hm = HeightMap(0.0, 0.0, 0.02, X * math.tan(math.radians(15.0)))
    plan = plan_route(site, KeepOut(hm), ROVER, SOIL, (0.4, 0.6, 0.0), (1.2, 0.6, 0.0), FAST)
    assert plan.status == "infeasible" and "traction margin lost" in plan.message
    # the seed paper's Table I sand: no net traction on level ground for these wheels
    flat = plan_route(site, KeepOut.flat(site.x_range, site.y_range, 0.02), ROVER, presets.soil("icra2019"),
                      (0.4, 0.6, 0.0), (1.2, 0.6, 0.0), FAST)
    assert flat.status == "infeasible" and "start" in flat.message and "traction margin lost" in flat.message


def test_traction_table_physics():
    tb = traction_table(SOIL, ROVER)
    ok = np.isfinite(tb.slip_ratio)
    # steeper uphill needs more slip; downhill brakes (s < 0) once gravity beats rolling resistance
    assert np.all(np.diff(tb.slip_ratio[ok]) > 0)
    assert tb.slip_ratio[0] < 0 < tb.slip_at(0.0)
    # the margin falls with the slope and vanishes exactly where the slip has no root
    up = tb.slope >= 0
    assert np.all(np.diff(tb.margin[up]) < 0)
    assert np.array_equal(ok[up], tb.margin[up] >= 0)
    assert tb.margin_at(math.radians(45)) == -math.inf


def test_bad_input_names_the_field():
    site = Site((0.0, 1.0), (0.0, 1.0))
    ko = KeepOut.flat((0.0, 1.0), (0.0, 1.0), 0.02)
    with pytest.raises(ValueError, match="planner = 'PRM'"):
        plan_route(site, ko, ROVER, SOIL, (0.5, 0.5, 0), (0.6, 0.5, 0), RouteOptions(planner="PRM"))
    with pytest.raises(ValueError, match="trenching_wheel"):
        plan_route(site, ko, ROVER, SOIL, (0.5, 0.5, 0), (0.6, 0.5, 0), trenching_wheel="middle")
    with pytest.raises(ValueError, match="site.x_range"):
        plan_route(Site((0.0, 2.0), (0.0, 1.0)), ko, ROVER, SOIL, (0.5, 0.5, 0), (0.6, 0.5, 0))
    with pytest.raises(ValueError, match="site.circles\\[0\\].radius"):
        Site((0.0, 1.0), (0.0, 1.0), circles=[(0.5, 0.5, -1.0)])


def test_top_view_draws_the_obstacles_and_the_route():
    from matplotlib.patches import Circle as CirclePatch
    from planner.routes.plot import plot_top_view

    site = Site((0.0, 2.0), (0.0, 1.4), circles=[(1.0, 0.7, 0.1)], polygons=[[(1.5, 1.0), (1.7, 1.0), (1.6, 1.2)]])
    keepout = KeepOut.flat(site.x_range, site.y_range, 0.02)
    plan = plan_route(site, keepout, ROVER, SOIL, (0.4, 0.7, 0.0), (1.6, 0.7, 0.0), FAST)
    fig = plot_top_view(site, keepout, ROVER, {"route": plan})
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, CirclePatch)]
    assert len(circles) == 1 and circles[0].center == (1.0, 0.7)
    lines = [ln for ln in ax.lines if len(ln.get_xdata()) == len(plan.path)]
    assert len(lines) == 1 and np.allclose(lines[0].get_xdata(), plan.path[:, 0])


def reverse_length(plan) -> float:
    """Metres of the route driven backwards (steps against the heading), from its poses."""
    d = np.diff(plan.path[:, :2], axis=0)
    along = np.cos(plan.path[:-1, 2]) * d[:, 0] + np.sin(plan.path[:-1, 2]) * d[:, 1]
    return float(np.linalg.norm(d, axis=1)[along < 0].sum())


def test_a_price_on_reversing_gives_routes_that_back_up_less():
    # a goal 0.6 m behind the rover, same heading: backing straight up is the shortest route
    site = Site((0.0, 2.0), (0.0, 2.0))
    keep = KeepOut.flat(site.x_range, site.y_range, 0.01)
    plans = {c: plan_route(site, keep, ROVER, SOIL, (1.3, 1.0, 0.0), (0.7, 1.0, 0.0),
                           replace(FAST, runs=2, reverse_cost=c)) for c in (1.0, 10.0)}
    assert all(p.ok for p in plans.values()), [p.message for p in plans.values()]
    assert reverse_length(plans[1.0]) > 0.5  # straight back
    assert reverse_length(plans[10.0]) < 0.5 * reverse_length(plans[1.0])
    assert plans[10.0].length > plans[1.0].length  # it pays in distance for driving forwards
    with pytest.raises(ValueError, match="reverse_cost"):
        plan_route(site, keep, ROVER, SOIL, (1.3, 1.0, 0.0), (0.7, 1.0, 0.0), replace(FAST, reverse_cost=0.5))


def test_route_cost_weighs_reverse_pieces_only():
    from planner.routes.shorten import route_cost

    pieces = [(1, 0.0, 0.3), (-1, 5.0, 0.2), (1, -5.0, 0.1)]
    assert route_cost(pieces) == pytest.approx(0.6)
    assert route_cost(pieces, 3.0) == pytest.approx(0.3 + 0.6 + 0.1)


def test_a_node_outside_seen_nodes_never_stops_a_wheel_on_the_path_and_exempt_nodes_are_not_kept_out():
    """KeepOut.seen_nodes bounds what the wheel lookups can see along a path; exempt nodes are no trench."""
    wheel = presets.rover("k10-mini").wheel
    ko = KeepOut.flat((-0.3, 0.3), (-0.3, 0.3), 0.01)
    s = np.linspace(-0.1, 0.1, 21)  # a wheel driving a gentle arc
    poses = np.column_stack([s, 0.3 * s ** 2, np.arctan(0.6 * s)])
    seen = ko.seen_nodes(wheel, poses)
    # the ring just outside the seen set: one trench node there at a time, looked up along the path
    ring = ~seen & np.roll(seen, 1, 0) | ~seen & np.roll(seen, -1, 0) | ~seen & np.roll(seen, 1, 1)
    hm = ko.height_map
    dense = np.column_stack([np.interp(np.linspace(0, 20, 401), np.arange(21), poses[:, k]) for k in range(3)])
    cs = np.column_stack([np.cos(dense[:, 2]), np.sin(dense[:, 2])])
    nodes = np.argwhere(ring)
    assert len(nodes) > 50
    for i, j in nodes[:: max(1, len(nodes) // 40)]:
        z = np.zeros(hm.z.shape)
        z[i, j] = -0.05
        grid = KeepOut(HeightMap(hm.x0, hm.y0, hm.spacing, z), np.zeros(hm.z.shape)).prepare(wheel)
        assert not any(grid.wheel_code(x, y, c, s_) for (x, y, _), (c, s_) in zip(dense, cs)), (i, j)
    # a trench under the path is seen and stops the wheel, unless its nodes are exempt
    z = np.where(seen, -0.05, 0.0)
    grid = KeepOut(HeightMap(hm.x0, hm.y0, hm.spacing, z), np.zeros(hm.z.shape)).prepare(wheel)
    assert grid.wheel_code(*dense[200, :2], *cs[200])
    grid = KeepOut(HeightMap(hm.x0, hm.y0, hm.spacing, z), np.zeros(hm.z.shape), exempt=seen).prepare(wheel)
    assert not any(grid.wheel_code(x, y, c, s_) for (x, y, _), (c, s_) in zip(dense, cs))


def test_route_options_are_defined_once_and_a_task_builds_them_whole(tmp_path):
    """plan_route takes the search options as one object, and a task's routes: section defaults to its defaults."""
    import inspect
    import math
    import pathlib

    import yaml

    from planner.tasks import load_task
    from planner.tasks.spec import RoutesSpec

    assert list(inspect.signature(plan_route).parameters) == ["site", "keepout", "rover", "soil", "start", "goal",
                                                             "options", "trenching_wheel", "seed"]
    spec = yaml.safe_load((pathlib.Path(__file__).resolve().parents[1] / "problems" / "ramp.yaml").read_text())
    spec.pop("routes", None)
    p = tmp_path / "ramp.yaml"
    p.write_text(yaml.safe_dump(spec))
    assert load_task(p).routes.search == RouteOptions()
    d, o = RoutesSpec(), RouteOptions()
    assert (d.planner, d.runs, d.time_limit, d.max_checks, d.max_speed, d.max_curvature, d.goal_tolerance,
            d.traction_margin, d.reverse_cost) == (o.planner, o.runs, o.time_limit, o.max_checks, o.max_speed,
                                                   o.max_curvature, o.goal_tolerance, o.traction_margin, o.reverse_cost)
    assert math.radians(d.goal_tolerance_deg) == pytest.approx(o.goal_tolerance_yaw, rel=1e-15)
