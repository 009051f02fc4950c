"""Multi-pass tasks (planner.tasks): the shipped cable burial and ramp, impossible tasks, seeds, transits, specs."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from matplotlib.path import Path as MplPath

from dynamics.multipass import site_volume, wheel_poses
from dynamics.presets import rover
from dynamics.terrain import HeightMap, evaluate_height
from planner.spec import SpecError
from planner.tasks import load_task, plan_task, solve_task_file
from planner.tasks.plots import TASK_FIGURES
from helpers import footprint_points, run_cli  # the rover's plan-view rectangle, sampled; the CLI in a subprocess

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
ROVER = rover("k10-mini")



@pytest.fixture(scope="module")
def cable(tmp_path_factory):
    out = tmp_path_factory.mktemp("cable")
    result, paths = solve_task_file(PROBLEMS / "cable-burial.yaml", out)
    return result, paths, json.loads((out / "result.json").read_text()), np.load(out / "terrain.npz")


def across_route(hm: HeightMap, route: np.ndarray, half: float, n: int = 21) -> np.ndarray:
    """Surface heights (N, n) across each route point within +-half (an independent sampling)."""
    d = np.gradient(route, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    normal = np.column_stack([d[:, 1], -d[:, 0]])
    off = np.linspace(-half, half, n)
    pts = route[:, None, :] + off[None, :, None] * normal[:, None, :]
    return evaluate_height(hm, pts[..., 0], pts[..., 1])


@pytest.mark.slow
def test_shipped_cable_burial_is_completed_and_the_cover_holds_on_the_final_map(cable):
    result, paths, js, terrain = cable
    assert result.success and js["status"] == "success", js["message"]
    kinds = [p["kind"] for p in js["passes"]]
    assert kinds.count("lay") == 1 and "dig" in kinds and "backfill" in kinds
    assert kinds.index("lay") > max(i for i, k in enumerate(kinds) if k == "dig")
    assert kinds.index("lay") < min(i for i, k in enumerate(kinds) if k == "backfill")
    c = js["cable"]
    route, top = np.asarray(c["route"]), np.asarray(c["top_z"])
    assert np.linalg.norm(np.diff(route, axis=0), axis=1).sum() >= 2.0  # a >= 2 m route
    spec = js["problem"]["cable"]
    assert (spec["diameter"], c["cover_required"]) == (0.01, spec["cover"])
    hm = HeightMap(float(terrain["x"][0]), float(terrain["y"][0]), float(np.diff(terrain["x"])[0]), terrain["z"])
    cover = across_route(hm, route, spec["diameter"] / 2).min(axis=1) - top
    assert np.all(cover >= spec["cover"] - 1e-9)
    np.testing.assert_allclose(cover, c["cover"], atol=2e-4)  # the result says what the map shows
    # the cable lies on the floor the dig passes left, deep enough
    hm0 = HeightMap(hm.x0, hm.y0, hm.spacing, terrain["z0"])
    need = spec["diameter"] + spec["cover"] + spec["depth_margin"]
    assert np.all(top - spec["diameter"] <= across_route(hm0, route, 0).mean(axis=1) - need + 1e-9)
    # soil is moved, not made: the site's volume is the initial one
    assert site_volume(hm, -0.1) == pytest.approx(site_volume(hm0, -0.1), rel=1e-9)
    assert js["totals"]["passes"] == sum(k in ("dig", "backfill") for k in kinds)
    assert js["totals"]["time"] == pytest.approx(sum(p["duration"] for p in js["passes"]))
    for name in ("result.json", "terrain.npz") + TASK_FIGURES:
        assert name in paths and paths[name].stat().st_size > 0


def distance_to_route(points: np.ndarray, route: np.ndarray) -> np.ndarray:
    """Distance [m] of points (P, 2) to the polyline ``route`` (an independent computation)."""
    seg_a, seg_b = route[:-1], route[1:]
    d = seg_b - seg_a
    rel = points[:, None, :] - seg_a[None, :, :]
    t = np.clip(np.einsum("psk,sk->ps", rel, d) / np.einsum("sk,sk->s", d, d), 0, 1)
    return np.linalg.norm(rel - t[..., None] * d[None, :, :], axis=2).min(axis=1)


@pytest.mark.slow
def test_no_wheel_of_a_backfill_pass_comes_over_the_laid_cable_on_the_shipped_route(cable):
    # The shipped route bends left, then right; its spoil goes on the outside of each bend, so each stretch's
    # backfill line runs on the outside of its bend (on the inside the front-right wheel came within 9 mm of
    # the cable's axis). Every 5 mm of every backfill pass, leads too, all four wheels' treads (the contact
    # point +- half the tread width across) stay off the corridor, and the cover holds (the test above).
    _, _, js, _ = cable
    route = np.asarray(js["cable"]["route"])
    corridor = 0.5 * js["problem"]["cable"]["diameter"] + 0.005  # the spec's default corridor half-width
    assert [s["side"] for s in js["cable"]["stretches"]] == ["right", "left"]
    backfill = [p for p in js["passes"] if p["kind"] == "backfill"]
    assert len(backfill) == 2
    closest = np.inf
    for p in backfill:
        poses = densify(np.asarray(p["path"]))
        for wheel, contact in wheel_poses(ROVER, poses).items():
            closest = min(closest, distance_to_route(contact, route).min())
    assert closest > corridor + 0.5 * ROVER.wheel.width, closest
    assert min(js["cable"]["cover"]) >= js["cable"]["cover_required"] - 1e-9


def driven(path) -> tuple[float, float]:
    """Length [m] of a transit's path and the part of it driven in reverse (displacement against the heading)."""
    p = np.asarray(path, dtype=float)
    d = np.diff(p[:, :2], axis=0)
    seg = np.linalg.norm(d, axis=1)
    backward = d[:, 0] * np.cos(p[:-1, 2]) + d[:, 1] * np.sin(p[:-1, 2]) < 0
    return float(seg.sum()), float(seg[backward].sum())


