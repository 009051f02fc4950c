"""Batch solving (planner.batch, planner.batch.sweep): sweeps expand as specs read, the local pool and a real Dask
LocalCluster give the same results, a bad spec or a timeout fails alone, an interrupted batch goes on where it stopped."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from planner.batch import RECORD, BatchError, Lanes, Job, run_batch
from planner.output import read_result
from planner.spec import SpecError, parse_spec
from planner.batch.sweep import expand_sweep, parse_path, set_path

ROOT = Path(__file__).resolve().parents[1]

#: A small problem (3 stations) that solves in a fraction of a second.
BASE = """\
name: small
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.2, stations: 3, speed: 0.03}
target: {kind: depth-width, depth: 0.010, width: 0.05, bottom_width: 0.015}
constraints:
  traction_margin_fraction: 0.05
"""

SWEEP = """\
sweep:
  name: tiny
  base: base.yaml
  grid:
    soil.friction_angle_deg: [32, 38]
    target.depth: [0.008, 0.011]
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _rows(out: Path) -> dict[str, dict]:
    with open(out / "summary.csv") as f:
        return {r["name"]: r for r in csv.DictReader(f)}


# ---------------------------------------------------------------- sweep expansion

def test_sweep_expands_the_grid_at_spec_paths(tmp_path):
    import yaml

    _write(tmp_path, "base.yaml", BASE)
    data = yaml.safe_load(SWEEP)
    data["sweep"]["set"] = {"constraints.slip_ratio_t": [-1.0, 0.95], "constraints.slip_ratio_t[1]": 0.9,
                           "rover.wheel.width": 0.06}
    sweep = expand_sweep(data, str(tmp_path / "tiny.yaml"))
    assert [p.name for p in sweep.points] == ["tiny-000", "tiny-001", "tiny-002", "tiny-003"]
    assert [p.values for p in sweep.points][1] == {"soil.friction_angle_deg": 32, "target.depth": 0.011}
    problems = [parse_spec(p.data, p.name).to_problem() for p in sweep.points]
    # the preset name became a preset with an override; the last grid key varies fastest
    assert [round(math.degrees(p.soil.friction_angle), 6) for p in problems] == [32, 32, 38, 38]
    assert problems[0].soil.cohesion == problems[3].soil.cohesion  # the rest of the toyoura preset is kept
    depths = [-min(min(z) for z in p.target.z) for p in problems]
    assert depths[0] == pytest.approx(0.008) and depths[1] == pytest.approx(0.011)
    assert all(p.constraints.slip_ratio_t.hi == 0.9 and p.rover.wheel.width == 0.06 for p in problems)
    assert problems[0].name == "tiny-000"


def test_sweep_paths_and_errors():
    assert parse_path("constraints.slip_ratio_t[1]") == ["constraints", "slip_ratio_t", 1]
    d = {"soil": "lunar", "constraints": {"slip_ratio_t": [-1.0, 0.95]}}
    set_path(d, "soil.cohesion", 300.0)
    set_path(d, "constraints.slip_ratio_t[0]", -0.5)
    assert d == {"soil": {"preset": "lunar", "cohesion": 300.0}, "constraints": {"slip_ratio_t": [-0.5, 0.95]}}
    with pytest.raises(ValueError):
        parse_path("soil..cohesion")
    with pytest.raises(ValueError, match="no list at 'constraints.slip_ratio_d'"):
        set_path(d, "constraints.slip_ratio_d[1]", 0.5)
    for bad, where in [({"sweep": {"base": {}, "grid": {}}}, "sweep.grid"),
                       ({"sweep": {"base": {}, "grid": {"a": 1}}}, "sweep.grid.a"),
                       ({"sweep": {"base": {}, "grid": {"a": [1]}, "extra": 1}}, "sweep.extra"),
                       ({"sweep": {"base": 3, "grid": {"a": [1]}}}, "sweep.base")]:
        with pytest.raises(SpecError) as info:
            expand_sweep(bad, "s.yaml")
        assert info.value.path == where and "\n" not in str(info.value)


