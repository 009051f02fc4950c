"""Batch solving: many specs and sweeps on a local process pool, or on Dask distributed.

``run_batch(inputs, out_dir)`` solves every spec named by ``inputs`` (spec files,
folders of ``*.yaml`` specs, sweep files -- :mod:`planner.sweep`) and writes, per
problem, ``DIR/<name>/`` with what ``trenchplan solve`` writes (result.json,
schedule.csv, PNGs with ``plots``) plus ``batch.json``, the problem's summary
row, written last: it marks the problem done. A sweep point's expanded spec is
kept as ``DIR/<name>/spec.yaml``. At the end: ``DIR/summary.csv`` and the summary
PNGs (:mod:`planner.batch_plots`).

Each problem is one call of :func:`solve_job` in a worker, which dispatches on
the spec's kind in one place (:func:`solve_spec`), to the calls ``trenchplan
solve`` makes: a multi-pass ``task:`` spec to :func:`planner.tasks.solve_task_file`,
any other to :func:`planner.output.solve_spec_file` with a ``solve`` that keeps
one built :class:`planner.schedule.ScheduleSolver` per structure key in the
worker process (:func:`cached_solve`). Only plain
strings cross the process boundary (the spec's path and the output folder), so
the pool is safe under ``spawn``: every worker builds its own CasADi objects.
The problems are dealt to one lane per worker by structure (:class:`Lanes`), so
a structure is built by one worker, not by every worker.

Backends
--------
* local (default): one spawned :mod:`pebble` worker process per lane,
  ``OMP_NUM_THREADS=1`` in the workers; a problem over ``timeout`` is stopped by
  ending its worker process (a running IPOPT call cannot be interrupted
  otherwise) and a fresh one takes the lane's next problem. The worker's
  record, written last, is its commit: one that wrote it just before it was
  ended keeps it; else the timeout is recorded and the files it wrote are
  discarded (:func:`_ended`).
* Dask: ``scheduler="tcp://host:port"`` (an existing cluster; the spec files and
  ``DIR`` must be at the same paths on the workers, a shared file system) or
  ``dask_local=True`` (a ``LocalCluster`` of processes on loopback for the run).
  One lane per worker thread, one problem in flight per lane (sent to the
  lane's worker), so a problem's time counts from its start; one over
  ``timeout`` is recorded and cancelled, and on the run's own LocalCluster its
  worker process is ended (its nanny starts a new one); on a shared cluster it
  is left to finish. A worker may thus finish after (or while) its timeout is
  recorded, so there a problem is an attempt with a token file
  ``DIR/<name>/.attempt-<run id>``: its worker writes into a staging folder
  ``DIR/.<name>.<run id>.XXXX.part/`` and moves the files into ``DIR/<name>/`` (then
  ``batch.json``) only if it removes the token first; the client records the
  timeout only if it removes it first (else it waits for the committing worker).
  A late result is discarded, not recorded: the run has already reported the
  timeout (summary.csv), and the local pool gives none; a rerun redoes it.
  What a killed client (its tokens) or a worker killed by SIGKILL (its staging
  folder) leaves is removed by the next run over ``DIR``, for its problems,
  before it makes attempts of its own (:func:`clear_stale_attempts`); the run's
  own LocalCluster, once closed, has what its ended workers left removed at once.

One run at a time uses ``DIR``: the run holds ``DIR/.batch.lock`` (host and pid)
from its first solve to its summary, and a second run over the same ``DIR`` is
refused with one line naming the holder (a lock of a run of this host that is no
longer alive is taken over; :func:`run_lock`).

Failures: a spec that does not validate, a solver exception, a dead worker or a
timeout is recorded (status ``error`` / ``timeout`` with the one-line reason)
and the others go on. A rerun skips problems whose ``batch.json`` says they
finished (any status but ``error`` / ``timeout``) for the same spec text; ``force`` redoes them;
``error`` and ``timeout`` problems are always tried again.

A problem solved again starts from a folder holding none of an earlier
attempt's files (:func:`set_aside`, done by the client just before the problem
is sent, on every backend): an earlier answer (result.json and the files beside
it, its batch.json too) is moved into ``DIR/<name>/previous/`` (one generation:
it replaces what an earlier set-aside put there), and the leftovers of an attempt
that gave no answer (an error / timeout record, files written before a failure)
are removed. So an ``error`` / ``timeout`` record never sits beside the result
of another spec text or run, and the last answer is kept, not lost.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import hashlib
import io
import json
import logging
import math
import multiprocessing
import os
import re
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
import traceback
import uuid
from collections import OrderedDict, deque
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterable

from pebble import ProcessExpired, ProcessPool
from pebble.common import process_exit
from tqdm import tqdm

from dynamics.errors import InputError
from planner import run
from planner.batch_plots import write_summary_plots
from planner.errors import BatchError, SpecError
from planner.interrupts import Interrupted, check as check_interrupt, deferred, handle_interrupts
from planner.io import (atomic_write_json, atomic_write_text, check_output_dir, open_input, read_input_text,
                        remove_file)
from planner.log import level as log_level, worker_to_stderr
from planner.problem import Problem
from planner.schedule import ScheduleSolver, structure_key
from planner.spec.reading import leading_comment, read_spec_text, read_yaml_text
from planner.sweep import dump_point, expand_sweep, is_sweep
from planner.tasks.result import TaskResult

#: Per-problem record written last into DIR/<name>/ (the "done" marker).
RECORD = "batch.json"
#: A Dask attempt: its token file in DIR/<name>/ (``.attempt-<run id>``), and the suffix of the
#: staging folder DIR/.<name>.<run id>.XXXX.part/ its worker writes into.
ATTEMPT_PREFIX = ".attempt-"
STAGE_SUFFIX = ".part"
#: A run's id (in its tokens' and staging folders' names): 8 hex digits.
RUN_ID = re.compile(r"[0-9a-f]{8}")
#: Where an earlier answer of a problem solved again goes: DIR/<name>/previous/ (:func:`set_aside`).
PREVIOUS = "previous"
SUMMARY_CSV = "summary.csv"
#: Held in DIR by the run using it (:func:`run_lock`): host and pid.
LOCK_FILE = ".batch.lock"
#: Built solvers kept per worker thread (least recently used dropped first).
MAX_CACHED_SOLVERS = 32
#: Most worker processes (or LocalCluster workers) a batch starts: far above the cores of any one machine,
#: low enough that a mistyped --workers cannot set up a million process pools.
MAX_WORKERS = 256
#: Statuses of a problem that gave no answer (a rerun tries it again); every other status (a solve's
#: planner.result.STATUSES, a task's) is an answer, and a rerun skips it.
UNFINISHED = ("error", "timeout")
#: Summary columns before the sweep's grid values (units in the names).
COLUMNS = ("name", "status", "objective", "depth_error_mm", "min_traction_margin_N", "iterations",
           "wall_time_s", "solve_time_s", "target_depth_mm", "achieved_depth_mm", "solver_built", "message")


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


# ---------------------------------------------------------------- collecting the problems

def collect(inputs: Iterable[str | Path], out_dir: str | Path) -> list[Job]:
    """The problems named by ``inputs``; sweep points are written to ``DIR/<name>/spec.yaml``.

    A folder contributes its ``*.yaml`` / ``*.yml`` files (sorted, not
    recursive). A missing path raises :class:`BatchError`; a file that is not a
    valid spec becomes a job that fails with the spec's one-line error.
    """
    out = Path(out_dir)
    files: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            found = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
            if not found:
                raise BatchError(f"trenchplan batch: {item}: no *.yaml spec in this folder")
            files += found
        elif p.exists() or p.is_symlink():
            files.append(p)
        else:
            raise BatchError(f"trenchplan batch: {item}: no such spec file or folder")
    for f in files:  # before anything is written: a FIFO, a device or a huge file is bad input, not a problem
        open_input(f, "spec").close()
    jobs: list[Job] = []
    used: set[str] = set()

    def unique(name: str) -> str:
        base, i = name, 2
        while name in used:
            name, i = f"{base}-{i}", i + 1
        used.add(name)
        return name

    for f in files:
        try:
            text = read_spec_text(f)
            data = read_yaml_text(text, str(f))
        except SpecError as exc:
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), error=str(exc)))
            continue
        if not is_sweep(data):
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), _sha(text), **_group(data, text, f)))
            continue
        try:
            sweep = expand_sweep(data, str(f))
        except SpecError as exc:
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), error=str(exc)))
            continue
        for point in sweep.points:
            name = unique(point.name)
            text = dump_point(point, sweep)
            spec_path = out / name / "spec.yaml"
            if not (spec_path.is_file() and _text_or_none(spec_path) == text):
                atomic_write_text(spec_path, text)
            jobs.append(Job(name, str(spec_path), str(out / name), _sha(text), dict(point.values),
                            sweep.name, **_group(read_yaml_text(text, str(spec_path)), text, spec_path)))
    return jobs


def _text_or_none(path: Path) -> str | None:
    try:
        return read_spec_text(path)
    except SpecError:
        return None


def _sha(text: str) -> str:
    return hashlib.sha1(text.encode()).hexdigest()


def _group(data, text: str, path: Path) -> dict:
    """A spec's ``group`` (the structure tag of a single-pass problem; '' for a task) or its ``error``.

    The spec is read here once (:func:`planner.run.from_data`); one that does not load is a
    job whose worker records the one-line reason, ordered last.
    """
    try:
        planned = run.from_data(data, str(path), leading_comment(text))
    except Exception as exc:  # noqa: BLE001 - a spec the planner cannot read is that problem's error, not the batch's
        return {"error": _one_line(exc)}
    return {"group": structure_key(planned).tag if isinstance(planned, Problem) else ""}


# ---------------------------------------------------------------- the worker side

_local = threading.local()


def _cache() -> tuple[OrderedDict, dict]:
    if not hasattr(_local, "solvers"):
        _local.solvers, _local.warm = OrderedDict(), {}
    return _local.solvers, _local.warm


def cached_solve(problem, progress: bool = False, *, warm_start: bool = False):
    """Solve ``problem`` with this thread's built solver of its structure (built on first use).

    With ``warm_start`` the last successful solution of the same structure in
    this worker starts the solve (:class:`planner.schedule.ScheduleSolver` falls
    back to its multi-start if that run fails). Sets ``_local.built`` for the record.
    """
    solvers, warm = _cache()
    key = structure_key(problem)
    solver = solvers.get(key)
    _local.built = solver is None
    if solver is None:
        solver = solvers[key] = ScheduleSolver(problem)
        while len(solvers) > MAX_CACHED_SOLVERS:
            old, _ = solvers.popitem(last=False)
            warm.pop(old, None)
    solvers.move_to_end(key)
    result = solver.solve(problem, warm_start=warm.get(key) if warm_start else None, progress=progress)
    if result.success and result.warm_start is not None:
        warm[key] = result.warm_start
    return result


def warm_worker(log_level: int = logging.WARNING) -> None:
    """Set up a new worker process: one thread per solve, the batch's log level on stderr.

    Run as the process's initializer: unpickling it imports this module and with it the
    solver, so a problem's timeout does not count the imports.
    """
    os.environ["OMP_NUM_THREADS"] = "1"
    worker_to_stderr(log_level)


def in_pool_worker(fn: Callable, *args):
    """``fn(*args)`` in a local pool's worker process, which the pool ends by SIGTERM (timeout, interrupt).

    Under the handler SIGTERM raises :class:`planner.interrupts.Interrupted`, so
    a file being written is removed (:func:`planner.io.atomic_write`) before the
    process exits with 143; without it the process died at once and left
    ``.NAME.XXXX.tmp`` files in the problem's folder. Between problems the
    pool's own handler ends the process as before; SIGINT stays the batch
    process's to handle.
    """
    try:
        with handle_interrupts((signal.SIGTERM,)):
            return fn(*args)
    except Interrupted as exc:
        process_exit(exc.exit_status)  # the pool's own exit (multiprocessing's clean-up first)
        raise  # not reached


def solve_job(job: Job, plots: bool = False, warm_start: bool = False, attempt: str = "") -> dict:
    """Solve one problem in this process, write its files and its record; return the record.

    Never raises for a problem's own failure: it is recorded as ``error`` with one line.

    ``attempt`` (a Dask worker, which can finish after its timeout is recorded) is the
    path of the attempt's token file, made by the client: the files are written into
    a staging folder beside ``job.out`` and moved into place only by the one of
    worker and client that removes the token first (:func:`_commit`); a worker
    that loses (the client recorded a timeout or was interrupted meanwhile)
    discards its files and leaves the folder alone.
    """
    os.environ["OMP_NUM_THREADS"] = "1"  # for libraries loaded from here on (spawned workers inherit it)
    if attempt:
        return _solve_staged(job, plots, warm_start, Path(attempt))
    remove_file(Path(job.out) / RECORD)  # an old record must not vouch for files about to be replaced
    return _write(_solve_record(job, plots, warm_start), job)


def _solve_record(job: Job, plots: bool, warm_start: bool) -> dict:
    """Solve ``job`` writing its files into ``job.out``; its record with the times (not written)."""
    t0, started, cpu0 = time.perf_counter(), time.time(), time.process_time()
    _local.built = False
    if job.error:
        rec = failure_record(job, "error", job.error)
    else:
        try:
            rec = solve_spec(job, plots=plots, warm_start=warm_start)
        except Exception as exc:  # noqa: BLE001 - one problem's failure must not stop the batch
            # A signal that arrives inside a CasADi call can surface as that call's own error (SWIG
            # reports "wrong number or type of arguments"): then it is the interrupt, not a failure.
            check_interrupt()
            rec = failure_record(job, "error", _one_line(exc))
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["cpu_time_s"] = time.process_time() - cpu0  # this worker process's CPU time: wall minus waiting for a core
    rec["started_at"], rec["finished_at"] = started, time.time()  # unix time [s], for the benchmark's gaps
    rec["solver_built"] = bool(getattr(_local, "built", False))
    rec["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    return rec


def _solve_staged(job: Job, plots: bool, warm_start: bool, token: Path) -> dict:
    """:func:`solve_job` on Dask: solve into ``DIR/.<name>.<run id>.XXXX.part/``, commit only with the token.

    The problem's folder is not touched until the commit, so a late finisher
    leaves the client's record (``timeout``) and the files beside it as they are;
    the staging folder is removed on every path (an exception, a discarded result).
    """
    if not token.exists():  # recorded (timed out, interrupted) before it started: nothing to do
        return _discarded(job)
    final = Path(job.out)
    final.parent.mkdir(parents=True, exist_ok=True)
    with deferred():  # created and known, or not created
        run_id = token.name[len(ATTEMPT_PREFIX):]
        stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.{run_id}.", suffix=STAGE_SUFFIX, dir=final.parent))
    try:
        rec = _solve_record(replace(job, out=str(stage)), plots, warm_start)
        if not _take(token):
            return _discarded(job)
        return _commit(rec, job, stage)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def clear_stale_attempts(jobs: list[Job]) -> None:
    """Withdraw and remove what earlier runs' attempts left for ``jobs``; call before this run makes any.

    A run whose client was killed leaves its tokens (``DIR/<name>/.attempt-<run id>``),
    and a worker killed by SIGKILL (or a machine that went down) its staging folder
    ``DIR/.<name>.<run id>.XXXX.part/``. Called at the start of a run, every token
    and staging folder of these problems is an earlier run's (this run makes its
    own only when it sends a problem), so none is a live attempt of this run: the
    tokens are removed first (a worker of that run still solving then discards its
    files instead of committing them), then the staging folders. A late finisher
    of an earlier run may still be writing into its folder (its token is gone): it
    discards its files all the same, and its own clean-up removes what it writes
    after. Other problems' tokens and staging folders in ``DIR`` are left alone.
    """
    folders = {Path(job.out) for job in jobs}
    for out in folders:
        for token in out.glob(f"{ATTEMPT_PREFIX}*"):
            _take(token)
    for parent in {out.parent for out in folders}:
        try:
            entries = [p for p in parent.iterdir() if p.name.startswith(".") and p.name.endswith(STAGE_SUFFIX)]
        except (FileNotFoundError, NotADirectoryError):
            continue
        for stage in entries:
            parts = stage.name[1:-len(STAGE_SUFFIX)].rsplit(".", 2)  # <name>, <run id>, XXXX
            if len(parts) == 3 and RUN_ID.fullmatch(parts[1]) and parent / parts[0] in folders and stage.is_dir():
                shutil.rmtree(stage, ignore_errors=True)


def _take(token: Path) -> bool:
    """Remove an attempt's token: True for the one caller that removed it (worker or client), False for the other.

    The unlink is atomic on a POSIX file system (and on NFS): of a worker
    committing its files and the client recording a timeout, exactly one goes ahead.
    """
    try:
        os.unlink(token)
    except FileNotFoundError:
        return False
    return True


def _commit(rec: dict, job: Job, stage: Path) -> dict:
    """Move a staged problem's files into ``job.out`` (result.json last of them), then write its record."""
    out = Path(job.out)
    remove_file(out / RECORD)  # the old record and answer go first: the folder reads "not done" until the end
    remove_file(out / "result.json")
    for f in sorted(stage.iterdir(), key=lambda f: f.name == "result.json"):
        os.replace(f, out / f.name)
    return _write(rec, job)


