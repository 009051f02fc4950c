"""The issue-11 contract on the newer surfaces (batch, sweeps, calibrate, soil files): one line, exit 2,
never a traceback; no temporary file left when a batch worker is ended; nothing unbounded.

Each case failed before its fix (found by trying them as a hostile user would). No solves here: every
case is refused before any work, or the worker runs a plain file write.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import time
from pathlib import Path

import pytest

from planner.batch import BatchError, run_batch
from planner.batch.local import in_pool_worker
from planner.calibration import CalibrationInputError, load_trials
from planner.cli import main
from planner.io import atomic_write
from planner.spec.soil import SoilFileError, load_soil_file
from planner.spec import SpecError
from planner.batch.sweep import MAX_SWEEP_POINTS, expand_sweep

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.yaml"


def one_line_exit_2(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ---------------------------------------------------------------- batch

@pytest.mark.parametrize("workers", [10**6, 100_000])
def test_batch_workers_beyond_the_limit_are_refused_before_any_work(tmp_path, capsys, workers):
    # before: a million worker pools were set up (6 GB, no answer after 5 minutes) for one problem
    err = one_line_exit_2(capsys, ["batch", str(TINY), "--out", str(tmp_path / "o"), "--workers", str(workers)])
    assert "--workers" in err and "256" in err
    assert not (tmp_path / "o").exists()


def test_batch_never_starts_more_workers_than_problems(tmp_path, monkeypatch):
    import planner.batch.runner as runner

    seen = {}
    monkeypatch.setattr(runner, "run_local", lambda jobs, done, *, workers, **kw: seen.setdefault("workers", workers))
    run_batch([TINY], tmp_path / "o", workers=64, summary_plots=False)
    assert seen["workers"] == 1


def test_a_sweep_over_the_point_limit_fails_alone_before_its_points_are_made(tmp_path):
    side = 1000  # 10^9 points: before, expand_sweep listed them all (memory) and the batch wrote a spec for each
    data = {"sweep": {"base": str(TINY), "grid": {"target.depth": [0.01] * side, "trench.speed": [0.03] * side,
                                                   "soil.friction_angle_deg": [30] * side}}}
    t0 = time.monotonic()
    with pytest.raises(SpecError, match=rf"sweep.grid: 1e\+09 points: allowed at most {MAX_SWEEP_POINTS}"):
        expand_sweep(data, str(tmp_path / "huge.yaml"))
    assert time.monotonic() - t0 < 5
    ok = {"sweep": {"base": str(TINY), "grid": {"target.depth": [0.01] * MAX_SWEEP_POINTS}}}
    assert len(expand_sweep(ok, "ok.yaml").points) == MAX_SWEEP_POINTS


def _write_slowly(path: str) -> None:
    """A file write that is still going when the pool ends the worker."""
    def write(f):
        f.write("partial")
        f.flush()
        time.sleep(60)

    atomic_write(path, write)


@pytest.mark.slow
def test_a_batch_worker_ended_by_its_timeout_leaves_no_temporary_file(tmp_path):
    # before: the pool's SIGTERM killed the worker at once, leaving .NAME.XXXX.tmp in the problem's folder
    # (seen after SIGINT of a batch: the pool stops its workers the same way)
    from pebble import ProcessPool

    target = tmp_path / "result.json"
    with ProcessPool(max_workers=1, context=multiprocessing.get_context("spawn")) as pool:
        fut = pool.schedule(in_pool_worker, args=(_write_slowly, str(target)), timeout=8)
        t0 = time.monotonic()
        while not list(tmp_path.glob(".*.tmp")) and time.monotonic() - t0 < 60:
            time.sleep(0.05)  # the worker is writing
        assert list(tmp_path.glob(".*.tmp"))
        with pytest.raises(concurrent.futures.TimeoutError):
            fut.result(timeout=60)
    t0 = time.monotonic()
    while list(tmp_path.glob(".*.tmp")) and time.monotonic() - t0 < 10:
        time.sleep(0.05)  # the ended worker's clean-up
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---------------------------------------------------------------- calibrate

def test_calibrate_trials_that_are_not_text_are_one_line(tmp_path):
    bad = tmp_path / "t.csv"
    bad.write_bytes(b"\xff\xfe\x00garbage")  # before: UnicodeDecodeError traceback
    with pytest.raises(CalibrationInputError, match="not UTF-8 text"):
        load_trials(str(bad))


@pytest.mark.parametrize("flag", ["--sigma-force", "--sigma-sinkage-mm"])
def test_calibrate_infinite_weights_are_refused(tmp_path, capsys, flag):
    # before: inf was taken (the range printed (0, inf)) and the fit ran with that residual weighted 0
    err = one_line_exit_2(capsys, ["calibrate", str(ROOT / "data" / "wheel_testbed_trials.csv"), "--wheel",
                                   "k10-testbed", "--soil", "testbed-sand", "--fit", "cohesion",
                                   "--out", str(tmp_path / "fit.yaml"), flag, "inf"])
    assert flag in err and "(0, inf)" in err


# ---------------------------------------------------------------- soil files

def test_soil_file_numbers_read_as_in_specs(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("preset: icra2019\nk_phi: 1e6\n")  # before: "k_phi: Input should be a valid number" (YAML 1.1)
    assert load_soil_file(f).k_phi == 1e6


@pytest.mark.parametrize("text, match", [
    pytest.param("a: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply",  # before: RecursionError traceback
                 marks=pytest.mark.slow),
    ("cohesion: 1\ncohesion: 2\n", "duplicate key"),  # before: the last one silently won
])
def test_soil_file_yaml_errors_are_one_line(tmp_path, capsys, text, match):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(SoilFileError, match=match):
        load_soil_file(f)
    err = one_line_exit_2(capsys, ["wheel", "--soil", str(f), "--load", "10", "--slip", "0.2"])
    assert "soil file" in err


def test_batch_error_is_an_input_error():
    from dynamics.errors import InputError

    assert issubclass(BatchError, InputError)


@pytest.mark.parametrize("argv", [
    ["wheel", "--soil", "a\nb", "--load", "1", "--slip", "0.1"],
    ["batch", "x\ny", "--out", "o"],
    ["calibrate", "t.csv", "\x1e", "--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "cohesion",
     "--out", "f.yaml"],
])
def test_an_error_quoting_a_line_break_the_user_typed_is_still_one_line(capsys, tmp_path, monkeypatch, argv):
    # before: "error: soil = 'a" and "b' is unknown..." on two lines (\x1e too, for str.splitlines)
    monkeypatch.chdir(tmp_path)
    err = one_line_exit_2(capsys, argv)
    assert "\\n" in err or "\\x1e" in err


# ---------------------------------------------------------------- task specs

def test_a_task_site_too_large_for_its_height_map_is_refused_at_validation(tmp_path, capsys):
    # before: a 2 km site at 2 mm asked numpy for 7.3 TiB after validation (MemoryError traceback)
    import yaml

    from planner.tasks import load_task
    from planner.tasks.spec import MAX_SITE_NODES

    data = yaml.safe_load((ROOT / "problems" / "cable-burial.yaml").read_text())
    data["site"].update(x_range=[-1000, 1000], y_range=[-1000, 1000], spacing=0.002)
    spec = tmp_path / "huge.yaml"
    spec.write_text(yaml.safe_dump(data))
    err = one_line_exit_2(capsys, ["solve", str(spec), "--out", str(tmp_path / "out")])
    assert "site:" in err and f"allowed at most {MAX_SITE_NODES:.3g}" in err
    assert not (tmp_path / "out").exists()
    data["site"].update(x_range=[-9.9, 9.9], y_range=[-9.9, 9.9], spacing=0.01)  # 20 m square at 1 cm: allowed
    spec.write_text(yaml.safe_dump(data))
    assert load_task(spec).spacing == 0.01


@pytest.mark.parametrize("spec, where, points, match", [
    # before: a bowtie footprint was planned and reported `success` (two triangles of ramp, even-odd rule)
    ("ramp.yaml", "ramp.footprint", [[0.3, 0.035], [0.8, 0.085], [0.8, 0.035], [0.3, 0.085]], "edges 0 and 2 cross"),
    ("cable-burial.yaml", "site.polygons", [[[-0.55, 0.5], [-0.35, 0.8], [-0.35, 0.5], [-0.55, 0.8]]],
     "edges 0 and 2 cross"),
    ("ramp.yaml", "ramp.footprint", [[0.3, 0.035], [0.5, 0.035], [0.8, 0.035]], "enclose no area"),
    ("cable-burial.yaml", "site.polygons", [[[0, 0.5], [0.1, 0.5], [0.2, 0.5]]], "enclose no area"),
])
def test_task_polygons_must_be_simple_with_area(tmp_path, spec, where, points, match):
    import yaml

    from planner.tasks import load_task

    data = yaml.safe_load((ROOT / "problems" / spec).read_text())
    section, key = where.split(".")
    data[section][key] = points
    f = tmp_path / spec
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(SpecError, match=match) as info:
        load_task(f)
    assert where in str(info.value) and "\n" not in str(info.value)
    square = [[0.3, 0.035], [0.8, 0.035], [0.8, 0.085], [0.3, 0.085]]  # the shipped footprint, any winding
    data = yaml.safe_load((ROOT / "problems" / "ramp.yaml").read_text())
    data["ramp"]["footprint"] = square[::-1]
    f.write_text(yaml.safe_dump(data))
    assert len(load_task(f).ramp.footprint) == 4


def test_calibrate_checks_every_output_place_before_the_fit(tmp_path, capsys):
    # before: a folder named like the report failed after the whole fit (IsADirectoryError traceback),
    # the fitted soil file already written without its report
    (tmp_path / "fit_report.md").mkdir()
    err = one_line_exit_2(capsys, ["calibrate", str(ROOT / "data" / "wheel_testbed_trials.csv"), "--wheel",
                                   "k10-testbed", "--soil", "testbed-sand", "--fit", "cohesion",
                                   "--out", str(tmp_path / "fit.yaml")])
    assert "report" in err and "not a regular file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit_report.md"]


def test_solve_on_a_sweep_file_points_to_batch(tmp_path, capsys):
    err = one_line_exit_2(capsys, ["solve", str(ROOT / "problems" / "sweeps" / "toyoura-depths.yaml"),
                                   "--out", str(tmp_path / "out")])
    assert "sweep" in err and "trenchplan batch" in err and "required key" not in err


def test_plot_on_a_task_result_without_its_terrain_file_names_it_and_writes_nothing(tmp_path, capsys):
    import json

    (tmp_path / "result.json").write_text(json.dumps(
        {"name": "cable", "task": "cable_burial", "status": "success", "message": "", "passes": []}))
    assert main(["plot", str(tmp_path / "result.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert "task result needs its terrain.npz" in err and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]
    import numpy as np

    np.savez(tmp_path / "terrain.npz", x=np.zeros(3), y=np.zeros(2), z=np.zeros((2, 2)), z0=np.zeros((2, 2)))
    assert main(["plot", str(tmp_path / "result.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert "not a complete task result" in err and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json", "terrain.npz"]