def test_lanes_keep_a_structure_on_one_worker():
    jobs = [Job(f"{g}{i}", "", "", group=g) for g in "abc" for i in range(3)] + [Job("bad", "", "")]
    lanes = Lanes(jobs, 2)
    firsts = [lanes.next(0).name, lanes.next(1).name]
    assert firsts == ["a0", "b0"]
    assert [lanes.next(0).name for _ in range(2)] == ["a1", "a2"]  # lane 0 keeps to its structure
    names = set(firsts) | {"a1", "a2"}
    while len(lanes):
        names.add(lanes.next(0).name)  # lane 0 runs dry and takes over lane 1's work
    assert names == {j.name for j in jobs}


# ---------------------------------------------------------------- running batches

def _records(out: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in out.glob(f"*/{RECORD}")}


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_pool_results(tmp_path):
    pytest.importorskip("distributed")
    _write(tmp_path, "base.yaml", BASE)
    sweep = _write(tmp_path, "tiny.yaml", SWEEP)
    local = run_batch([sweep], tmp_path / "local", workers=1, progress=False)
    dask = run_batch([sweep], tmp_path / "dask", workers=2, dask_local=True, progress=False)
    assert [r["name"] for r in local.records] == [r["name"] for r in dask.records] == [f"tiny-{i:03d}" for i in range(4)]
    for a, b in zip(local.records, dask.records):
        assert a["status"] == b["status"] == "success"
        assert b["objective"] == pytest.approx(a["objective"], rel=1e-6)
        ra, rb = read_result(tmp_path / "local" / a["name"] / "result.json"), read_result(
            tmp_path / "dask" / b["name"] / "result.json")
        assert rb.column("s_t") == pytest.approx(ra.column("s_t"), abs=1e-6)
        assert rb.column("depth") == pytest.approx(ra.column("depth"), abs=1e-9)
    # one worker, two soils: the solver is built once per structure and reused for the other depth
    assert sum(r["solver_built"] for r in local.records) == 2
    # summary row = the result file: the depth error is the worst station's |achieved - target| depth
    rows = _rows(tmp_path / "local")
    for name, row in rows.items():
        res = read_result(tmp_path / "local" / name / "result.json")
        err = max(abs(s.depth + min(z)) for s, z in zip(res.stations, res.profiles.target))
        assert float(row["depth_error_mm"]) == pytest.approx(err * 1e3, rel=1e-4)
        assert float(row["min_traction_margin_N"]) == pytest.approx(min(res.column("traction_margin")), rel=1e-4)
        assert float(row["min_traction_margin_N"]) >= -1e-3  # verified: the margin holds
    assert row.keys() >= {"soil.friction_angle_deg", "target.depth", "iterations", "wall_time_s"}
    assert (tmp_path / "local" / "summary_depth.png").stat().st_size > 0
    assert (tmp_path / "local" / "summary_times.png").stat().st_size > 0


@pytest.mark.slow
def test_bad_spec_inside_a_batch_is_reported_and_the_rest_solve(tmp_path):
    specs = tmp_path / "specs"
    specs.mkdir()
    _write(specs, "base.yaml", BASE)
    _write(specs, "range.yaml", BASE.replace("speed: 0.03", "speed: 30"))
    _write(specs, "broken.yaml", "name: [unclosed\n")
    _write(specs, "sweep.yaml", SWEEP.replace("[32, 38]", "[32, 95]").replace("[0.008, 0.011]", "[0.008]"))
    out = tmp_path / "out"
    report = run_batch([specs], out, workers=2, progress=False, summary_plots=False)
    by = {r["name"]: r for r in report.records}
    assert set(by) == {"base", "broken", "range", "tiny-000", "tiny-001"}
    assert by["base"]["status"] == by["tiny-000"]["status"] == "success"
    assert by["range"]["status"] == by["broken"]["status"] == by["tiny-001"]["status"] == "error"
    assert "trench.speed = 30: allowed [1e-06, 10] m/s" in by["range"]["message"]
    assert "invalid YAML" in by["broken"]["message"]
    assert "soil.friction_angle_deg = 95" in by["tiny-001"]["message"]
    assert all("\n" not in r["message"] for r in report.records)
    assert not (out / "range" / "result.json").exists()
    assert _rows(out)["range"]["status"] == "error"
    assert not report.all_success