def set_aside(job: Job) -> None:
    """Before ``job`` is solved again: an earlier attempt's files leave ``DIR/<name>/`` (the client does it).

    Whatever the new attempt ends in, the folder then shows only its own files
    (an ``error`` / ``timeout`` record never sits beside the result of an
    earlier spec or run). An earlier answer (a ``result.json`` and everything
    beside it, its ``batch.json`` too) is moved into ``DIR/<name>/previous/``,
    replacing the one an earlier set-aside put there; the files of an attempt
    that gave no answer (an ``error`` / ``timeout`` record, a ``schedule.csv``
    written before a failure) are removed, so they never displace an answer
    from previous/. Kept in place: the job's own spec file (a sweep point's
    spec.yaml), previous/ and hidden entries (attempt tokens, temporary files).
    """
    out, entries = Path(job.out), _outputs(job)
    if not entries:
        return
    with deferred():  # moved or removed as a whole: an interrupt does not split an answer
        if (out / "result.json").is_file():
            prev = out / PREVIOUS
            shutil.rmtree(prev, ignore_errors=True)
            prev.mkdir()
            for p in sorted(entries, key=lambda p: p.name != "result.json"):  # the folder stops claiming it first
                os.replace(p, prev / p.name)
        else:
            _remove(entries)


def _outputs(job: Job) -> list[Path]:
    """The attempt's files in ``DIR/<name>/``: all but the job's own spec file, previous/ and hidden entries."""
    out, spec = Path(job.out), Path(job.spec).absolute()
    try:
        return [p for p in out.iterdir() if not p.name.startswith(".") and p.name != PREVIOUS and p.absolute() != spec]
    except (FileNotFoundError, NotADirectoryError):
        return []


