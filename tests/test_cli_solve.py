"""`trenchplan solve` / `trenchplan plot` end to end with the real solver on small specs."""

from __future__ import annotations

import csv
import json

import pytest

from planner.cli import main
from planner.plots import FIGURES

STATION_KEYS = ("x", "t", "s_t", "beta_t_deg", "s_d", "sinkage", "depth", "shape", "traction_margin", "torque",
                "profile_error")

FEASIBLE = """
# Rear wheel digs a shallow trench on lunar simulant; the rover can pull there.
soil: lunar
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.2, stations: 5, speed: 0.03}
target: {kind: depth-width, depth: 0.008, width: 0.05, bottom_width: 0.01}
constraints: {traction_margin: 0.0}
solver: {multistart: 2}
"""

# On the seed paper's Table I sand the drawbar pull of a 10 N K10 mini wheel is negative at every slip
# (docs/wheel.md, "Physics check"): no schedule keeps net traction positive.
INFEASIBLE = """
# No traction on icra2019 sand.
soil: icra2019
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.2, stations: 4, speed: 0.03}
target: {kind: depth-width, depth: 0.02, width: 0.06}
constraints: {traction_margin: 0.5}
solver: {multistart: 1}
"""


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    d = tmp_path_factory.mktemp("solve")
    spec = d / "small.yaml"
    spec.write_text(FEASIBLE)
    code = main(["solve", str(spec), "--out", str(d / "out")])
    return code, d / "out"


@pytest.mark.slow
def test_solve_writes_result_schedule_and_figures(solved):
    code, out = solved
    data = json.loads((out / "result.json").read_text())
    assert data["status"] == "success" and data["success"] is True and code == 0, data["message"]
    assert data["trench_model"] == "reference" == data["problem"]["trench_model"]  # the default reading
    for key in ("iterations", "return_status", "wall_time"):
        assert key in data["solver"]
    assert data["soil"]["name"] == "lunar" and data["wheel"]["name"] == "k10-mini"
    assert len(data["stations"]) == 5
    for st in data["stations"]:
        assert set(STATION_KEYS) <= set(st)
    rows = list(csv.DictReader((out / "schedule.csv").open()))
    assert [float(r["s_t"]) for r in rows] == pytest.approx([st["s_t"] for st in data["stations"]])
    for name in FIGURES:
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_feasible_small_spec_succeeds_and_digs_toward_the_target(solved):
    code, out = solved
    data = json.loads((out / "result.json").read_text())
    assert code == 0, data["message"]
    tol = data["verification"]["tolerance"]
    for st in data["stations"]:
        assert st["traction_margin"] >= -tol  # verified on the exact models
        assert -90 <= st["beta_t_deg"] <= 90 and -1 <= st["s_t"] < 1
        assert st["depth"] > 0.5 * 0.008  # a real trench, at least half the target depth
        assert st["profile_error"] < 0.008  # closer than leaving the ground untouched


@pytest.mark.slow
def test_plot_redraws_from_result_json(solved, tmp_path, capsys):
    _, out = solved
    assert main(["plot", str(out / "result.json"), "--out", str(tmp_path), "--stations", "0,4"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(FIGURES)


@pytest.mark.slow
def test_infeasible_spec_reports_the_traction_group(tmp_path, capsys):
    spec = tmp_path / "infeasible.yaml"
    spec.write_text(INFEASIBLE)
    code = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-plots"])
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert code == 1
    assert data["success"] is False and data["status"] in ("infeasible", "verification-failed")
    assert "traction" in data["message"]
    assert data["verification"]["groups"]["traction"] > 0
    assert min(st["traction_margin"] for st in data["stations"]) < 0
    assert data["status"] in capsys.readouterr().out


@pytest.mark.parametrize("text, expected", [
    (FEASIBLE.replace("depth: 0.008", "depth: -0.008"), "target.depth = -0.008: allowed (0, 1] m"),
    (FEASIBLE + "bogus: 1\n", "bogus = 1: unknown key"),
    (FEASIBLE.replace("soil: lunar", "soil: moon"), "soil.preset = 'moon': unknown preset"),
])
def test_bad_spec_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, text, expected):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    assert main(["solve", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_missing_spec_and_missing_result_exit_2(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such spec file" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "nope.json")]) == 2
    assert "no such result file" in capsys.readouterr().err
    assert main(["solve", str(tmp_path / "nope.yaml")]) == 2  # --out is required
    assert "--out" in capsys.readouterr().err


PROBLEMS = __import__("pathlib").Path(__file__).resolve().parents[1] / "problems"


@pytest.mark.slow
def test_shipped_infeasible_spec_reports_infeasibility(tmp_path):
    from planner.output import solve_spec_file

    result, _ = solve_spec_file(PROBLEMS / "infeasible.yaml", tmp_path, plots=False)
    assert result.status == "infeasible" and not result.success
    assert result.message.startswith("traction")
    assert max(s.traction_margin for s in result.stations) < 0


@pytest.mark.slow
def test_shipped_main_job_spec_digs_its_10_mm_trench(tmp_path):
    from planner.output import solve_spec_file

    result, paths = solve_spec_file(PROBLEMS / "k10-rear.yaml", tmp_path, plots=False)
    assert result.success, result.message
    margin_needed = 0.05 * 4.0 * 10.0  # 5 % of the K10 mini's 40 N weight
    for s in result.stations:
        assert s.net_traction >= margin_needed - result.verification.tolerance
        assert abs(s.depth - 0.010) < 0.001
        assert s.profile_error < 0.0015


@pytest.mark.slow
def test_shipped_depth_ramp_schedule_follows_the_ramp_within_its_rate_limits(tmp_path):
    import numpy as np

    from planner.output import solve_spec_file

    result, _ = solve_spec_file(PROBLEMS / "depth-ramp.yaml", tmp_path, plots=False)
    assert result.success, result.message
    depth, x = result.column("depth"), result.column("x")
    assert depth[x >= 0.8].min() > 0.011  # the deep end reaches ~12 mm
    assert depth[x <= 0.2].max() < depth[x >= 0.8].min() - 0.004  # clearly shallower at the start
    assert np.polyfit(x, depth, 1)[0] > 0.005  # deepening along the trench [m/m]
    rate = np.abs(np.diff(result.column("s_t"))) / np.diff(result.column("t"))
    assert rate.max() <= 0.1 * (1 + 1e-3)  # rate_slip_ratio_t of the spec


@pytest.mark.slow
def test_trench_model_flag_overrides_the_spec_and_is_recorded(tmp_path):
    """--trench-model paper on a spec that says reference: planned and verified on the paper reading."""
    from planner.output import read_result

    spec = tmp_path / "small.yaml"
    spec.write_text(FEASIBLE.replace("solver: {multistart: 2}", "trench_model: reference\nsolver: {multistart: 1}"))
    code = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-plots", "--trench-model", "paper"])
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert code == 0 and data["trench_model"] == "paper" == data["problem"]["trench_model"]
    assert read_result(tmp_path / "out" / "result.json").trench_model == "paper"