@pytest.mark.slow
def test_the_shipped_cable_burial_runs_its_passes_back_and_forth_without_long_transits(cable):
    # The first transit runs from the start to the route's west end (1.12 m apart, round the block). Every other
    # transit between two passes of one stretch turns the rover onto the same line driven back (the lead poses
    # a track apart: a Reeds-Shepp distance of 0.63 m on the K10 mini's turning radius), and one runs from the
    # second stretch's backfill to the first's (1 m of route apart). On main before this the first stretch's dig
    # passes all ran east (a westward lead-out would run off the site within routes.max_lead, which ranked it
    # last) and each return drove 1.7-3.2 m, mostly in reverse: 12.3 m of transit, 5.5 m of it in reverse.
    _, _, js, _ = cable
    transits = [driven(p["path"]) for p in js["passes"] if p["kind"] == "transit"]
    first, *others = transits
    assert first[0] < 1.5
    assert sorted(length for length, _ in others)[-2] < 1.0, transits  # all turns but the run between stretches
    assert max(length for length, _ in others) < 2.0, transits
    assert sum(length for length, _ in transits) < 8.0, transits
    assert sum(back for _, back in transits) < 1.5, transits
    digs = [p["direction"] for p in js["passes"] if p["kind"] == "dig"]
    assert all(a != b for a, b in zip(digs[:2], digs[1:3])), digs  # the first stretch dug back and forth


@pytest.mark.slow
def test_the_shipped_cable_burial_books_every_planning_second_on_a_record_and_searches_its_dead_end_briefly(cable):
    # The records' timings add up to the task's: a transit tried for a pass and not driven is booked on that
    # pass. On main the 7 transits' OMPL times summed to 4.0 s of 24.4 s: backfill pass 7's nearest lead-in
    # (reverse) is unreachable and its two runs searched routes.max_checks = 300 000 checks each (about 22 s)
    # before the other direction was tried, a time no record held. Now each direction is first searched with
    # a tenth of the budget: the dead end costs 2 x 30 000 checks and the other direction's quick search,
    # conclusive (no run near its budget), is the one driven.
    _, _, js, _ = cable
    for part in ("ompl", "nlp", "terrain"):
        booked = sum(p["timing"].get(part, 0.0) for p in js["passes"])
        assert booked == pytest.approx(js["totals"]["planning_time"][part], rel=1e-9), part
    tried = [(i, p["timing"]["transit_attempts"]) for i, p in enumerate(js["passes"]) if "transit_attempts" in p["timing"]]
    assert tried, "the shipped run tries a transit it does not drive"
    budget = js["problem"]["routes"]["max_checks"]
    wasted = 0
    for i, attempts in tried:
        assert attempts[-1]["outcome"] == "driven" and all(a["outcome"] != "driven" for a in attempts[:-1])
        assert js["passes"][i]["timing"]["ompl"] == pytest.approx(sum(a["ompl"] for a in attempts[:-1]))
        assert max(attempts[-1]["checks"]) < attempts[-1]["max_checks"]  # the driven search was conclusive
        wasted += sum(sum(a["checks"]) for a in attempts[:-1])
    assert wasted <= 0.25 * budget  # on main: 2 runs x 300 000 checks on the dead end