def _remove(entries: list[Path]) -> None:
    with deferred():
        for p in entries:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                remove_file(p)


def _ended(job: Job, status: str, message: str) -> dict:
    """The record of a local pool problem whose worker was ended (timeout), died, or whose answer did not arrive.

    pebble ends the worker (and waits for its end) before it reports the
    timeout, so what the worker wrote is final, and since :func:`set_aside` ran
    before the problem was sent, any ``batch.json`` in the folder is this
    attempt's. Its record is the worker's commit (written last, atomically, after
    its files): if it got that far before it was ended (it finished just as the
    pool's timeout check ran), it wins and is kept, as a shared-cluster worker
    that removes its token first does. Else the problem is recorded as ``status``
    and the files the worker wrote without committing are discarded, as a
    shared cluster discards a late result: no answer sits beside the record.
    """
    rec = _recorded(job)
    if rec is not None and rec.get("name") == job.name and rec.get("sha") == job.sha:
        return rec
    _remove(_outputs(job))
    return _write(failure_record(job, status, message), job)


def _discarded(job: Job) -> dict:
    """The record a late finisher returns (to a cancelled future, not written): its result was discarded."""
    return failure_record(job, "timeout", "recorded as stopped before it finished: its result was discarded")


def solve_spec(job: Job, *, plots: bool = False, warm_start: bool = False) -> dict:
    """The worker's one entry for a spec; returns the problem's record.

    The spec goes to :func:`planner.run.solve_file`, the call ``trenchplan solve`` makes,
    a single-pass one with :func:`cached_solve`; a ``task:`` spec's record has the status,
    message and wall time (the per-station numbers are those of single-pass problems).
    """
    result, _paths = run.solve_file(
        job.spec, job.out, plots=plots,
        solve=lambda problem, progress=False: cached_solve(problem, progress, warm_start=warm_start))
    if isinstance(result, TaskResult):
        rec = failure_record(job, result.status, result.message)
        rec["solve_time_s"] = sum(result.totals.get("planning_time", {}).values())
        return rec
    return result_record(job, result)


