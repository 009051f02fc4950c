"""The one place where the two kinds of work meet: a single-pass schedule spec and a multi-pass task.

A spec file is read once and told apart by its top-level ``task:`` key; a result file by its
``task`` name and ``passes``. ``trenchplan solve``, ``plot`` and each problem of ``batch``
go through here::

    from planner import run
    planned = run.load("problems/ramp.yaml")      # a planner.problem.Problem, or a planner.tasks.Task
    result, paths = run.solve_file("problems/ramp.yaml", "out/ramp")   # a Result or a TaskResult, and its files
    result = run.read_any_result("out/ramp/result.json")
    run.write_any_plots(result, "out/ramp")

Every failure on bad input is one line (:class:`planner.errors.SpecError`,
:class:`~planner.errors.ResultFileError`...), exit status 2 on the command line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence, Union

from planner.errors import UsageError
from planner.io import check_output_dir
from planner.output import read_result_data, result_from_data, solve_problem
from planner.plots import write_plots
from planner.problem import Problem, with_overrides
from planner.result import Result
from planner.spec.loader import parse_spec
from planner.spec.reading import is_task_data, read_spec_data
from planner.tasks import Task, solve_task, task_from_data
from planner.tasks.files import task_result_from_files
from planner.tasks.plots import write_task_plots
from planner.tasks.result import TaskResult, is_task_result_data

#: What a spec file holds once read: a single-pass problem or a multi-pass task.
Planned = Union[Problem, Task]
#: What a solve gives back: a single-pass result or a task's.
AnyResult = Union[Result, TaskResult]


def from_data(data, source: str = "<spec>", comment: str = "") -> Planned:
    """The :class:`Problem` or :class:`Task` of a spec's plain YAML data (``source``: its file, for messages)."""
    if is_task_data(data):
        return task_from_data(data, source, comment)
    return parse_spec(data, source, comment).to_problem()


def load(path: str | Path) -> Planned:
    """Read the spec file at ``path`` once: its :class:`Problem`, or its :class:`Task` for a ``task:`` spec."""
    data, comment, source = read_spec_data(path)
    return from_data(data, source, comment)


def solve_loaded(planned: Planned, out_dir: str | Path, *, plots: bool = True, progress: bool = False,
          solve=None) -> tuple[AnyResult, dict[str, Path]]:
    """Solve a loaded problem or carry out a task, writing its files into ``out_dir``.

    ``progress``: INFO records on the way (a line per start, or per completed step of a task).
    ``solve``: a single-pass solver to use instead of :func:`planner.schedule.solve` (the batch's cache).
    """
    if isinstance(planned, Task):
        return solve_task(planned, out_dir, plots=plots, progress=progress)
    return solve_problem(planned, out_dir, progress=progress, plots=plots, solve=solve)


def solve_file(spec_path: str | Path, out_dir: str | Path, *, plots: bool = True, progress: bool = False,
               trench_model: str | None = None, compile: bool | None = None,
               solve=None) -> tuple[AnyResult, dict[str, Path]]:
    """Read a spec file of either kind, solve it, write its files into ``out_dir``: the call behind ``trenchplan solve``.

    An output folder that cannot be written and an invalid spec fail before any work.
    ``trench_model`` and ``compile`` override the spec's (None: keep them).
    """
    check_output_dir(out_dir)
    planned = with_overrides(load(spec_path), trench_model=trench_model, compile=compile)
    return solve_loaded(planned, out_dir, plots=plots, progress=progress, solve=solve)


def read_any_result(path: str | Path) -> AnyResult:
    """A ``result.json`` of either kind: a :class:`Result`, or a task's :class:`TaskResult` with the
    ``terrain.npz`` beside it. Every failure is a one-line :class:`planner.errors.ResultFileError`."""
    data = read_result_data(path)
    if is_task_result_data(data):
        return task_result_from_files(data, path)
    return result_from_data(data, path)


def write_any_plots(result: AnyResult, out_dir: str | Path, *,
                    stations: Sequence[int] | None = None) -> dict[str, Path]:
    """The figures of either kind of result into ``out_dir``; ``stations``: a single-pass result's sections."""
    if isinstance(result, TaskResult):
        if stations is not None:
            raise UsageError("--stations applies to single-pass results; a task's sections are drawn at a quarter, "
                             "half and three quarters of its route")
        return write_task_plots(result, out_dir)
    return write_plots(result, out_dir, stations=stations)


__all__ = ["Planned", "AnyResult", "from_data", "load", "solve_loaded", "solve_file", "read_any_result", "write_any_plots"]