@pytest.mark.slow
def test_a_task_result_reads_back_from_its_files_and_plot_redraws_its_figures(cable, tmp_path):
    from planner.cli import main
    from planner.run import read_any_result
    from planner.tasks.result import TaskResult

    result, paths, js, _ = cable
    back = read_any_result(paths["result.json"])
    assert isinstance(back, TaskResult)
    assert (back.name, back.kind, back.status, back.message) == (result.name, result.kind, result.status,
                                                                 result.message)
    assert back.to_dict() == js  # what it writes again is what was written
    np.testing.assert_array_equal(back.z, result.z)
    assert [label for label, _ in back.snapshots] == [label for label, _ in result.snapshots]
    for (_, a), (_, b) in zip(back.snapshots, result.snapshots):
        np.testing.assert_array_equal(a, b)
    assert [p.kind for p in back.passes] == [p.kind for p in result.passes]
    assert back.passes[0].achieved == result.passes[0].achieved
    assert main(["plot", str(paths["result.json"]), "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(TASK_FIGURES)
    assert main(["plot", str(paths["result.json"]), "--out", str(tmp_path / "x"), "--stations", "1"]) == 2


@pytest.mark.slow
def test_working_passes_record_their_schedules_and_depths(cable):
    _, _, js, _ = cable
    for p in js["passes"]:
        path = np.asarray(p["path"])
        assert path.ndim == 2 and path.shape[1] == 3
        if p["kind"] in ("dig", "backfill"):
            assert p["stations"] and {"s", "s_t", "beta_t_deg", "s_d", "sinkage"} <= set(p["stations"][0])
            assert ("achieved_depth" if p["kind"] == "dig" else "achieved_cover") in p
    digs = [np.asarray(p["achieved_depth"]) for p in js["passes"] if p["kind"] == "dig"]
    assert np.all(np.diff([d.mean() for d in digs]) > 0)  # every dig pass deepens the trench
    dirs = [p["direction"] for p in js["passes"] if p["kind"] == "dig"]
    assert "forward" in dirs and "reverse" in dirs  # back and forth, not back to the same end


def densify(path: np.ndarray, step: float = 0.005) -> np.ndarray:
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(np.hypot(*(b[:2] - a[:2])) / step))
        for i in range(1, n + 1):
            p = a + (b - a) * (i / n)
            p[2] = a[2] + math.remainder(b[2] - a[2], 2 * math.pi) * (i / n)
            out.append(p)
    return np.array(out)


@pytest.mark.slow
def test_no_transit_crosses_an_obstacle_or_an_open_trench(cable):
    """Checked on the transits interpolated every 5 mm, not just their vertices, on the terrain of their time."""
    result, _, js, terrain = cable
    site = js["problem"]
    trench_depth = site["routes"]["trench_depth"]
    x, y = terrain["x"], terrain["y"]
    h = float(np.diff(x)[0])
    maps = [terrain["z0"]] + [z for _, z in result.snapshots]
    n_work, checked = 0, 0
    for p in js["passes"]:
        if p["kind"] in ("dig", "backfill"):
            n_work += 1
            continue
        if p["kind"] != "transit":
            continue
        open_trench = HeightMap(float(x[0]), float(y[0]), h, (maps[n_work] < terrain["z0"] - trench_depth) * 1.0)
        poses = densify(np.asarray(p["path"]))
        pts = np.vstack([footprint_points(pose) for pose in poses])
        for cx, cy, r in site["circles"]:
            assert np.min(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)) > r
        for poly in site["polygons"]:
            assert not MplPath(np.asarray(poly)).contains_points(pts).any()
        # each wheel's rectangle (2 r along the heading, b across) on the open-trench mask of that time
        u, v = np.meshgrid(np.linspace(-ROVER.wheel.radius, ROVER.wheel.radius, 5),
                           np.linspace(-ROVER.wheel.width / 2, ROVER.wheel.width / 2, 5))
        u, v = u.ravel(), v.ravel()
        c, s_ = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        for pos, w in wheel_poses(ROVER, poses).items():
            wx, wy = w[:, :1] + u * c - v * s_, w[:, 1:] + u * s_ + v * c
            assert evaluate_height(open_trench, wx.ravel(), wy.ravel()).max() == 0.0, pos
        checked += len(poses)
    assert checked > 100


def short_task(tmp_path, **changes) -> Path:
    """A 0.5 m cable burial on a coarse grid: quick to plan (one or two passes)."""
    spec = {"task": "cable_burial", "soil": "toyoura", "rover": "k10-mini", "trenching_wheel": "rear-right",
            "site": {"x_range": [-1.0, 1.7], "y_range": [-0.6, 0.8], "spacing": 0.02},
            "start": {"x": -0.7, "y": 0.4, "heading_deg": 0},
            "passes": {"station_spacing": 0.1},
            "cable": {"route": [[0.0, 0.0], [0.5, 0.0]], "diameter": 0.01, "cover": 0.015},
            "limits": {"dig_passes": 1, "backfill_passes": 1}, "routes": {"runs": 1, "time_limit": 2.0}}
    for k, v in changes.items():
        spec[k] = v if not isinstance(v, dict) else {**spec.get(k, {}), **v}
    p = tmp_path / "task.yaml"
    p.write_text(yaml.safe_dump(spec))
    return p


@pytest.mark.slow
def test_a_route_through_an_obstacle_is_infeasible_and_named(tmp_path):
    spec = short_task(tmp_path, site={"circles": [[0.25, 0.0, 0.05]]})
    res = run_cli("solve", spec, "--out", tmp_path / "out")
    assert res.returncode == 1, res.stderr
    js = json.loads((tmp_path / "out" / "result.json").read_text())
    assert js["status"] == "infeasible"
    assert "obstacle circle 0" in js["message"] and "forward" in js["message"] and "reverse" in js["message"]
    assert "infeasible" in res.stdout and "\n" not in res.stdout.strip().splitlines()[0]


@pytest.mark.slow
def test_progress_on_a_task_is_a_line_per_step_as_it_is_done(tmp_path, capsys):
    from planner.cli import main

    spec = short_task(tmp_path)
    assert main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-plots", "--progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    js = json.loads((tmp_path / "out" / "result.json").read_text())
    assert len(err) == len(js["passes"]) >= 2  # a transit and a dig pass, then short of the depth
    for i, (line, p) in enumerate(zip(err, js["passes"]), start=1):
        assert line.startswith(f"step {i}: {p['kind']}, ") and p["message"] in line


@pytest.mark.slow
def test_a_task_spec_in_a_batch_is_carried_out_by_the_task_planner(tmp_path):
    from planner.batch import run_batch

    spec = short_task(tmp_path, site={"circles": [[0.25, 0.0, 0.05]]})  # infeasible before any search
    report = run_batch([spec], tmp_path / "batch", workers=1, progress=False, summary_plots=False)
    (rec,) = report.records
    assert rec["status"] == "infeasible" and "obstacle circle 0" in rec["message"]
    assert json.loads((tmp_path / "batch" / "task" / "result.json").read_text())["task"] == "cable_burial"


@pytest.mark.slow
def test_a_depth_out_of_reach_within_the_pass_limit_is_infeasible_and_the_same_seed_repeats_it(tmp_path):
    task = load_task(short_task(tmp_path))
    a, b = plan_task(task), plan_task(task)
    assert a.status == "infeasible"
    assert "short of the required 28.0 mm" in a.message and "limits.dig_passes" in a.message
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):  # wall-clock times differ, the plan must not
        d.pop("totals")
        for p in d["passes"]:
            p.pop("timing")
            p["message"] = p["message"].split(" (best of")[0]
    assert da == db
    assert np.array_equal(a.z, b.z)
    assert [p["kind"] for p in da["passes"]] == ["transit", "dig"]