def _one_line(exc: BaseException) -> str:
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


# ---------------------------------------------------------------- backends

@contextlib.contextmanager
def _single_threaded_children():
    """OMP_NUM_THREADS=1 in the environment the worker processes inherit (restored afterwards)."""
    old = os.environ.get("OMP_NUM_THREADS")
    os.environ["OMP_NUM_THREADS"] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("OMP_NUM_THREADS", None)
        else:
            os.environ["OMP_NUM_THREADS"] = old


def _timeout_message(timeout: float) -> str:
    return f"stopped after the per-problem timeout of {timeout:g} s"


class Lanes:
    """One queue of problems per worker, grouped by structure, with work stealing.

    The structure groups are dealt to the lanes (largest first, onto the lane
    with the fewest problems), so each structure is built by one worker rather
    than by all of them; a worker whose lane runs dry takes the last problem of
    the longest lane. Jobs without a group (specs that do not load) are dealt
    one by one. Input order is kept within a group.
    """

    def __init__(self, jobs: list[Job], lanes: int):
        groups: dict[str, list[Job]] = {}
        for j in jobs:
            groups.setdefault(j.group or f"\0{j.name}", []).append(j)
        self.queues: list[deque[Job]] = [deque() for _ in range(max(lanes, 1))]
        for g in sorted(groups.values(), key=len, reverse=True):
            min(self.queues, key=len).extend(g)

    def next(self, lane: int) -> Job | None:
        if self.queues[lane]:
            return self.queues[lane].popleft()
        longest = max(self.queues, key=len)
        return longest.pop() if longest else None

    def __len__(self) -> int:
        return sum(map(len, self.queues))


