"""result.json / schedule.csv writing and the PNG figures, against a Result built by hand."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from dynamics.errors import InputError
from planner.output import (SCHEDULE_COLUMNS, ResultFileError, read_result, schedule_csv, write_result)
from planner.plots import FIGURES, choose_stations, write_plots
from planner.result import Profiles, Result, SolverStats, Station, Verification
from planner.spec import load_spec_text

SPEC = """
# hand-made result for output tests
soil: lunar
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.5, stations: 6, speed: 0.025}
target: {kind: depth-ramp, depth_start: 0.006, depth_end: 0.012, width: 0.06, bottom_width: 0.01}
constraints: {max_torque: 0.8, rate_slip_angle_t_deg: 10}
"""


def hand_result(status: str = "success") -> Result:
    """A Result as the solver would return it: a ramp schedule whose achieved profile lags the target."""
    problem = load_spec_text(SPEC, "hand.yaml").to_problem()
    x, t = problem.x, problem.t
    target = problem.target.z_array()
    achieved = 0.9 * target + 0.001 * np.exp(-((np.asarray(problem.target.y) - 0.04) / 0.01) ** 2)
    n = len(x)
    stations = [
        Station(x=float(x[i]), t=float(t[i]), s_t=0.2 + 0.1 * i, beta_t_deg=30.0 + 5 * i, s_d=0.3,
                sinkage=0.01 + 0.001 * i, depth=float(-achieved[i].min()), shape="flat",
                traction_margin=0.5 - 0.15 * i, torque=0.3, profile_error=0.0005,
                rocker_moment=0.1 * i, sinkage_driving=0.008, net_traction=0.5 - 0.15 * i,
                lateral_margin=math.inf if i == 0 else 1.0)
        for i in range(n)
    ]
    pdict = problem.to_dict()
    return Result(
        name=problem.name, status=status, message="ok" if status == "success" else "traction violated by 0.25 N",
        solver=SolverStats(iterations=12, return_status="Solve_Succeeded", wall_time=0.2, objective=1.5e-3,
                           multistart_runs=2),
        verification=Verification(tolerance=1e-3, worst_violation=0.0, worst_group="",
                                  groups={"traction": 0.0, "torque": math.inf}),
        soil=problem.soil.to_dict(), wheel=problem.rover.wheel.to_dict(), rover=pdict["rover"],
        trenching_wheel=problem.trenching_wheel, stations=stations,
        profiles=Profiles(y=list(problem.target.y), target=target.tolist(), achieved=achieved.tolist()),
        problem=pdict,
    )


@pytest.fixture(scope="module")
def result() -> Result:
    return hand_result()


def test_result_json_round_trips_and_writes_infinities_as_null(tmp_path, result):
    paths = write_result(result, tmp_path / "out")
    text = paths["result.json"].read_text()
    assert "Infinity" not in text and "NaN" not in text  # strict JSON
    data = json.loads(text)
    assert data["status"] == "success" and data["success"] is True
    assert data["stations"][0]["lateral_margin"] is None
    assert data["verification"]["groups"]["torque"] is None
    for key in ("x", "t", "s_t", "beta_t_deg", "s_d", "sinkage", "depth", "shape", "traction_margin",
                "torque", "profile_error"):
        assert key in data["stations"][0]
    back = read_result(paths["result.json"])
    assert [s.s_t for s in back.stations] == [s.s_t for s in result.stations]
    assert back.profiles.achieved == result.profiles.achieved
    assert math.isnan(back.stations[0].lateral_margin)


def test_schedule_csv_has_one_row_per_station_in_station_order(tmp_path, result):
    rows = list(csv.DictReader(schedule_csv(result).splitlines()))
    assert tuple(rows[0].keys()) == SCHEDULE_COLUMNS
    assert len(rows) == len(result.stations)
    assert [float(r["x"]) for r in rows] == [s.x for s in result.stations]
    assert [float(r["beta_t_deg"]) for r in rows] == [s.beta_t_deg for s in result.stations]
    assert rows[0]["lateral_margin"] == ""  # infinite: no number


def test_write_result_leaves_no_temporary_files(tmp_path, result):
    write_result(result, tmp_path)
    write_result(result, tmp_path)  # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json", "schedule.csv"]


def test_read_result_errors_are_one_line_input_errors(tmp_path):
    with pytest.raises(ResultFileError, match="no such result file"):
        read_result(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ResultFileError, match="not a JSON result"):
        read_result(bad)
    bad.write_text('{"name": "x"}')
    with pytest.raises(ResultFileError, match="not a trenchplan result") as info:
        read_result(bad)
    assert isinstance(info.value, InputError) and "\n" not in str(info.value)


def test_choose_stations_spreads_and_keeps_the_ends():
    assert choose_stations(3) == [0, 1, 2]
    idx = choose_stations(21, 4)
    assert idx[0] == 0 and idx[-1] == 20 and len(idx) == 4
    assert np.all(np.diff(idx) > 0)


@pytest.mark.slow
@pytest.mark.parametrize("status", ["success", "infeasible"])
def test_write_plots_draws_every_figure_as_png(tmp_path, status):
    r = hand_result(status)
    paths = write_plots(r, tmp_path)
    assert sorted(paths) == sorted(FIGURES)
    for p in paths.values():
        head = p.read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 10_000  # a drawn figure, not an empty canvas
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]


def test_a_result_without_stations_draws_nothing(tmp_path):
    r = hand_result("infeasible")
    r.stations = []
    r.profiles.target, r.profiles.achieved = [], []
    assert write_plots(r, tmp_path) == {}
    paths = write_result(r, tmp_path)
    assert schedule_csv(r).strip() == ",".join(SCHEDULE_COLUMNS)
    assert read_result(paths["result.json"]).stations == []


@pytest.mark.slow
def test_result_json_is_written_last_and_a_stale_one_removed_first(tmp_path, result, monkeypatch):
    """An interrupt while the figures are drawn leaves no result.json (old or new) and no temporary file."""
    import planner.io
    import planner.plots
    from planner.interrupts import Interrupted

    write_result(result, tmp_path)  # an earlier complete run
    real = planner.plots.atomic_savefig

    def second_figure_interrupted(fig, path, **kw):
        if path.name == FIGURES[0]:
            return real(fig, path, **kw)

        def half_written(f):  # as if SIGTERM arrived while savefig was writing
            f.write(b"half a PNG")
            raise Interrupted(15)

        return planner.io.atomic_write(path, half_written, mode="wb")

    monkeypatch.setattr(planner.plots, "atomic_savefig", second_figure_interrupted)
    with pytest.raises(Interrupted):
        write_result(result, tmp_path, plots=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["schedule.csv", FIGURES[0]]
    monkeypatch.setattr(planner.plots, "atomic_savefig", real)
    paths = write_result(result, tmp_path, plots=True)
    assert list(paths)[0] == "result.json" and set(FIGURES) <= set(paths)
    newest = max(tmp_path.iterdir(), key=lambda p: p.stat().st_mtime_ns)
    assert newest.name == "result.json"
