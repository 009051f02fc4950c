"""Result files of a solve: ``result.json`` and ``schedule.csv``, written atomically.

``result.json`` is :meth:`planner.result.Result.to_dict` (infinities as
``null``); ``schedule.csv`` has one row per station with the columns of
:class:`planner.result.Station` (SI units; ``beta_t_deg`` in degrees; empty
cells for values the verifier could not compute). Both go through
:mod:`planner.io` so a reader never sees a half-written file.
"""

from __future__ import annotations

import csv
import io
import json
import math
import dataclasses
from dataclasses import fields
from pathlib import Path

from dynamics.errors import InputError
from dynamics.trench import check_trench_model
from planner.io import atomic_write_json, atomic_write_text, check_output_dir, remove_file
from planner.result import Result, ResultDataError, Station

RESULT_JSON = "result.json"
SCHEDULE_CSV = "schedule.csv"

#: CSV column order: the Station fields, in their dataclass order.
SCHEDULE_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(Station))


def _cell(v) -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return str(v)


def schedule_csv(result: Result) -> str:
    """The schedule as CSV text (header + one row per station)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SCHEDULE_COLUMNS)
    for s in result.stations:
        w.writerow([_cell(getattr(s, c)) for c in SCHEDULE_COLUMNS])
    return buf.getvalue()


def write_result(result: Result, out_dir: str | Path, *, plots: bool = False) -> dict[str, Path]:
    """Write ``out_dir/schedule.csv``, (``plots``) the PNGs, and ``out_dir/result.json`` last; return the paths.

    ``result.json`` marks a complete folder: an older one is removed before
    anything else is written and the new one is written after everything
    else, so a folder interrupted mid-way has no result.json (``trenchplan
    plot`` and a batch rerun then see it as not done) rather than an old one
    beside new files.
    """
    out = Path(out_dir)
    remove_file(out / RESULT_JSON)
    paths = {SCHEDULE_CSV: atomic_write_text(out / SCHEDULE_CSV, schedule_csv(result))}
    if plots:
        from planner.plots import write_plots

        paths.update(write_plots(result, out))
    paths[RESULT_JSON] = atomic_write_json(out / RESULT_JSON, result.to_dict())
    return {RESULT_JSON: paths.pop(RESULT_JSON), **paths}


class ResultFileError(InputError):
    """A result.json that is missing or not a result: one line, exit status 2."""


def _read_json(path: str | Path):
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such result file") from None
    except (json.JSONDecodeError, UnicodeDecodeError, IsADirectoryError) as exc:
        raise ResultFileError(f"{path}: not a JSON result file ({exc.__class__.__name__})") from None


def _single_pass(data, path) -> Result:
    try:
        return Result.from_dict(data)
    except ResultDataError as exc:
        raise ResultFileError(f"{path}: not a trenchplan result: {exc}") from None


def read_result(path: str | Path) -> Result:
    """Read a single-pass ``result.json`` written by :func:`write_result` (a task's: see :func:`read_any_result`)."""
    from planner.tasks.result import is_task_result_data

    data = _read_json(path)
    if is_task_result_data(data):
        raise ResultFileError(f"{path}: a multi-pass task result (task: {data['task']}), not a single-pass "
                              f"one; read it with read_any_result") from None
    return _single_pass(data, path)


def read_any_result(path: str | Path):
    """A ``result.json`` of either kind: a :class:`Result`, or a multi-pass task's
    :class:`planner.tasks.result.TaskResult` with its ``terrain.npz`` (read from beside it).

    Every failure is a one-line :class:`ResultFileError`.
    """
    from planner.tasks.result import is_task_result_data, task_result_from_files

    data = _read_json(path)
    if is_task_result_data(data):
        return task_result_from_files(data, path)
    return _single_pass(data, path)


def summary_line(result: Result) -> str:
    """One line for the terminal: name, status, why, and the solver statistics."""
    st = result.solver
    return (f"{result.name}: {result.status} -- {result.message} [{st.return_status}, {st.iterations} "
            f"iterations, {st.multistart_runs} start(s), {st.wall_time:.2f} s]")


def solve_spec_file(spec_path: str | Path, out_dir: str | Path, *, progress: bool = False,
                    plots: bool = True, solve=None, trench_model: str | None = None,
                    compile: bool | None = None) -> tuple[Result, dict[str, Path]]:
    """Load a YAML spec, solve it, write result.json, schedule.csv and (``plots``) the PNGs into ``out_dir``.

    The one library call behind ``trenchplan solve`` and each problem of
    ``trenchplan batch``; an output folder that cannot be written
    (:class:`planner.io.OutputPathError`) and invalid specs
    (:class:`planner.spec.SpecError`) fail before any work; result.json is
    written last (:func:`write_result`). ``solve(problem, progress=...) -> Result``
    replaces :func:`planner.schedule.solve` (the batch passes one that keeps a
    built :class:`planner.schedule.ScheduleSolver` per structure). ``trench_model``
    (``"reference"`` or ``"paper"``) overrides the spec's, and so does ``compile``
    (``solver.compile``: the station derivatives compiled to C, :mod:`planner.compiled`).
    """
    from planner.spec import load_problem

    check_output_dir(out_dir)
    problem = load_problem(spec_path)  # bad input fails here, before the solver is even imported
    if trench_model is not None:
        problem = dataclasses.replace(problem, trench_model=check_trench_model(trench_model))
    if compile is not None:
        problem = dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, compile=bool(compile)))
    if solve is None:
        from planner.schedule import solve

    result = solve(problem, progress=progress)
    return result, write_result(result, out_dir, plots=plots)


__all__ = ["RESULT_JSON", "SCHEDULE_CSV", "SCHEDULE_COLUMNS", "schedule_csv", "write_result", "read_result", "read_any_result",
           "ResultFileError", "summary_line", "solve_spec_file"]