def run_local(jobs: list[Job], done: Callable[[dict], None], *, workers: int, timeout: float | None,
              plots: bool, warm_start: bool, max_tasks: int = 0) -> None:
    """Run ``jobs`` on ``workers`` spawned worker processes, one :class:`Lanes` lane each; ``done(record)`` as each ends.

    Each worker is a one-process :class:`pebble.ProcessPool` (it ends the process
    of a problem over ``timeout`` and starts a new one). ``max_tasks`` > 0
    replaces a worker after that many problems (1 = a fresh process per problem,
    the benchmark's "no reuse" baseline).
    """
    ctx = multiprocessing.get_context("spawn")
    with _single_threaded_children():
        pools = [ProcessPool(max_workers=1, max_tasks=max_tasks, initializer=warm_worker, initargs=(log_level(),),
                             context=ctx)
                 for _ in range(workers)]
    lanes = Lanes(jobs, workers)
    active: dict = {}  # future -> (lane, job)

    def submit(lane: int) -> None:
        job = lanes.next(lane)
        if job is not None:
            set_aside(job)
            with _single_threaded_children():  # a replaced worker process inherits it too
                fut = pools[lane].schedule(in_pool_worker, args=(solve_job, job, plots, warm_start), timeout=timeout)
            active[fut] = (lane, job)

    try:
        for lane in range(workers):
            submit(lane)
        while active:
            finished, _ = concurrent.futures.wait(list(active), return_when=concurrent.futures.FIRST_COMPLETED)
            for fut in finished:
                lane, job = active.pop(fut)
                try:
                    rec = fut.result()
                except concurrent.futures.TimeoutError:
                    rec = _ended(job, "timeout", _timeout_message(timeout))
                except ProcessExpired as exc:
                    rec = _ended(job, "error", f"worker process died (exit code {exc.exitcode})")
                except Exception as exc:  # noqa: BLE001 - e.g. a job that cannot be sent to the worker
                    rec = _ended(job, "error", _one_line(exc))
                done(rec)
                submit(lane)
        for pool in pools:
            pool.close()
    except BaseException:
        for pool in pools:
            pool.stop()
        raise
    finally:
        for pool in pools:
            pool.join()


