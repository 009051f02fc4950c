"""A problem's record: its summary row, ``DIR/<name>/batch.json``, written last (it marks the problem done).

A record of a finished problem (any status but :data:`UNFINISHED`) for the same spec text
lets a rerun skip the problem (:func:`read_record`).
"""

from __future__ import annotations

import json
import math
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from dynamics.errors import InputError
from planner.io import atomic_write_json, read_input_text


#: Per-problem record written last into DIR/<name>/ (the "done" marker).
RECORD = "batch.json"

#: Statuses of a problem that gave no answer (a rerun tries it again); every other status (a solve's
#: planner.result.STATUSES, a task's) is an answer, and a rerun skips it.
UNFINISHED = ("error", "timeout")



@dataclass(frozen=True)
class Job:
    """One problem of a batch: plain strings only, so it pickles for any worker.

    ``spec`` is the spec file solved, ``out`` its output folder, ``sha`` the SHA-1
    of the spec text (a rerun redoes a problem whose spec changed), ``values``
    the sweep grid values, ``group`` the structure tag used for ordering,
    ``error`` a reason it cannot run at all (an unreadable sweep file).
    """

    name: str
    spec: str
    out: str
    sha: str = ""
    values: dict = field(default_factory=dict)
    sweep: str = ""
    group: str = ""
    error: str = ""



def one_line(exc: BaseException) -> str:
    if isinstance(exc, InputError):
        return str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{exc.__class__.__name__}: {text}{where}"



def _base_record(job: Job) -> dict:
    return {"name": job.name, "spec": job.spec, "sha": job.sha, "sweep": job.sweep, "values": dict(job.values)}



def failure_record(job: Job, status: str, message: str) -> dict:
    """A record with ``status`` and ``message`` and empty numbers (an ``error`` or a ``timeout``)."""
    nan = math.nan
    return {**_base_record(job), "status": status, "message": message, "objective": nan, "depth_error_mm": nan,
            "min_traction_margin_N": nan, "iterations": None, "wall_time_s": nan, "solve_time_s": nan,
            "target_depth_mm": nan, "achieved_depth_mm": nan, "solver_built": False}



def result_record(job: Job, result) -> dict:
    """The summary row of a solved problem (exact-model numbers of the result).

    depth error: largest |achieved - target| depth over the stations [mm] (target
    depth = deepest point of the station's target profile); min traction margin:
    smallest net traction minus the required margin [N]; target / achieved depth:
    means over the stations [mm].
    """
    depths = [s.depth for s in result.stations]
    targets = [max(-min(z), 0.0) for z in result.profiles.target] if result.profiles.target else []
    pairs = [(a, t) for a, t in zip(depths, targets) if math.isfinite(a)]
    margins = [s.traction_margin for s in result.stations if math.isfinite(s.traction_margin)]
    mm = 1e3
    return {**_base_record(job), "status": result.status, "message": result.message,
            "objective": result.solver.objective,
            "depth_error_mm": max(abs(a - t) for a, t in pairs) * mm if pairs else math.nan,
            "min_traction_margin_N": min(margins) if margins else math.nan,
            "iterations": result.solver.iterations, "wall_time_s": math.nan,
            "solve_time_s": result.solver.wall_time,
            "target_depth_mm": sum(targets) / len(targets) * mm if targets else math.nan,
            "achieved_depth_mm": sum(a for a, _ in pairs) / len(pairs) * mm if pairs else math.nan,
            "solver_built": False}



def write_record(rec: dict, job: Job) -> dict:
    """Write the record (non-finite numbers as null) into the job's folder; return it as written."""
    rec = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in rec.items()}
    atomic_write_json(Path(job.out) / RECORD, rec)
    return rec



def recorded(job: Job) -> dict | None:
    """The record in ``job``'s folder (None if there is none or it does not read)."""
    try:
        rec = json.loads(read_input_text(Path(job.out) / RECORD, "record"))
    except (InputError, ValueError, RecursionError):
        return None
    return rec if isinstance(rec, dict) else None



def read_record(job: Job) -> dict | None:
    """The record of a finished earlier run of ``job`` (same spec text), else None."""
    rec = recorded(job)
    if rec is None:
        return None
    if rec.get("status") in UNFINISHED or rec.get("sha") != job.sha or not (Path(job.out) / "result.json").is_file():
        return None
    return rec


__all__ = ["RECORD", "UNFINISHED", "Job", "failure_record", "result_record", "read_record", "one_line",
           "write_record", "recorded"]