@pytest.mark.slow
def test_timeout_is_recorded_and_a_rerun_tries_again(tmp_path):
    spec = _write(tmp_path, "base.yaml", BASE)
    out = tmp_path / "out"
    # no problem builds and solves in 0.05 s: it is stopped and recorded
    first = run_batch([spec], out, workers=1, timeout=0.05, progress=False, summary_plots=False)
    assert first.records[0]["status"] == "timeout" and "timeout of 0.05 s" in first.records[0]["message"]
    assert not (out / "base" / "result.json").exists()
    again = run_batch([spec], out, workers=1, progress=False, summary_plots=False)
    assert again.skipped == 0 and again.records[0]["status"] == "success"


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.slow
def test_a_rerun_without_an_answer_sets_the_earlier_answer_aside(tmp_path):
    """A problem solved again whose new attempt ends in error or timeout: its folder shows that record alone, the
    earlier answer (of another spec text) is in previous/, and an attempt without an answer never displaces it."""
    spec = _write(tmp_path, "base.yaml", BASE)
    out, folder = tmp_path / "out", tmp_path / "out" / "base"
    assert run_batch([spec], out, workers=1, progress=False, summary_plots=False).records[0]["status"] == "success"
    answer = {n: (folder / n).read_bytes() for n in ("result.json", "schedule.csv", RECORD)}
    spec.write_text(BASE.replace("speed: 0.03", "speed: 30"))  # the spec changed and no longer validates
    assert run_batch([spec], out, workers=1, progress=False, summary_plots=False).records[0]["status"] == "error"
    assert _listing(folder) == [RECORD, "previous"]  # no result of the earlier spec beside the error record
    assert {n: (folder / "previous" / n).read_bytes() for n in answer} == answer
    spec.write_text(BASE)
    again = run_batch([spec], out, workers=1, timeout=0.05, progress=False, summary_plots=False)
    assert again.records[0]["status"] == "timeout"
    assert _listing(folder) == [RECORD, "previous"] and json.loads((folder / RECORD).read_text())["status"] == "timeout"
    assert {n: (folder / "previous" / n).read_bytes() for n in answer} == answer  # the error did not displace it


@pytest.mark.slow
def test_interrupted_batch_reruns_without_redoing_finished_work(tmp_path):
    _write(tmp_path, "base.yaml", BASE)
    sweep = _write(tmp_path, "tiny.yaml", SWEEP.replace("[0.008, 0.011]", "[0.007, 0.009, 0.011]"))
    out = tmp_path / "out"
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); from planner.cli import main; "
            f"sys.exit(main(['batch', {str(sweep)!r}, '--out', {str(out)!r}, '--workers', '1']))")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    deadline = time.monotonic() + 120
    while not list(out.glob(f"*/{RECORD}")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-2000:]
    finished = _records(out)
    assert 1 <= len(finished) < 6
    assert not list(out.rglob(".*.tmp"))  # nothing half-written
    # every record is of a problem that finished: an interrupt is never recorded as the problem's error
    assert all(r["status"] not in ("error", "timeout") for r in finished.values()), finished
    stamps = {n: (out / n / "result.json").stat().st_mtime_ns for n in finished}
    report = run_batch([sweep], out, workers=1, progress=False, summary_plots=False)
    assert report.skipped == len(finished)
    assert [r["status"] for r in report.records] == ["success"] * 6
    assert {n: (out / n / "result.json").stat().st_mtime_ns for n in finished} == stamps  # not redone
    assert len(_rows(out)) == 6