def _write(rec: dict, job: Job) -> dict:
    """Write the record (non-finite numbers as null) into the job's folder; return it as written."""
    rec = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in rec.items()}
    atomic_write_json(Path(job.out) / RECORD, rec)
    return rec


def dask_available() -> bool:
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


@contextlib.contextmanager
def run_lock(out: Path):
    """Hold ``DIR/.batch.lock`` (host and pid of this run) while the run uses ``DIR``.

    Two runs over one ``DIR`` would withdraw each other's attempts
    (:func:`clear_stale_attempts`) and write the same records, so a second run is
    refused with one line naming the holder. A lock left by a run of this host
    that is no longer alive is taken over; one from another host (a shared file
    system) is not judged: the line says to remove it if that run is gone.
    """
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK_FILE
    me = f"{socket.gethostname()} {os.getpid()}"
    for _ in range(3):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = path.read_text().strip()
            except FileNotFoundError:
                continue  # released meanwhile
            host, _, pid = holder.partition(" ")
            if host == socket.gethostname() and pid.isdigit() and not _alive(int(pid)):
                path.unlink(missing_ok=True)  # its run is gone
                continue
            raise BatchError(f"trenchplan batch: --out {out}: another batch run (host {host}, pid {pid}) is "
                             f"using it; wait for it to end, or remove {path} if that run is gone") from None
        with os.fdopen(fd, "w") as f:
            f.write(me + "\n")
        break
    else:
        raise BatchError(f"trenchplan batch: --out {out}: could not take {path}")
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            if path.read_text().strip() == me:
                path.unlink()