@pytest.mark.slow
def test_the_shipped_ramp_reaches_its_target(tmp_path):
    result, _ = solve_task_file(PROBLEMS / "ramp.yaml", tmp_path, plots=False)
    assert result.success, result.message
    r = result.problem["ramp"]
    X, Y = np.meshgrid(result.x, result.y, indexing="ij")
    inside = MplPath(np.asarray(r["footprint"])).contains_points(np.column_stack([X.ravel(), Y.ravel()]))
    a0, a1 = np.asarray(r["axis"], float)
    u = (a1 - a0) / np.linalg.norm(a1 - a0)
    s = ((X.ravel() - a0[0]) * u[0] + (Y.ravel() - a0[1]) * u[1])[inside]
    target = np.minimum(r["slope"] * (s - s.min()), r["target_height"])
    err = (result.z - result.z0).ravel()[inside] - target
    assert math.sqrt(np.mean(err ** 2)) <= r["tolerance"]
    assert np.mean((result.z - result.z0).ravel()[inside]) > 0.5 * r["target_height"]  # soil was piled there


@pytest.mark.parametrize("change, expected", [
    ({"cable": {"cover": -0.01}}, "cable.cover = -0.01: allowed (0, 0.5] m"),
    ({"cable": {"diameter": 0.01, "colour": "red"}}, "cable.colour = 'red': unknown key; allowed: route, diameter"),
    ({"site": {"spacing": 0.5}}, "site.spacing = 0.5: allowed [0.002, 0.05] m"),
    ({"task": "trench"}, "task = 'trench': allowed cable_burial, ramp"),
    ({"cable": {"route": [[0, 0]]}}, "cable.route = [[0, 0]]: need at least 2 points"),
    ({"routes": {"planner": "SST"}}, "routes.planner = 'SST': allowed RRT, EST or KPIECE1"),
    ({"routes": {"reverse_cost": 0.5}}, "routes.reverse_cost = 0.5: allowed [1, 100]"),
    ({"cable": {"trench_width": 0.005}}, "cable.trench_width = 0.005: allowed (cable.diameter, 1] m"),
    ({"cable": {"route": [[0, 0], [2.5, 0]]}}, "cable.route[1] = [2.5, 0]: allowed inside the site"),
    # a route that crosses itself, and one that doubles back beside itself: the wheels would run in its trench
    ({"cable": {"route": [[0, 0], [1.2, 0], [0.6, 0.6], [0.6, -0.5]]}},
     "cable.route comes within 0.000 m of itself at [0.600, 0.000] and [0.600, 0.000] m"),
    ({"cable": {"route": [[0, 0], [1.2, 0], [1.2, 0.3], [0, 0.3]]}},
     "0.00 and 2.70 m along it): allowed a route whose parts more than 0.80 m apart along it stay 0.40 m apart"),
])
def test_bad_task_specs_are_one_line_errors_naming_the_field(tmp_path, change, expected):
    spec = short_task(tmp_path, **change)
    with pytest.raises(SpecError) as err:
        load_task(spec)
    assert expected in str(err.value) and "\n" not in str(err.value)
    res = run_cli("solve", spec, "--out", tmp_path / "out")
    assert res.returncode == 2 and res.stderr.startswith("error: ") and expected in res.stderr
    assert not (tmp_path / "out" / "result.json").exists()


def test_a_task_soil_file_is_read_beside_the_spec_and_its_errors_name_the_yaml_path(tmp_path, monkeypatch):
    def with_soil(soil) -> Path:
        p = short_task(tmp_path)
        spec = yaml.safe_load(p.read_text())
        p.write_text(yaml.safe_dump({**spec, "soil": soil}))
        return p

    (tmp_path / "sand.yaml").write_text("preset: toyoura\ncohesion: 500\n")
    spec = with_soil({"file": "sand.yaml"})
    monkeypatch.chdir("/")  # the file is found beside the spec, not in the working folder
    assert load_task(spec).soil.cohesion == 500.0
    with pytest.raises(SpecError, match=r"soil\.friction_angle_deg = 95: allowed \(0, 90\) deg"):
        load_task(with_soil({"preset": "toyoura", "friction_angle_deg": 95}))


# -- leads and the keep-out ---------------------------------------------------------------------------------
# A dig pass along y = 0 from x = 0 to 0.4 m by the rear-right wheel: driven forward (east) the rover's left
# wheels run on y = +0.3 m, driven in reverse (west) on y = -0.3 m. A trench already dug along the line (the
# pass's own, as after an earlier pass) makes both leads long: the front wheels must back out of it.
LEAD_LINE = np.column_stack([np.linspace(0.0, 0.4, 5), np.zeros(5)])


def lead_run(tmp_path, trenches=(), cable=None):
    """A TaskRun on a coarse site with the pass's own trench and ``trenches`` [(x0, x1, y0, y1)] 25 mm deep."""
    from planner.tasks.work import TaskRun

    run = TaskRun(load_task(short_task(tmp_path, site={"x_range": [-1.0, 1.4], "y_range": [-0.7, 0.7]},
                                       start={"x": -0.75, "y": 0.0, "heading_deg": 0})))
    hm = run.height_map
    X, Y = np.meshgrid(hm.x_nodes, hm.y_nodes, indexing="ij")
    z = np.array(hm.z)
    for x0, x1, y0, y1 in [(-0.02, 0.42, -0.02, 0.02), *trenches]:
        z[(X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)] -= 0.025
    run.height_map = HeightMap(hm.x0, hm.y0, hm.spacing, z)
    if cable is not None:
        run.cable_route, run.cable_half_width = np.asarray(cable, float), 0.02
    return run


