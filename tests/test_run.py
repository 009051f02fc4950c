"""planner.run: a spec file is read once and told apart (single-pass problem or multi-pass task) in one place."""

from __future__ import annotations

from pathlib import Path

import pytest

import planner.run as run
from planner.errors import SpecError
from planner.problem import Problem
from planner.tasks import Task

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.yaml"
RAMP = ROOT / "problems" / "ramp.yaml"


def test_load_gives_the_typed_object_of_each_kind_named_after_its_file(tmp_path):
    problem, task = run.load(TINY), run.load(RAMP)
    assert isinstance(problem, Problem) and problem.name == "tiny"
    assert isinstance(task, Task) and task.kind == "ramp"
    unnamed = tmp_path / "my-ramp.yaml"
    unnamed.write_text("\n".join(line for line in RAMP.read_text().splitlines() if not line.startswith("name:")))
    assert run.load(unnamed).name == "my-ramp"  # the default name is the file's, not its comment's
    assert run.load(unnamed).description.startswith(task.description[:20])


@pytest.mark.parametrize("spec", [TINY, RAMP])
def test_solve_file_reads_the_spec_once_and_solves_what_it_read(monkeypatch, tmp_path, spec):
    reads, solved = [], []
    real = run.read_spec_data
    monkeypatch.setattr(run, "read_spec_data", lambda path: reads.append(path) or real(path))
    monkeypatch.setattr(run, "solve_loaded", lambda planned, out, **kw: solved.append(planned) or ("r", {}))
    assert run.solve_file(spec, tmp_path / "out", trench_model="paper", compile=True) == ("r", {})
    assert reads == [spec]
    (planned,) = solved
    assert isinstance(planned, Task if spec == RAMP else Problem)
    assert planned.trench_model == "paper" and planned.solver.compile is True


def test_a_bad_spec_fails_before_any_work_with_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(RAMP.read_text().replace("task: ramp", "task: trench"))
    with pytest.raises(SpecError, match=r"bad.yaml: task = 'trench': allowed cable_burial, ramp"):
        run.solve_file(bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_batch_reads_each_spec_once_in_the_client_and_records_why_one_does_not_load(monkeypatch, tmp_path):
    import planner.batch as batch

    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.read_text().replace("stations: 3", "stations: 1"))
    loads = []
    real = run.from_data
    monkeypatch.setattr(run, "from_data", lambda *a: loads.append(a[1]) or real(*a))
    jobs = {j.name: j for j in batch.collect([TINY, RAMP, bad], tmp_path / "out")}
    assert loads == [str(TINY), str(RAMP), str(bad)]
    assert jobs["tiny"].group and not jobs["tiny"].error
    assert jobs["ramp"].group == "" and not jobs["ramp"].error  # a task: no schedule structure to group by
    with pytest.raises(SpecError) as info:
        run.load(bad)
    assert jobs["bad"].error == str(info.value) and "trench.stations" in jobs["bad"].error