def _alive(pid: int) -> bool:
    """True if a process ``pid`` exists on this host (signal 0)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # it exists, owned by someone else
    return True


def check_scheduler(scheduler: str, timeout: float = 10.0) -> None:
    """One-line :class:`BatchError` unless ``scheduler`` is a Dask address whose host accepts a connection.

    Checked before a run writes anything: the address must parse (``tcp://host:port``;
    a bare host has no port) and a TCP connection to it must open within ``timeout``
    seconds. Only the socket is tried; the Dask handshake is the client's (:func:`dask_client`).
    """
    from distributed.comm import get_address_host_port, parse_address

    try:
        protocol, _ = parse_address(scheduler)
        host, port = get_address_host_port(scheduler)
    except (ValueError, TypeError) as exc:
        raise BatchError(f"trenchplan batch: --scheduler {scheduler}: not a scheduler address "
                         f"tcp://HOST:PORT ({_one_line(exc)})") from None
    if protocol not in ("tcp", "tls"):
        return  # inproc:// and other transports: left to the client
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise BatchError(f"trenchplan batch: --scheduler {scheduler}: cannot connect ({_one_line(exc)})") from None


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, *, workers: int = 2):
    """A ``distributed.Client`` on ``scheduler``, or on a loopback ``LocalCluster`` of ``workers`` processes.

    Yields ``(client, owned)``; ``owned`` is True for the run's own cluster.
    """
    if not dask_available():
        raise BatchError("trenchplan batch: --scheduler / --dask-local need dask[distributed]: "
                         "pip install 'trenchplan[dask]'")
    from distributed import Client, LocalCluster

    if scheduler is None:
        import dask

        # the workers' statistical profiler samples the solving thread every 10 ms: not wanted here
        with _single_threaded_children(), dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
                                   env={"OMP_NUM_THREADS": "1"})
        try:
            with Client(cluster) as client:
                yield client, True
        finally:
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise BatchError(f"trenchplan batch: --scheduler {scheduler}: cannot connect ({_one_line(exc)})") from None
    with client:
        yield client, False


def run_dask(jobs: list[Job], done: Callable[[dict], None], client, *, owned: bool, timeout: float | None,
             plots: bool, warm_start: bool, poll: float = 0.2) -> None:
    """Run ``jobs`` on a Dask ``client``: one :class:`Lanes` lane per worker thread, one problem in flight each.

    A lane's problems go to its worker (loose restriction: another worker may
    take them if it is gone), so the worker's solver cache serves the lane's
    structures; ``done(record)`` as each ends.

    Each problem runs as an attempt with a token file (``DIR/<name>/.attempt-<run id>``,
    :func:`solve_job`): a timeout is recorded only if the client removes the token
    before the worker does (else the worker is committing its answer and the
    client waits for it), and a late finisher then discards its files. On a
    shared cluster (not ``owned``) a timed-out problem's worker cannot be ended
    and finishes late; on the run's own cluster it is ended after the timeout is
    recorded, and may finish in between: either way one writer wins. An
    interrupted run removes the tokens of its problems in flight likewise.
    """
    from distributed import wait

    def lane_workers() -> list[str]:
        info = client.scheduler_info(n_workers=-1)["workers"]
        return [addr for addr in sorted(info) for _ in range(max(int(info[addr].get("nthreads", 1)), 1))]

    client.register_plugin(_warm_plugin_class()(log_level()), name="trenchplan-warm-worker")
    addrs = lane_workers()
    if not addrs:
        raise BatchError("trenchplan batch: the Dask cluster has no workers")
    lanes = Lanes(jobs, len(addrs))
    active: dict = {}  # future -> (lane, job, start time)
    run_id = uuid.uuid4().hex[:8]  # RUN_ID

    def token(job: Job) -> Path:
        return Path(job.out) / f"{ATTEMPT_PREFIX}{run_id}"

    def submit(lane: int) -> None:
        job = lanes.next(lane)
        if job is not None:
            set_aside(job)
            token(job).parent.mkdir(parents=True, exist_ok=True)
            token(job).touch(exist_ok=False)
            fut = client.submit(solve_job, job, plots, warm_start, str(token(job)), key=f"trenchplan-{job.name}-{run_id}",
                                pure=False, retries=0, workers=[addrs[lane % len(addrs)]], allow_other_workers=True)
            active[fut] = (lane, job, time.monotonic())

    try:
        for lane in range(len(addrs)):
            submit(lane)
        while active:
            try:
                finished = wait(list(active), timeout=poll, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                finished = set()
            free = []
            for fut in finished:
                lane, job, _ = active.pop(fut)
                error = None
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, an unpicklable result...
                    error = _one_line(exc)
                if _take(token(job)):  # its worker did not commit: nothing of it is in the folder
                    rec = _write(failure_record(job, "error", error or "the worker did not write its files"), job)
                elif error is not None:  # the worker committed: keep the record it wrote
                    rec = _recorded(job) or _write(failure_record(job, "error", error), job)
                done(rec)
                free.append(lane)
            now = time.monotonic()
            late = [f for f, (_, _, t) in active.items() if timeout is not None and now - t > timeout]
            if late:
                running = client.processing() if owned else {}
                hosts = []
                for fut in late:
                    lane, job, _ = active.pop(fut)
                    if not _take(token(job)):
                        active[fut] = (lane, job, math.inf)  # it finished first and is committing: wait for it
                        continue
                    fut.cancel()
                    done(_write(failure_record(job, "timeout", _timeout_message(timeout)), job))
                    hosts += [w for w, keys in running.items() if fut.key in keys]
                    free.append(lane)
                if hosts:  # a running C call cannot be cancelled: end the worker process, its nanny starts a new one
                    client.run(_exit_worker, workers=sorted(set(hosts)), wait=False)
                    addrs = lane_workers() or addrs
            for lane in free:
                submit(lane)
    finally:
        for fut, (_, job, _) in active.items():
            fut.cancel()
            _take(token(job))  # its worker, if it goes on, discards its result: the folder stays as it is


def _recorded(job: Job) -> dict | None:
    """The record in ``job``'s folder (None if there is none or it does not read)."""
    try:
        rec = json.loads(read_input_text(Path(job.out) / RECORD, "record"))
    except (InputError, ValueError, RecursionError):
        return None
    return rec if isinstance(rec, dict) else None


def _warm_plugin_class():
    """A Dask WorkerPlugin class running :func:`warm_worker` (built on use: distributed is optional)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class WarmWorker(WorkerPlugin):
        """Sets up every worker (:func:`warm_worker`), including those started after a timeout."""

        def __init__(self, level: int):
            self.level = level

        def setup(self, worker):
            warm_worker(self.level)

    return WarmWorker


async def _exit_worker() -> None:
    """Run by ``Client.run`` in a Dask worker process that holds a timed-out problem: end it at once.

    A coroutine, so that ``Client.run(..., wait=False)`` does not wait for an answer that never comes.

    (``Client.restart_workers`` waits for the restarted workers under their old
    addresses, which a LocalCluster's nannies do not keep.)
    """
    os._exit(1)


# ---------------------------------------------------------------- the batch

@dataclass
class BatchReport:
    """What a batch did: every problem's record (input order), how many were skipped, the summary files."""

    records: list[dict]
    skipped: int
    paths: dict[str, Path]
    interrupted: bool = False

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.records:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out

    @property
    def all_success(self) -> bool:
        return all(r["status"] == "success" for r in self.records)

    def summary_line(self) -> str:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(self.counts().items()))
        skipped = f" ({self.skipped} already solved, skipped)" if self.skipped else ""
        return f"{len(self.records)} problem(s): {counts}{skipped}"