def lead_dig(run):
    from planner.spec.targets import lateral_grid, one_side_target

    def target(path, direction):
        return one_side_target(lateral_grid(ROVER.wheel), [0.0] * len(path), depth=0.01, width=0.05,
                               bottom_width=0.014, pile_side="left")

    return run.working_pass("dig", LEAD_LINE, target, lambda run_, rec: {})


def lead_poses(rec) -> np.ndarray:
    """The lead-in and lead-out of a working pass's record, every 5 mm (its path: lead-in pose, stations, lead-out pose)."""
    path = np.asarray(rec.path)
    return np.vstack([densify(path[:2]), densify(path[-2:])])


def wheel_depths(z0: np.ndarray, hm: HeightMap, poses: np.ndarray) -> dict:
    """Per wheel, the deepest cut [m] below the undisturbed level under its rectangle (2 r by b) at the poses."""
    below = HeightMap(hm.x0, hm.y0, hm.spacing, z0 - hm.z)
    u, v = np.meshgrid(np.linspace(-ROVER.wheel.radius, ROVER.wheel.radius, 5),
                       np.linspace(-ROVER.wheel.width / 2, ROVER.wheel.width / 2, 5))
    u, v = u.ravel(), v.ravel()
    c, s_ = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    return {pos: float(evaluate_height(below, (w[:, :1] + u * c - v * s_).ravel(),
                                       (w[:, 1:] + u * s_ + v * c).ravel()).max())
            for pos, w in wheel_poses(ROVER, poses).items()}


@pytest.mark.slow
def test_a_lead_runs_in_the_pass_own_trench_and_is_accepted(tmp_path):
    run = lead_run(tmp_path)
    z_before = np.array(run.height_map.z)
    rec = lead_dig(run)
    assert rec.direction == "forward"  # the rover starts west of the line
    assert rec.lead[0] > ROVER.wheelbase  # the front wheels backed out of the trench
    # along the lead-in the right wheels roll in the pass's own trench (deeper than the keep-out threshold)
    depth = wheel_depths(run.z0, HeightMap(run.height_map.x0, run.height_map.y0, run.height_map.spacing, z_before),
                         densify(np.asarray(rec.path)[:2]))
    assert depth["front-right"] > run.task.routes.trench_depth
    assert depth["rear-left"] < 1e-9 and depth["front-left"] < 1e-9


@pytest.mark.slow
def test_a_lead_over_an_earlier_trench_takes_the_other_direction(tmp_path):
    """The forward lead-in would take the left wheels over a trench dug before (north of the line's west end)."""
    run = lead_run(tmp_path, trenches=[(-0.40, -0.20, 0.25, 0.35)])
    rec = lead_dig(run)
    assert rec.direction == "reverse"
    z_other = np.array(run.z0)  # the earlier trench alone, on an independent sampling of the wheels
    X, Y = np.meshgrid(run.height_map.x_nodes, run.height_map.y_nodes, indexing="ij")
    z_other[(X >= -0.40) & (X <= -0.20) & (Y >= 0.25) & (Y <= 0.35)] -= 0.025
    depth = wheel_depths(run.z0, HeightMap(run.height_map.x0, run.height_map.y0, run.height_map.spacing, z_other),
                         lead_poses(rec))
    assert max(depth.values()) < 1e-9, depth


def test_leads_blocked_both_ways_by_a_trench_and_a_cable_corridor_fail_naming_the_pass(tmp_path):
    from planner.tasks.records import TaskFailed

    run = lead_run(tmp_path, trenches=[(-0.40, -0.20, 0.25, 0.35)], cable=[[0.6, -0.3], [1.0, -0.3]])
    with pytest.raises(TaskFailed) as err:
        lead_dig(run)
    msg = err.value.message
    assert msg.startswith("dig pass 1: no way along the line: ") and "\n" not in msg
    forward, reverse = msg.split("; ")
    assert "forward: no clear lead-in" in forward and "enters the open trench" in forward
    assert "reverse: no clear lead-in" in reverse and "enters the cable corridor" in reverse
    assert "not the pass's own tracks" in forward and "before the first station" in reverse
    assert not err.value.causes  # a lead-in into the corridor is not a pass over the laid cable


def test_a_backfill_pass_whose_wheels_would_cross_the_laid_cable_is_not_driven_and_names_the_wheel(tmp_path):
    from planner.tasks.records import OVER_LAID_CABLE, TaskFailed

    # a cable laid across the line at x = 0.2 m: the rear wheels run over it whichever way the pass is driven
    run = lead_run(tmp_path, cable=[[0.2, -0.5], [0.2, 0.5]])
    run.cable_work = "cable"
    with pytest.raises(TaskFailed) as err:
        run.working_pass("backfill", LEAD_LINE, lambda path, direction: None, lambda run_, rec: {}, work="cable")
    msg = err.value.message
    assert msg.startswith("backfill pass 1: no way along the line: forward: wheel ") and "\n" not in msg
    assert err.value.causes == {OVER_LAID_CABLE}  # what the cable task words its failure after
    ways = msg.split(": no way along the line: ")[1].split("; ")
    assert [w.split(":")[0] for w in ways] == ["forward", "reverse"]
    for way, heading in zip(ways, (0.0, math.pi)):
        assert "enters the cable corridor, over the laid cable, with the rover at (" in way
        wheel = way.split("wheel ")[1].split(" ")[0]
        x, y = (float(v.strip().split(" ")[0]) for v in way.split("with the rover at (")[1].split(")")[0].split(","))
        contact = wheel_poses(ROVER, np.array([[x, y, heading]]))[wheel][0]
        # the named wheel is the one at the cable: its tread within reach of the corridor (the checker's margin)
        assert abs(contact[0] - 0.2) < run.cable_half_width + ROVER.wheel.radius + ROVER.wheel.width


