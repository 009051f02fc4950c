"""The CLI contract on hostile input (issue 11): exit 0, 1 or 2 only, one line, no traceback, no NaN.

Each test here failed before its fix: negative numbers in scientific notation
taken for options (item 1), sharpness without a sensible range (2), a load
too heavy for the wheel blamed on a sinkage the user never gave (3), output
places checked only after the work, with tracebacks (4), complex YAML keys
(5), the station cap dodged by a spacing (6), malformed result.json files
(8), plot stations silently dropped (9), glyph warnings for a spec name (12).
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import pytest

from dynamics.branching import SHARPNESS_MAX, SHARPNESS_MIN, Ops
from dynamics.presets import soil, wheel
from dynamics.trench import sinkage_for_load
from dynamics.wheel import evaluate_wheel
from planner.cli import main
from planner.spec import MAX_STATIONS, SpecError, load_spec_text

TINY = (Path(__file__).parent / "data" / "tiny.yaml").read_text()

WHEEL = ["wheel", "--load", "10", "--slip-angle-deg", "30"]
PROFILE = ["profile", "--slip", "0.5", "--slip-angle-deg", "30"]


def one_line_error(capsys, argv, *, status=2) -> str:
    assert main(argv) == status
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), cap.err
    assert "Traceback" not in cap.err
    return lines[0]


# -- item 1: values the program writes are accepted back -------------------------------------------
@pytest.mark.parametrize("flag, value", [("--slip", "-5e-1"), ("--slip-angle-deg", "-6e-16"),
                                         ("--slip-angle-deg", "-3.0E+01"), ("--slip", "-.5")])
def test_negative_numbers_in_any_notation_are_values(capsys, flag, value):
    base = ["wheel", "--load", "10", "--slip", "0.2", "--json"]
    i = base.index(flag) if flag in base else None
    argv = base[:i] + base[i + 2:] if i is not None else list(base)
    assert main(argv + [flag, value]) == 0
    spaced = json.loads(capsys.readouterr().out)
    assert main(argv + [f"{flag}={value}"]) == 0
    assert json.loads(capsys.readouterr().out) == spaced


@pytest.mark.parametrize("argv", [["wheel", "--load", "10", "--slip", "0.5", "--slip-angle-deg", "30", "--slip-angle", "0.52"],
                                  ["profile", "--sinkage", "0.015", "--slip", "0.5", "--slip-angle-deg", "30", "--slip-angle", "0.52"],
                                  ["wheel", "--load", "10", "--slip", "0.5", "--slip-angle-deg", "30", "--mod", "reference"]])
def test_an_abbreviated_option_is_refused_not_taken_for_another(capsys, argv):
    # `--slip-angle 0.52` (radians, as the Python API takes) once ran silently at 0.52 deg
    line = one_line_error(capsys, argv)
    assert "unrecognized arguments" in line and argv[-2] in line


@pytest.mark.parametrize("value", ["-inf", "-Infinity", "-nan", "-1e400"])
def test_negative_non_finite_values_reach_the_range_check(capsys, value):
    line = one_line_error(capsys, ["wheel", "--slip", "0.5", "--load", value])
    assert "load" in line and "allowed" in line and "expected one argument" not in line


# -- item 2: sharpness has a range in which the outputs are finite and sensible --------------------
@pytest.mark.parametrize("k", [SHARPNESS_MIN, SHARPNESS_MAX])
def test_sharpness_ends_give_finite_outputs_close_to_the_exact_model(k):
    s, w = soil("icra2019"), wheel("k10-mini")
    states = dict(slip_ratio=[-1.0, 0.0, 0.5, 0.9], slip_angle=[0.0, 0.3, -1.0, 1.5])
    exact = evaluate_wheel(s, w, load=10.0, **states)
    smooth = evaluate_wheel(s, w, load=10.0, ops=Ops.smooth(k), **states)
    for key in exact:
        assert all(math.isfinite(v) for v in smooth[key]), key
    rel = abs(smooth["sinkage"] - exact["sinkage"]) / exact["sinkage"]
    assert rel.max() < 0.03  # measured 2.4 % at 0.1 over 200 random states, 1e-11 at 1000
    assert abs(smooth["Fz"] - 10.0).max() < 0.3


@pytest.mark.parametrize("k", ["1e300", "1e-300", "1e-6", "1e-5", "0.05", "2000", "0", "nan", "inf"])
def test_sharpness_outside_its_range_is_one_line_naming_it(capsys, k):
    for argv in (WHEEL + ["--slip", "0.5"], PROFILE + ["--load", "10"]):
        line = one_line_error(capsys, argv + ["--smooth", "--sharpness", k])
        assert "sharpness" in line and f"[{SHARPNESS_MIN:g}, {SHARPNESS_MAX:g}]" in line


# -- item 3: a load the wheel cannot carry names the load and the largest one it can -------------
def test_too_heavy_load_names_the_load_and_the_largest_one_carried(capsys):
    line = one_line_error(capsys, PROFILE + ["--load", "1e5"])
    assert line.startswith("error: load = 100000 N") and "sinkage =" not in line
    largest = float(line.split("allowed (0, ")[1].split("]")[0])
    s, w = soil("icra2019"), wheel("k10-mini")
    # the largest load named is carried at (nearly) the trench model's sinkage limit, r
    assert sinkage_for_load(s, w, 0.99 * largest, 0.5, math.radians(30)) <= w.radius
    assert main(PROFILE + ["--load", f"{0.99 * largest}"]) == 0
    capsys.readouterr()
    assert main(PROFILE + ["--load", f"{1.05 * largest}"]) == 2


def test_wheel_with_a_load_it_cannot_carry_prints_the_state_reached_and_exits_1(capsys):
    # before: the unbalanced state was printed with a warning and exit 0, a success the model contradicts
    assert main(["wheel", "--load", "1e5", "--slip", "0.3", "--json"]) == 1
    cap = capsys.readouterr()
    state = json.loads(cap.out)
    assert state["Fz"] < 1e3 and cap.err.startswith("not carried: ") and cap.err.count("\n") == 1
    assert main(["wheel", "--load", "10", "--slip", "0.3", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["Fz"] == pytest.approx(10.0, rel=1e-3)


# -- item 4: the output place is checked before any work -------------------------------------------
@pytest.fixture()
def places(tmp_path):
    (tmp_path / "a-file").write_text("keep me")
    (tmp_path / "a-folder.png").mkdir()
    return tmp_path


@pytest.mark.parametrize("out, reason", [
    ("{t}/x.txt", "allowed file types"), ("{t}/a-folder.png", "not a regular file"), ("{t}", "allowed file types"),
    ("{t}/a-file/x.png", "is not a folder"), ("/proc/x.png", "cannot create a file"), ("", "expected a file name"),
])
def test_profile_out_place_is_checked_first(capsys, places, out, reason):
    line = one_line_error(capsys, PROFILE + ["--load", "10", "--out", out.format(t=places)])
    assert "--out" in line and reason in line
    assert sorted(p.name for p in places.iterdir()) == ["a-file", "a-folder.png"]
    assert (places / "a-file").read_text() == "keep me"


@pytest.mark.parametrize("out, reason", [
    ("{t}/a-file", "exists and is not a folder"), ("{t}/a-file/sub", "is not a folder"),
    ("/dev/null", "exists and is not a folder"), ("/proc/trenchplan-out", "cannot create a file"),
    ("", "expected a folder name"), ("  ", "expected a folder name"),
])
def test_solve_and_plot_out_places_are_checked_before_any_work(capsys, places, out, reason, monkeypatch):
    import planner.schedule

    def never(*a, **k):
        raise AssertionError("the solver ran before the output place was checked")

    monkeypatch.setattr(planner.schedule, "solve", never)
    spec = places / "tiny.yaml"
    spec.write_text(TINY)
    line = one_line_error(capsys, ["solve", str(spec), "--out", out.format(t=places)])
    assert "--out" in line and reason in line
    result = Path(__file__).parent / "data" / "result_tiny.json"
    line = one_line_error(capsys, ["plot", str(result), "--out", out.format(t=places)])
    assert "--out" in line and reason in line
    assert sorted(p.name for p in places.iterdir()) == ["a-file", "a-folder.png", "tiny.yaml"]


# -- item 5: complex YAML keys ------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("text", ["? [a, b]\n: 1\n", "{a: 1}: 2\n", TINY + "? {x: 1}\n: 2\n",
                                  "trench:\n  ? [length]\n  : 1\n", "[" * 3000 + "]" * 3000])
def test_complex_yaml_keys_and_deep_nesting_are_one_line_spec_errors(text):
    with pytest.raises(SpecError) as exc:
        load_spec_text(text, "bad.yaml")
    assert "\n" not in str(exc.value) and str(exc.value).startswith("bad.yaml")


# -- item 6: the station cap holds however the stations are given ---------------------------------
@pytest.mark.parametrize("spacing", ["1e-4", "1e-7", "1e-300"])
def test_station_cap_holds_for_a_spacing(spacing):
    text = TINY.replace("length: 0.1, stations: 3", "length: 1.0, spacing: " + spacing)
    with pytest.raises(SpecError, match=f"at most {MAX_STATIONS}"):
        load_spec_text(text, "s.yaml")


def test_spacing_just_inside_the_cap_is_accepted():
    spec = load_spec_text(TINY.replace("stations: 3", f"spacing: {0.1 / (MAX_STATIONS - 1.5)!r}"), "s.yaml")
    assert spec.trench.n_stations() == len(spec.trench.positions()) <= MAX_STATIONS


# -- item 8: a result file is validated when it is read --------------------------------------------
RESULT = Path(__file__).parent / "data" / "result_tiny.json"


def _mutate(f):
    d = json.loads(RESULT.read_text())
    f(d)
    return d


BAD_RESULTS = {
    "top-level list": [], "null": None, "number": 3, "string": "result",
    "solver null": _mutate(lambda d: d.update(solver=None)),
    "stations a string": _mutate(lambda d: d.update(stations="abc")),
    "stations ints": _mutate(lambda d: d.update(stations=[1, 2, 3])),
    "problem.target a string": _mutate(lambda d: d["problem"].update(target="deep")),
    "problem.constraints a list": _mutate(lambda d: d["problem"].update(constraints=[1])),
    "target weight a string": _mutate(lambda d: d["problem"]["target"].update(weight="w")),
    "profiles too short": _mutate(lambda d: d["profiles"]["achieved"].pop()),
    "profile row too short": _mutate(lambda d: d["profiles"]["target"][1].pop()),
    "station field a string": _mutate(lambda d: d["stations"][0].update(depth="deep")),
    "shape a number": _mutate(lambda d: d["stations"][0].update(shape=3)),
    "status unknown": _mutate(lambda d: d.update(status="great")),
    "y not numbers": _mutate(lambda d: d["profiles"].update(y=["a"] * len(d["profiles"]["y"]))),
}


@pytest.mark.parametrize("name", sorted(BAD_RESULTS))
def test_plot_of_a_malformed_result_is_one_line_and_writes_nothing(capsys, tmp_path, name):
    bad = tmp_path / "result.json"
    bad.write_text(json.dumps(BAD_RESULTS[name]))
    line = one_line_error(capsys, ["plot", str(bad)])
    assert "not a trenchplan result" in line
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]


# -- item 9: plot stations are checked, and negative ones need no '=' -----------------------------
@pytest.mark.parametrize("stations", ["100,200", "3", "-4", "0,-9"])
def test_plot_stations_out_of_range_are_refused(capsys, tmp_path, stations):
    line = one_line_error(capsys, ["plot", str(RESULT), "--out", str(tmp_path), "--stations", stations])
    assert "stations" in line and "allowed [-3, 2]" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_shipped_result_plots_and_negative_stations_count_from_the_end(capsys, tmp_path):
    assert main(["plot", str(RESULT), "--out", str(tmp_path), "--stations", "-1,-3"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["schedule.png", "sections.png", "traction.png",
                                                         "trench.png"]


# -- item 12: a spec name the plot font cannot draw ---------------------------------------------
def test_a_name_with_glyphs_the_font_lacks_plots_without_warnings():
    import io

    import matplotlib.pyplot as plt

    from planner.output import read_result
    from planner.plots import drawable, plot_schedule

    result = read_result(RESULT)
    result.name = "Graben 名前 \u2603 \U0001F69C"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = plot_schedule(result)
        fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)
    assert drawable(result.name) == "Graben ?? \u2603 ?"  # DejaVu Sans has the snowman, not the rest


# -- item 7: unreachable targets are refused, and a missed target is not a success --------------
LOAD_MODE = TINY.replace("sinkage: {mode: fixed, value: 0.015}\n", "")


@pytest.mark.parametrize("text, field, limit", [
    (LOAD_MODE.replace("depth: 0.012", "depth: 0.5"), "target.depth = 0.5", "0.048 m (the wheel radius"),
    (LOAD_MODE.replace("depth: 0.012", "depth: 0.06"), "target.depth = 0.06", "0.048 m (the wheel radius"),
    (TINY.replace("depth: 0.012", "depth: 0.02"), "target.depth = 0.02", "0.015 m (sinkage.value"),
    (LOAD_MODE.replace("kind: depth-width, depth: 0.012", "kind: depth-ramp, depth_start: 0.01, depth_end: 0.05"),
     "target.depth_end = 0.05", "0.048 m"),
    (LOAD_MODE.replace("kind: depth-width, depth: 0.012, width: 0.06, bottom_width: 0.02",
                       "kind: polyline, points: [[-0.03, 0], [0, -0.07], [0.03, 0]]"),
     "target.points: deepest point 0.07 m below the surface", "0.048 m"),
    (LOAD_MODE.replace("constraints: {enforce_traction: false}", "constraints: {max_sinkage: 0.01}"),
     "target.depth = 0.012", "0.01 m (constraints.max_sinkage"),
])
def test_a_target_deeper_than_any_trench_of_the_wheel_is_refused(text, field, limit):
    with pytest.raises(SpecError) as exc:
        load_spec_text(text, "t.yaml").to_problem()
    msg = str(exc.value)
    assert msg.startswith(f"t.yaml: {field}: deeper than any trench") and f"allowed up to {limit}" in msg, msg


@pytest.mark.slow
def test_a_verified_schedule_that_misses_the_target_ends_target_not_reached(capsys, tmp_path):
    from planner.problem import DEFAULT_TOLERANCE_FRACTION
    from planner.schedule import solve

    spec = tmp_path / "deep.yaml"
    spec.write_text(LOAD_MODE.replace("depth: 0.012, width: 0.06", "depth: 0.045, width: 0.03"))  # 10 N digs ~12 mm
    assert main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-plots"]) == 1
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert data["status"] == "target-not-reached" and not data["success"]
    errors = [s["profile_error"] for s in data["stations"]]
    assert max(errors) > DEFAULT_TOLERANCE_FRACTION * 0.045 == 0.015
    assert "the default tolerance, a third of its depth, 15 mm" in data["message"]
    assert data["verification"]["worst_violation"] <= 1e-3
    assert "target-not-reached" in capsys.readouterr().out
    loose = load_spec_text(spec.read_text().replace("bottom_width: 0.02", f"bottom_width: 0.02, tolerance: "
                                                    f"{1.01 * max(errors)!r}"), "loose.yaml").to_problem()
    assert solve(loose).status == "success"


@pytest.mark.parametrize("extra, message", [
    ("objective: {profile: 1e300}", "objective.profile = 1e+300: allowed [0, 1e+06]"),
    ("solver: {verify_tol: 1e300}", "solver.verify_tol = 1e+300: allowed [1e-09, 0.1]"),
    ("solver: {verify_tol: 1e-300}", "solver.verify_tol = 1e-300: allowed [1e-09, 0.1]"),
    ("rover: {preset: k10-mini, mass: 1e-9}", "rover.mass = 1e-09: its wheel loads"),
    ("rover: {preset: k10-mini, gravity: 1e-12}", "rover.mass = 4.07747: its wheel loads"),
])
def test_numbers_that_broke_the_solve_are_spec_errors(extra, message):
    """Found by hand after the property tests: IPOPT overflow, a tolerance that passes anything or
    nothing, wheel loads below the model's range reported as `load`, a field the user never gave."""
    with pytest.raises(SpecError, match=re.escape(message)):
        base = TINY.replace("rover: k10-mini\n", "") if extra.startswith("rover") else TINY
        load_spec_text(base + extra + "\n", "h.yaml").to_problem()


def test_a_target_off_the_lateral_grid_is_refused_not_a_silent_success():
    with pytest.raises(SpecError, match="no point of it lies below the surface on the lateral grid"):
        load_spec_text(TINY.replace("bottom_width: 0.02}", "bottom_width: 0.02, center_y: 1}"), "c.yaml").to_problem()