def read_record(job: Job) -> dict | None:
    """The record of a finished earlier run of ``job`` (same spec text), else None."""
    rec = _recorded(job)
    if rec is None:
        return None
    if rec.get("status") in UNFINISHED or rec.get("sha") != job.sha or not (Path(job.out) / "result.json").is_file():
        return None
    return rec


def run_batch(inputs: Iterable[str | Path], out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, dask_local: bool = False, timeout: float | None = None,
              force: bool = False, plots: bool = False, warm_start: bool = False, progress: bool | None = None,
              summary_plots: bool = True, max_tasks: int = 0) -> BatchReport:
    """Solve every problem of ``inputs`` into ``out_dir`` (see module doc); the library call of ``trenchplan batch``.

    ``progress`` None: a progress bar when stderr is a terminal. ``max_tasks`` > 0
    replaces a local worker process after that many problems (for benchmarks).
    A KeyboardInterrupt (or :class:`planner.interrupts.Interrupted` under the
    CLI's handlers) stops the workers, writes the summary of what finished and
    is re-raised.
    """
    if scheduler is not None and dask_local:
        raise BatchError("trenchplan batch: give --scheduler or --dask-local, not both")
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise BatchError(f"trenchplan batch: --workers = {workers}: allowed integers in [1, {MAX_WORKERS}]")
    if timeout is not None and not (timeout > 0 and math.isfinite(timeout)):
        raise BatchError(f"trenchplan batch: --timeout = {timeout:g}: allowed (0, inf) s")
    if (scheduler is not None or dask_local) and not dask_available():
        raise BatchError("trenchplan batch: --scheduler / --dask-local need dask[distributed]: "
                         "pip install 'trenchplan[dask]'")
    if scheduler is not None:
        check_scheduler(scheduler)  # before anything is written (the sweep points' spec.yaml)
    out = check_output_dir(out_dir)
    jobs = collect(inputs, out)
    if not jobs:
        raise BatchError("trenchplan batch: no spec to solve")
    with run_lock(out):
        records: dict[str, dict] = {}
        todo: list[Job] = []
        for job in jobs:
            rec = None if force else read_record(job)
            if rec is not None:
                records[job.name] = rec
            else:
                todo.append(job)
        skipped = len(records)
        clear_stale_attempts(jobs)
        n_workers = min(workers or os.cpu_count() or 1, max(len(todo), 1))  # no idle workers
        show = sys.stderr.isatty() if progress is None else progress
        bar = tqdm(total=len(jobs), initial=skipped, disable=not show, unit="problem", file=sys.stderr,
                   dynamic_ncols=True)

        def done(rec: dict) -> None:
            records[rec["name"]] = rec
            bar.update(1)
            if show and rec["status"] != "success":
                bar.write(f"{rec['name']}: {rec['status']} -- {rec['message']}", file=sys.stderr)

        interrupted = False
        try:
            if todo and (scheduler is not None or dask_local):
                owned = False
                try:
                    with dask_client(scheduler, workers=n_workers) as (client, owned):
                        run_dask(todo, done, client, owned=owned, timeout=timeout, plots=plots, warm_start=warm_start)
                finally:
                    if owned:  # its workers are closed: the staging folders of those ended on a timeout go too
                        clear_stale_attempts(todo)
            elif todo:
                run_local(todo, done, workers=n_workers, timeout=timeout, plots=plots, warm_start=warm_start,
                          max_tasks=max_tasks)
        except (KeyboardInterrupt, Interrupted):
            interrupted = True
            raise
        finally:
            bar.close()
            ordered = [records[j.name] for j in jobs if j.name in records]
            paths = write_summary(ordered, out, plots=summary_plots)
            report = BatchReport(ordered, skipped, paths, interrupted)
        return report


def summary_csv(records: list[dict]) -> str:
    """CSV text of the records: :data:`COLUMNS` then one column per sweep grid path (empty: not a value)."""
    grid: list[str] = []
    for r in records:
        grid += [k for k in r.get("values", {}) if k not in grid]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*COLUMNS[:2], *grid, *COLUMNS[2:]])
    for r in records:
        row = [_cell(r.get(c)) for c in COLUMNS]
        w.writerow([*row[:2], *[_cell(r.get("values", {}).get(k)) for k in grid], *row[2:]])
    return buf.getvalue()


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def write_summary(records: list[dict], out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """``DIR/summary.csv`` and (``plots``) the summary PNGs; their paths by name."""
    out = Path(out_dir)
    paths = {SUMMARY_CSV: atomic_write_text(out / SUMMARY_CSV, summary_csv(records))}
    if plots and records:
        paths.update(write_summary_plots(records, out))
    return paths


__all__ = ["Job", "BatchError", "BatchReport", "collect", "cached_solve", "solve_job", "run_local", "run_dask", "Lanes",
           "dask_client", "dask_available", "run_batch", "read_record", "result_record", "failure_record",
           "summary_csv", "write_summary", "solve_spec", "set_aside", "clear_stale_attempts", "RECORD", "SUMMARY_CSV", "PREVIOUS", "COLUMNS",
           "UNFINISHED"]