def test_a_constant_offset_backfill_line_crosses_the_cable_at_a_bend_towards_its_spoil_and_the_swung_out_one_does_not():
    # The shipped route with its spoil on the left: along the spoil ridge (61 mm left of the route, driven either
    # way) the front-right wheel, a wheelbase ahead of the trenching one, cuts across the route beyond the first
    # bend (a left turn: the ridge is on its inside). backfill_offsets swings the line out there, computed from
    # the wheels' positions: every station then clears the corridor, by the pass's own check.
    from dynamics.multipass import centre_poses_for
    from planner.tasks.cable import backfill_offsets
    from dynamics.paths import extend, resample, right_normals
    from planner.tasks.work import TaskRun

    task = load_task(PROBLEMS / "cable-burial.yaml")
    run = TaskRun(task)
    run.cable_route = resample(task.cable.route, task.station_spacing)
    run.cable_half_width, run.cable_work = task.cable.corridor_half_width, "cable"
    line = resample(extend(task.cable.route, 0.05), task.station_spacing)
    normal, base, sigma = right_normals(line), 0.061, -1.0
    checker = run.checker()
    stations = run.lead_checker(np.zeros(run.height_map.z.shape, dtype=bool), checker)
    turn = math.atan2(0.12, 0.6)
    for direction, order in (("forward", 1), ("reverse", -1)):
        flat = centre_poses_for(ROVER, "rear-right", (line + sigma * base * normal)[::order])
        why = run.stations_clear(flat, stations, whose="over the laid cable")
        assert why is not None and why.startswith("wheel front-right enters the cable corridor"), why
        d = backfill_offsets(run, line, base, sigma, direction)
        assert np.all(d >= base - 1e-12)
        assert d.max() >= base + ROVER.wheelbase * math.sin(turn)  # the wheel ahead's shortfall at the bend
        swung = centre_poses_for(ROVER, "rear-right", (line + sigma * d[:, None] * normal)[::order])
        assert run.stations_clear(swung, stations) is None
        # the straight end away from the bends keeps the ridge's offset
        far = -1 if direction == "forward" else 0
        assert d[far] < base + 0.01


def test_pile_stretches_put_the_spoil_on_the_outside_of_each_bend():
    from planner.tasks.cable import pile_stretches

    route = [[0.0, 0.0], [0.7, 0.0], [1.3, 0.12], [2.0, 0.12]]  # left turn, then right turn
    (a, side_a), (b, side_b) = pile_stretches(route, "outside")
    assert (side_a, side_b) == ("right", "left")
    np.testing.assert_allclose(a[-1], b[0])
    np.testing.assert_allclose(a[-1], [1.0, 0.06], atol=1e-12)  # half-way between the bends
    np.testing.assert_allclose(np.vstack([a[:-1], b]), [[0, 0], [0.7, 0], [1.0, 0.06], [1.3, 0.12], [2.0, 0.12]])
    assert [s for _, s in pile_stretches(route, "left")] == ["left"]
    assert [s for _, s in pile_stretches([[0, 0], [1, 0]], "outside")] == ["left"]  # no bend
    assert [s for _, s in pile_stretches([[0, 0], [1, 0], [2, -1], [2, -2]], "outside")] == ["left"]  # right turns
    mirrored = pile_stretches([[x, -y] for x, y in route], "outside")
    assert [s for _, s in mirrored] == ["left", "right"]


def test_a_lead_stops_short_of_an_earlier_trench_when_the_checker_accepts_a_shorter_one(tmp_path):
    """Fresh ground at the line's start (the checker accepts at once), an earlier trench 12 cm behind it."""
    from dynamics.multipass import centre_poses_for

    run = lead_run(tmp_path, trenches=[(-0.16, -0.12, 0.25, 0.35)])
    z = np.array(run.height_map.z)
    z[np.abs(np.array(run.height_map.z) - run.z0) > 0] = 0.0  # undo the pass's own trench: fresh line
    X, Y = np.meshgrid(run.height_map.x_nodes, run.height_map.y_nodes, indexing="ij")
    z[(X >= -0.16) & (X <= -0.12) & (Y >= 0.25) & (Y <= 0.35)] -= 0.025
    run.height_map = HeightMap(run.height_map.x0, run.height_map.y0, run.height_map.spacing, z)
    poses = centre_poses_for(ROVER, "rear-right", LEAD_LINE)
    checker = run.checker()
    assert checker.violation(*poses[0]) is None
    other = run.lead_checker(run.own_nodes(poses), checker)
    d, why, note = run.lead(tuple(poses[0]), -1, checker, other)
    assert why is None and 0.0 <= d < 0.05 and note.startswith(f"shortened to {d:.2f} m: wheel rear-left enters")
    d_all, _, _ = run.lead(tuple(poses[0]), -1, checker)  # the transit checker alone: a lead over the trench
    lead = np.array([run._along(tuple(poses[0]), -s) for s in np.arange(0.0, d_all + 1e-9, 0.005)])
    assert wheel_depths(run.z0, run.height_map, lead)["rear-left"] > 0.02
    lead = np.array([run._along(tuple(poses[0]), -s) for s in np.arange(0.0, d + 1e-9, 0.005)])
    assert max(wheel_depths(run.z0, run.height_map, lead).values()) < 1e-9


