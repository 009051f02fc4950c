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

from dynamics.errors import InputError
from planner.io import atomic_write_json, atomic_write_text
from planner.result import Result, Station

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


def write_result(result: Result, out_dir: str | Path) -> dict[str, Path]:
    """Write ``out_dir/result.json`` and ``out_dir/schedule.csv``; return their paths by name."""
    out = Path(out_dir)
    return {
        RESULT_JSON: atomic_write_json(out / RESULT_JSON, result.to_dict()),
        SCHEDULE_CSV: atomic_write_text(out / SCHEDULE_CSV, schedule_csv(result)),
    }


class ResultFileError(InputError):
    """A result.json that is missing or not a result: one line, exit status 2."""


def read_result(path: str | Path) -> Result:
    """Read a ``result.json`` written by :func:`write_result`."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such result file") from None
    except (json.JSONDecodeError, UnicodeDecodeError, IsADirectoryError) as exc:
        raise ResultFileError(f"{path}: not a JSON result file ({exc.__class__.__name__})") from None
    try:
        return Result.from_dict(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(f"{path}: not a trenchplan result ({exc.__class__.__name__}: {exc})") from None


def summary_line(result: Result) -> str:
    """One line for the terminal: name, status, why, and the solver statistics."""
    st = result.solver
    return (f"{result.name}: {result.status} -- {result.message} [{st.return_status}, {st.iterations} "
            f"iterations, {st.multistart_runs} start(s), {st.wall_time:.2f} s]")


def solve_spec_file(spec_path: str | Path, out_dir: str | Path, *, progress: bool = False,
                    plots: bool = True) -> tuple[Result, dict[str, Path]]:
    """Load a YAML spec, solve it, write result.json, schedule.csv and (``plots``) the PNGs into ``out_dir``.

    The one library call behind ``trenchplan solve``; invalid specs raise
    :class:`planner.spec.SpecError` before anything is written.
    """
    from planner.plots import write_plots
    from planner.spec import load_problem

    problem = load_problem(spec_path)  # bad input fails here, before the solver is even imported
    from planner.schedule import solve

    result = solve(problem, progress=progress)
    paths = write_result(result, out_dir)
    if plots:
        paths.update(write_plots(result, out_dir))
    return result, paths


__all__ = ["RESULT_JSON", "SCHEDULE_CSV", "SCHEDULE_COLUMNS", "schedule_csv", "write_result", "read_result",
           "ResultFileError", "summary_line", "solve_spec_file"]
