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
from dataclasses import fields
from pathlib import Path

from planner import robust, schedule
from planner.errors import ResultDataError, ResultFileError
from planner.io import atomic_write_json, atomic_write_text, check_output_dir, read_input_text, remove_file
from planner.plots import write_plots
from planner.problem import Problem, with_overrides
from planner.result import Result, Station
from planner.spec.loader import load_problem
from planner.tasks.result import is_task_result_data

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
        paths.update(write_plots(result, out))
    paths[RESULT_JSON] = atomic_write_json(out / RESULT_JSON, result.to_dict())
    return {RESULT_JSON: paths.pop(RESULT_JSON), **paths}


def _read_json(path: str | Path):
    text = read_input_text(path, "result")  # a regular file of bounded size, or one line
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{path}: not a JSON result file ({exc.__class__.__name__})") from None
    except RecursionError:
        raise ResultFileError(f"{path}: not a JSON result file (nested too deeply)") from None


def read_result_data(path: str | Path):
    """The parsed JSON of a result file (either kind); a one-line :class:`ResultFileError` if unreadable."""
    return _read_json(path)


def read_result(path: str | Path) -> Result:
    """Read a single-pass ``result.json`` written by :func:`write_result` (either kind: :func:`planner.run.read_any_result`)."""
    data = _read_json(path)
    if is_task_result_data(data):
        raise ResultFileError(f"{path}: a multi-pass task result (task: {data['task']}), not a single-pass "
                              f"one; read it with read_any_result") from None
    return result_from_data(data, path)


def result_from_data(data, path: str | Path) -> Result:
    """The :class:`Result` of a single-pass result.json's parsed ``data`` (read from ``path``)."""
    try:
        return Result.from_dict(data)
    except ResultDataError as exc:
        raise ResultFileError(f"{path}: not a trenchplan result: {exc}") from None


def summary_line(result: Result) -> str:
    """One line for the terminal: name, status, why, and the solver statistics (:meth:`Result.summary_line`)."""
    return result.summary_line()


def solve_problem(problem: Problem, out_dir: str | Path, *, progress: bool = False, plots: bool = True,
                  solve=None) -> tuple[Result, dict[str, Path]]:
    """Solve ``problem`` and write its files into ``out_dir`` (:func:`write_result`).

    ``solve(problem, progress=...) -> Result`` replaces :func:`planner.schedule.solve` (the batch
    passes one that keeps a built :class:`planner.schedule.ScheduleSolver` per structure).
    """
    if problem.robust is not None:  # the robust solver, whatever ``solve`` is (a cache of single-soil solvers)
        result = robust.solve(problem, progress=progress)
    else:
        result = (schedule.solve if solve is None else solve)(problem, progress=progress)
    return result, write_result(result, out_dir, plots=plots)


def solve_spec_file(spec_path: str | Path, out_dir: str | Path, *, progress: bool = False,
                    plots: bool = True, solve=None, trench_model: str | None = None,
                    compile: bool | None = None) -> tuple[Result, dict[str, Path]]:
    """Load a single-pass YAML spec, solve it, write result.json, schedule.csv and (``plots``) the PNGs into ``out_dir``.

    An output folder that cannot be written (:class:`planner.io.OutputPathError`) and an
    invalid spec (:class:`planner.spec.SpecError`) fail before any work; result.json is
    written last. ``trench_model`` ("reference" or "paper") and ``compile`` (``solver.compile``)
    override the spec's; ``solve`` as in :func:`solve_problem`. Either kind of spec:
    :func:`planner.run.solve_file`.
    """
    check_output_dir(out_dir)
    problem = with_overrides(load_problem(spec_path), trench_model=trench_model, compile=compile)
    return solve_problem(problem, out_dir, progress=progress, plots=plots, solve=solve)


__all__ = ["RESULT_JSON", "SCHEDULE_CSV", "SCHEDULE_COLUMNS", "schedule_csv", "write_result", "read_result",
           "read_result_data", "result_from_data", "ResultFileError", "summary_line", "solve_problem",
           "solve_spec_file"]