# -- a pass line across another work's trench ---------------------------------------------------------------
# Line A: the LEAD_LINE dig pass on fresh ground (its trench on y = 0 is deeper than routes.trench_depth from
# x = 0.3 m to 0.4 m, where its front-right wheel's rut runs in it). Line B, north-south through that deep
# part, is another line (another work): its right wheels would drive through A's trench whichever way it runs.
def north_line(x: float) -> np.ndarray:
    return np.column_stack([np.full(6, x), np.linspace(-0.4, 0.75, 6)])


@pytest.fixture(scope="module")
def after_line_a(tmp_path_factory):
    from planner.tasks.work import TaskRun

    spec = short_task(tmp_path_factory.mktemp("crossing"), site={"x_range": [-1.0, 1.6], "y_range": [-1.0, 1.4]},
                      start={"x": -0.75, "y": 0.0, "heading_deg": 0})
    run = TaskRun(load_task(spec))
    lead_dig(run)
    return run


def dig_along(run, line):
    from planner.spec.targets import lateral_grid, one_side_target

    def target(path, direction):
        return one_side_target(lateral_grid(ROVER.wheel), [0.0] * len(path), depth=0.01, width=0.05,
                               bottom_width=0.014, pile_side="left")

    return run.working_pass("dig", line, target, lambda run_, rec: {})


@pytest.mark.slow
def test_a_pass_whose_wheels_would_enter_another_line_trench_fails_naming_the_wheel_and_where(after_line_a):
    """On main this pass was carried out (driven in reverse) with its front-right wheel through A's trench."""
    import copy

    from dynamics.multipass import centre_poses_for
    from planner.tasks.records import TaskFailed

    run = copy.deepcopy(after_line_a)
    z_a = np.array(run.height_map.z)
    # the refusal is right: on an independent sampling some wheel of B meets A's open trench, both ways
    for path in (north_line(0.35), north_line(0.35)[::-1]):
        depth = wheel_depths(run.z0, run.height_map, densify(centre_poses_for(ROVER, "rear-right", path)))
        assert max(depth.values()) > run.task.routes.trench_depth, depth
    with pytest.raises(TaskFailed) as err:
        dig_along(run, north_line(0.35))
    msg = err.value.message
    assert msg.startswith("dig pass 2: no way along the line: ") and "\n" not in msg
    forward, reverse = msg.removeprefix("dig pass 2: no way along the line: ").split("; ")
    for part, direction in ((forward, "forward"), (reverse, "reverse")):
        assert part.startswith(f"{direction}: wheel front-right enters the open trench, not the pass's own work, "
                               "with the rover at ("), part
        assert part.endswith(" m along the pass"), part
    assert np.array_equal(run.height_map.z, z_a)  # refused before it carved
    assert [r.kind for r in run.records if r.kind != "transit"] == ["dig"]


@pytest.mark.slow
def test_a_pass_beside_another_line_trench_is_carried_out(after_line_a):
    """The same line 0.85 m further east: no wheel of it meets A's trench, ruts or spoil."""
    import copy

    from dynamics.multipass import centre_poses_for

    run = copy.deepcopy(after_line_a)
    for path in (north_line(1.2), north_line(1.2)[::-1]):
        depth = wheel_depths(run.z0, run.height_map, densify(centre_poses_for(ROVER, "rear-right", path)))
        assert max(depth.values()) < 1e-9, depth
    rec = dig_along(run, north_line(1.2))
    assert rec.message.startswith("dig pass 2 (") and run.n_working == 2
    assert np.min(run.height_map.z - run.z0) < -run.task.routes.trench_depth  # it dug


def test_the_footprint_check_turns_the_short_way_between_headings_either_side_of_pi(tmp_path):
    # Two poses 7.5 cm apart heading west, whose arctan2 headings straddle +-pi: the rover does not turn,
    # so an obstacle off its side, beyond its half-width and half-length, is clear. A linear blend of the
    # headings would sweep the rectangle through a half turn and meet it with a corner (a false "hits").
    from planner.tasks.work import TaskRun

    run = TaskRun(load_task(short_task(tmp_path)))
    a, b = run.footprint.half_length, run.footprint.half_width
    r, y0 = 0.005, 0.1
    x0, x1 = 0.34, 0.265  # checked every 1 cm: 8 steps
    x, yaw = x0 + 3 / 8 * (x1 - x0), math.pi / 4  # the blend's pose 3/8 of the way; its front-left corner:
    corner = (x + a * math.cos(yaw) - b * math.sin(yaw), y0 + a * math.sin(yaw) + b * math.cos(yaw))
    obstacle = (corner[0], corner[1] - 0.5 * r, r)
    assert obstacle[1] - r - y0 > max(a, b) + 0.02  # clear of the rover heading west (or east) anywhere
    run.site = replace(run.site, circles=(obstacle,))
    assert run.site.footprint_violation(run.footprint, x, y0, yaw) == "hits obstacle circle 0"
    poses = np.array([[x0, y0, math.pi - 1e-3], [x1, y0, -math.pi + 1e-3]])
    assert run.footprint_clear(poses) is None