def test_dask_needs_dask_installed(tmp_path, monkeypatch):
    import planner.batch.runner as runner

    monkeypatch.setattr(runner, "dask_available", lambda: False)  # where run_batch looks it up
    spec = _write(tmp_path, "base.yaml", BASE)
    with pytest.raises(BatchError, match=r"need dask\[distributed\]") as info:
        run_batch([spec], tmp_path / "out", dask_local=True)
    assert "\n" not in str(info.value)
    with pytest.raises(BatchError, match="no such spec file or folder"):
        run_batch([tmp_path / "missing.yaml"], tmp_path / "out")


def test_shipped_sweeps_expand_to_valid_specs():
    from planner.spec.reading import read_yaml_file

    sweeps = sorted((ROOT / "problems" / "sweeps").glob("*.yaml"))
    assert sweeps
    for path in sweeps:
        sweep = expand_sweep(read_yaml_file(path), str(path))
        n = math.prod(len(v) for v in sweep.axes.values())
        assert len(sweep.points) == n > 1
        problems = [parse_spec(p.data, p.name).to_problem() for p in sweep.points]
        assert len({p.name for p in problems}) == n


@pytest.mark.slow
def test_cli_batch_exit_codes(tmp_path, capsys, monkeypatch):
    from planner.cli import main

    spec = _write(tmp_path, "base.yaml", BASE)
    bad = _write(tmp_path, "range.yaml", BASE.replace("speed: 0.03", "speed: 30"))
    assert main(["batch", str(spec), "--out", str(tmp_path / "ok"), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("1 problem(s): 1 success") and "summary.csv" in out
    # a rerun skips it
    assert main(["batch", str(spec), "--out", str(tmp_path / "ok")]) == 0
    assert "1 already solved, skipped" in capsys.readouterr().out
    # a bad spec inside the batch: reported, exit status 1
    assert main(["batch", str(bad), str(spec), "--out", str(tmp_path / "ok")]) == 1
    assert "range: error -- " in capsys.readouterr().out
    # bad command lines: one line, exit status 2
    for argv, msg in [(["batch", str(tmp_path / "nope.yaml"), "--out", "x"], "no such spec file or folder"),
                      (["batch", str(spec), "--out", "x", "--workers", "0"], "--workers = 0"),
                      (["batch", str(spec), "--out", "x", "--timeout", "-1"], "--timeout = -1"),
                      (["batch", str(spec), "--out", "x", "--dask-local", "--scheduler", "tcp://127.0.0.1:1"],
                       "not allowed with argument")]:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
    import planner.batch.runner as runner

    monkeypatch.setattr(runner, "dask_available", lambda: False)  # where run_batch looks it up
    assert main(["batch", str(spec), "--out", str(tmp_path / "d"), "--dask-local"]) == 2
    err = capsys.readouterr().err
    assert "need dask[distributed]" in err and err.count("\n") == 1


#: A 0.5 m cable burial on a coarse grid (as tests/test_tasks.py): planned in seconds, out of reach in one pass.
TASK = """\
task: cable_burial
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
site: {x_range: [-1.0, 1.7], y_range: [-0.6, 0.8], spacing: 0.02}
start: {x: -0.7, y: 0.4, heading_deg: 0}
passes: {station_spacing: 0.1}
cable: {route: [[0.0, 0.0], [0.5, 0.0]], diameter: 0.01, cover: 0.015}
limits: {dig_passes: 1, backfill_passes: 1}
routes: {runs: 1, time_limit: 2.0}
"""


@pytest.mark.slow
def test_a_task_beside_single_pass_specs_and_its_rerun(tmp_path):
    task = _write(tmp_path, "cable.yaml", TASK)
    spec = _write(tmp_path, "base.yaml", BASE)
    out = tmp_path / "out"
    report = run_batch([task, spec], out, workers=2, progress=False, summary_plots=False)
    by = {r["name"]: r for r in report.records}
    written = json.loads((out / "cable" / "result.json").read_text())
    assert written["task"] == "cable_burial"  # planner.tasks carried it out, not the single-pass solver
    assert by["cable"]["status"] == written["status"] and by["cable"]["message"] == written["message"]
    assert (out / "cable" / "terrain.npz").is_file()
    assert by["base"]["status"] == "success"
    again = run_batch([task, spec], out, workers=1, progress=False, summary_plots=False)
    assert again.skipped == 2  # a task's answer (here: out of reach in one pass) is not redone


def _leftovers(out: Path) -> list[str]:
    """Hidden entries (staging folders, attempt tokens, temporary files) anywhere under ``out``."""
    return sorted(str(p.relative_to(out)) for p in out.rglob(".*"))


def _wait_for_the_late_solve(worker, limit: float = 120.0) -> None:
    """Until the in-process Dask ``worker`` holds no task: a cancelled solve runs on to its end."""
    deadline = time.monotonic() + limit
    while worker.state.tasks and time.monotonic() < deadline:
        time.sleep(0.05)


@pytest.mark.slow
def test_a_late_finisher_on_a_shared_cluster_leaves_its_folder_as_recorded(tmp_path):
    """A shared cluster's worker is not ended on a timeout: the solve finishes later and must not write into the
    folder the client recorded as timed out, beside which the earlier answer must not stay either (it is set aside
    in previous/); a rerun redoes the problem. The cluster is in this process and is
    passed by its address, so the batch treats it as someone else's (owned=False: no worker is ended)."""
    pytest.importorskip("distributed")
    import logging

    from distributed import LocalCluster

    # an earlier answer of another spec text (from the local pool: the cluster's worker stays fresh, not warmed)
    spec = _write(tmp_path, "base.yaml", BASE.replace("stations: 3", "stations: 4"))
    out = tmp_path / "out"
    assert run_batch([spec], out, workers=1, progress=False, summary_plots=False).records[0]["status"] == "success"
    answer = (out / "base" / "result.json").read_bytes()
    spec.write_text(BASE)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        worker = next(iter(cluster.workers.values()))
        # recorded at the first poll (0.2 s): building and solving the problem takes ~0.7 s, dispatching it ms
        first = run_batch([spec], out, scheduler=cluster.scheduler_address, timeout=0.1, progress=False,
                          summary_plots=False)
        assert first.records[0]["status"] == "timeout"
        _wait_for_the_late_solve(worker)
        assert worker.state.executed_count == 1 and not worker.state.tasks  # it ran, late, and has ended
        record = json.loads((out / "base" / RECORD).read_text())
        assert record["status"] == _rows(out)["base"]["status"] == "timeout"  # the folder says what the run said
        assert _listing(out / "base") == [RECORD, "previous"]  # neither the late result nor the earlier answer
        assert (out / "base" / "previous" / "result.json").read_bytes() == answer  # set aside, not lost
        assert _leftovers(out) == []
        bad = _write(tmp_path, "range.yaml", BASE.replace("speed: 0.03", "speed: 30"))  # an error, staged too
        again = run_batch([spec, bad], out, scheduler=cluster.scheduler_address, progress=False, summary_plots=False)
    assert again.skipped == 0 and [r["status"] for r in again.records] == ["success", "error"]
    assert json.loads((out / "range" / RECORD).read_text())["status"] == "error"
    assert not (out / "range" / "result.json").exists()
    assert again.records[0]["solver_built"] is False  # the late solve had built it in that worker: it did run
    assert json.loads((out / "base" / RECORD).read_text())["status"] == "success"
    assert read_result(out / "base" / "result.json").status == "success"
    assert (out / "base" / "schedule.csv").is_file() and _leftovers(out) == []
    assert (out / "base" / "previous" / "result.json").read_bytes() == answer  # a timeout did not displace it


@pytest.mark.slow
def test_an_interrupted_run_on_a_shared_cluster_leaves_no_late_result(tmp_path):
    """Stopped while a problem is in flight on a shared cluster (its worker goes on), the run withdraws the problem's
    attempt: the late finisher discards its files, as an interrupted local worker writes none."""
    pytest.importorskip("distributed")
    import logging

    from distributed import Client, LocalCluster

    from planner.batch import collect, run_dask

    class Stop(Exception):
        pass

    def stop(rec):
        raise Stop(rec["name"])

    bad = _write(tmp_path, "range.yaml", BASE.replace("speed: 0.03", "speed: 30"))  # fails in milliseconds
    spec = _write(tmp_path, "base.yaml", BASE)  # builds and solves in ~0.7 s
    out = tmp_path / "out"
    jobs = collect([bad, spec], out)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        worker = next(iter(cluster.workers.values()))
        with Client(cluster.scheduler_address) as client, pytest.raises(Stop, match="range"):
            run_dask(jobs, stop, client, owned=False, timeout=None, plots=False, warm_start=False)
        _wait_for_the_late_solve(worker)
        assert worker.state.executed_count == 2 and not worker.state.tasks  # both ran and have ended
    assert json.loads((out / "range" / RECORD).read_text())["status"] == "error"  # the one that finished
    assert not (out / "base").exists() or sorted(p.name for p in (out / "base").iterdir()) == []
    assert _leftovers(out) == []


@pytest.mark.slow
def test_a_run_clears_the_attempts_an_earlier_killed_run_left(tmp_path):
    """A shared-cluster worker killed by SIGKILL leaves its staging folder, a killed client its attempt token: the next
    run over DIR removes them for its problems (the token first: a worker of that run still solving then discards its
    files) before it makes attempts of its own; other problems' staging folders are left alone."""
    spec = _write(tmp_path, "base.yaml", BASE)
    out = tmp_path / "out"
    stale = out / ".base.0123abcd.k2j4_x9a.part"  # DIR/.<name>.<run id>.XXXX.part/
    stale.mkdir(parents=True)
    (stale / "schedule.csv").write_text("half of an earlier attempt\n")
    token = out / "base" / ".attempt-0123abcd"
    token.parent.mkdir()
    token.touch()
    others = [out / ".other.0123abcd.zzzzzzzz.part", out / ".base.x.0123abcd.zzzzzzzz.part"]  # problems 'other', 'base.x'
    for p in others:
        p.mkdir()
    report = run_batch([spec], out, workers=1, progress=False, summary_plots=False)
    assert report.records[0]["status"] == "success"
    assert not stale.exists() and not token.exists()
    assert all(p.is_dir() for p in others)
    assert _leftovers(out) == sorted(p.name for p in others)


class _EndedPool:
    """A stand-in for the local pool's pebble.ProcessPool, for the order in which a worker's end races its answer:
    the worker runs the problem (here, in this process) and is then reported timed out, as pebble does when its
    timeout check runs before the answer arrives; ``kill_before_record`` ends it between its files and its record."""

    kill_before_record = False

    def __init__(self, **_):
        pass

    def schedule(self, fn, args=(), timeout=None):
        import concurrent.futures

        job = args[1]
        fn(*args)  # planner.batch.local.in_pool_worker(solve_job, job, ...): files, then the record, written
        if self.kill_before_record:
            (Path(job.out) / RECORD).unlink()
        fut = concurrent.futures.Future()
        fut.set_exception(concurrent.futures.TimeoutError())
        return fut

    def close(self):
        pass

    stop = join = close


@pytest.mark.parametrize("kill_before_record", [False, True])
def test_a_local_worker_ended_on_its_timeout_as_it_finishes(tmp_path, monkeypatch, kill_before_record):
    """One writer wins: a worker that wrote its record (its commit, after its files) before the pool ended it keeps
    it, as a shared-cluster worker that took its token first; ended before its record, the problem is recorded as
    timed out and the files it wrote are discarded, as a late result on a shared cluster is."""
    import planner.batch.local as local

    monkeypatch.setattr(_EndedPool, "kill_before_record", kill_before_record)
    monkeypatch.setattr(local, "ProcessPool", _EndedPool)  # where run_local looks it up
    spec = _write(tmp_path, "base.yaml", BASE)
    out = tmp_path / "out"
    report = run_batch([spec], out, workers=1, timeout=60.0, progress=False, summary_plots=False)
    record = json.loads((out / "base" / RECORD).read_text())
    assert report.records[0]["status"] == record["status"] == _rows(out)["base"]["status"]  # the folder = the report
    if kill_before_record:
        assert record["status"] == "timeout" and _listing(out / "base") == [RECORD]
    else:
        assert record["status"] == "success" == read_result(out / "base" / "result.json").status
        assert _listing(out / "base") == [RECORD, "result.json", "schedule.csv"]


@pytest.mark.slow
def test_a_worker_of_the_run_s_own_cluster_finishing_as_its_timeout_is_recorded(tmp_path, monkeypatch):
    """On the run's own cluster the client records a timeout, then ends the worker: a worker that finishes in
    between must not write its record over the client's (the folder would say 'success', the run 'timeout'). The
    worker is not ended here (an in-process cluster: the end comes 'later'), so its solve runs on to its end."""
    pytest.importorskip("distributed")
    import logging

    from distributed import Client, LocalCluster

    import planner.batch as batch

    async def not_yet():
        pass

    monkeypatch.setattr(batch.dask_cluster, "_exit_worker", not_yet)  # where run_dask looks it up
    # a soil no other test builds: this process's caches (planner.schedule.nlp.build_nlp) do not shorten the build
    spec = _write(tmp_path, "base.yaml", BASE.replace("soil: toyoura", "soil: {preset: toyoura, friction_angle_deg: 33.7}"))
    out = tmp_path / "out"
    jobs, records = batch.collect([spec], out), []
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        worker = next(iter(cluster.workers.values()))
        with Client(cluster.scheduler_address) as client:
            # recorded at the first poll (0.2 s): building and solving the problem takes ~0.7 s
            batch.run_dask(jobs, records.append, client, owned=True, timeout=0.1, plots=False, warm_start=False)
        _wait_for_the_late_solve(worker)
        assert worker.state.executed_count == 1 and not worker.state.tasks
    assert [r["status"] for r in records] == ["timeout"]
    assert json.loads((out / "base" / RECORD).read_text())["status"] == "timeout"
    assert _listing(out / "base") == [RECORD] and _leftovers(out) == []


@pytest.mark.parametrize("scheduler, msg", [("localhost", "not a scheduler address tcp://HOST:PORT"),
                                            ("tcp://127.0.0.1:9", "cannot connect")])
def test_a_bad_or_unreachable_scheduler_is_refused_before_anything_is_written(tmp_path, scheduler, msg):
    # a sweep writes each point's spec.yaml into DIR/<name>/: none may be written for a run that cannot start
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:  # a port with nothing listening: connection refused at once
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    scheduler = scheduler.replace(":9", f":{port}")
    _write(tmp_path, "base.yaml", BASE)
    sweep = _write(tmp_path, "tiny.yaml", SWEEP)
    out = tmp_path / "out"
    with pytest.raises(BatchError, match=msg) as err:
        run_batch([sweep], out, scheduler=scheduler, progress=False)
    assert "\n" not in str(err.value) and scheduler in str(err.value)
    assert not out.exists()


@pytest.mark.slow
def test_a_second_run_over_the_same_folder_is_refused_and_a_dead_run_s_lock_taken_over(tmp_path):
    # two runs over one DIR would withdraw each other's attempts and write the same records
    import socket

    from planner.batch.folders import LOCK_FILE

    _write(tmp_path, "base.yaml", BASE)
    sweep = _write(tmp_path, "tiny.yaml", SWEEP)
    out = tmp_path / "out"
    out.mkdir()
    lock = out / LOCK_FILE
    lock.write_text(f"{socket.gethostname()} {os.getpid()}\n")  # a live run: this process
    with pytest.raises(BatchError, match="another batch run .* is using it") as err:
        run_batch([sweep], out, workers=1, progress=False, summary_plots=False)
    assert "\n" not in str(err.value) and lock.read_text().split()[1] == str(os.getpid())
    assert not (out / "summary.csv").exists()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock.write_text(f"{socket.gethostname()} {dead.pid}\n")  # a run that is gone
    report = run_batch([sweep], out, workers=1, progress=False, summary_plots=False)
    assert [r["status"] for r in report.records] == ["success"] * 4
    assert not lock.exists()  # released at the end