def test_a_lead_out_that_would_run_off_the_site_within_max_lead_does_not_send_the_rover_round(tmp_path):
    """The rover waits east of LEAD_LINE heading west; the site ends 0.8 m west of the line.

    Driven in reverse (west) the pass starts 0.4 m ahead of the rover; its lead-out, straight on west, runs off
    the site within routes.max_lead (1.2 m) but needs far less. On main that ranked reverse after forward, whose
    lead-in pose lies west of the line heading east: a transit round the line (a turn and 0.8 m more).
    """
    from planner.tasks.work import TaskRun

    run = TaskRun(load_task(short_task(tmp_path, site={"x_range": [-0.8, 2.4], "y_range": [-0.7, 0.7]},
                                       start={"x": 0.95, "y": 0.0, "heading_deg": 180})))
    start = np.array(run.pose)
    rec = lead_dig(run)
    assert rec.direction == "reverse", rec.message
    x_end = np.asarray(rec.path)[-1, 0]
    assert x_end - ROVER.wheelbase > run.task.x_range[0]  # the lead-out ended inside the site, short of its edge
    transits = [r for r in run.records if r.kind == "transit"]
    driven = sum(float(np.linalg.norm(np.diff(r.path[:, :2], axis=0), axis=1).sum()) for r in transits)
    # the straight run back to the reverse lead-in pose (the rover stands on the line's prolongation, headed along it)
    assert driven < 1.2 * np.hypot(*(np.asarray(rec.path)[0, :2] - start[:2])) + 0.05, driven


@pytest.mark.slow
def test_a_pass_whose_lead_out_is_blocked_after_it_is_undone_and_driven_the_other_way(tmp_path):
    """A post 4 cm beyond the front of the rover at the reverse pass's last station: no lead-out that way.

    The rover waits east of the line heading west, so reverse (nearest) is planned first; its lead-out,
    known only once the pass has carved its ruts, runs into the post. The pass is undone (the terrain as
    before it) and driven forward. (On main the task failed: "no clear lead-out".)
    """
    from dynamics.multipass import centre_poses_for
    from planner.routes import Footprint
    from planner.tasks.work import TaskRun

    last = centre_poses_for(ROVER, "rear-right", LEAD_LINE[::-1])[-1]
    r = 0.03
    post = last[:2] + (Footprint.of(ROVER).half_length + 0.04 + r) * np.array([math.cos(last[2]), math.sin(last[2])])
    run = TaskRun(load_task(short_task(tmp_path, site={"x_range": [-1.8, 2.4], "y_range": [-0.7, 0.7],
                                                       "circles": [[float(post[0]), float(post[1]), r]]},
                                       start={"x": 0.95, "y": 0.0, "heading_deg": 180})))
    rec = lead_dig(run)
    assert rec.direction == "forward", rec.message
    assert [r_.kind for r_ in run.records] == ["transit", "dig"]  # the undone reverse pass left no record
    # the terrain is that of one forward pass: nothing carved west of the line's start (the undone pass's lead-out end)
    X, Y = np.meshgrid(run.height_map.x_nodes, run.height_map.y_nodes, indexing="ij")
    west = X < -0.15
    assert np.max(np.abs(run.height_map.z - run.z0)[west]) < 1e-12
    # the undone pass's schedule and carving, and the transit planned for it, are booked on the pass driven
    tried = rec.timing["transit_attempts"]
    assert [(a["direction"], a["outcome"]) for a in tried] == [("reverse", "lead-out blocked"), ("forward", "driven")]
    assert rec.timing["ompl"] == pytest.approx(tried[0]["ompl"]) and rec.timing["ompl"] > 0
    for part in ("ompl", "nlp", "terrain"):
        assert sum(r_.timing.get(part, 0.0) for r_ in run.records) == pytest.approx(run.timing[part], rel=1e-9), part


@pytest.mark.slow
def test_quick_transit_searches_too_small_to_conclude_are_searched_again_with_the_full_budget(tmp_path, monkeypatch):
    """A quick budget of a few checks concludes nothing: every direction is put back ("deferred") and then
    searched with the full budget in the nearest-first order, which gives the plan of full searches only."""
    from dynamics.multipass import centre_poses_for
    from planner.routes import Footprint
    from planner.tasks import working  # where working_pass looks QUICK_CHECKS up
    from planner.tasks.work import TaskRun

    last = centre_poses_for(ROVER, "rear-right", LEAD_LINE[::-1])[-1]
    r = 0.03
    post = last[:2] + (Footprint.of(ROVER).half_length + 0.04 + r) * np.array([math.cos(last[2]), math.sin(last[2])])
    spec = load_task(short_task(tmp_path, site={"x_range": [-1.8, 2.4], "y_range": [-0.7, 0.7],
                                                "circles": [[float(post[0]), float(post[1]), r]]},
                                start={"x": 0.95, "y": 0.0, "heading_deg": 180}))
    runs = {}
    for share in (1.0, 1e-5):  # 1: no quick search (its budget is the full one); 1e-5: 3 checks
        monkeypatch.setattr(working, "QUICK_CHECKS", share)
        run = TaskRun(spec)
        runs[share] = (lead_dig(run), run)
    (full, run_full), (rec, run) = runs[1.0], runs[1e-5]
    tried = rec.timing["transit_attempts"]
    assert [(a["direction"], a["outcome"]) for a in tried] == [
        ("reverse", "deferred"), ("forward", "deferred"), ("reverse", "lead-out blocked"), ("forward", "driven")]
    assert [a["max_checks"] for a in tried] == [3, 3, spec.routes.search.max_checks, spec.routes.search.max_checks]
    assert [(a["direction"], a["outcome"]) for a in full.timing["transit_attempts"]] == [
        ("reverse", "lead-out blocked"), ("forward", "driven")]
    assert [r_.kind for r_ in run.records] == [r_.kind for r_ in run_full.records] == ["transit", "dig"]
    for a, b in zip(run.records, run_full.records):
        np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(run.height_map.z, run_full.height_map.z)
    assert sum(r_.timing.get("ompl", 0.0) for r_ in run.records) == pytest.approx(run.timing["ompl"], rel=1e-9)
