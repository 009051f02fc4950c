"""The worker side of a batch: one problem solved in this process, its files and its record written.

:func:`solve_job` is what a worker runs (a local pool's process or a Dask worker): the call
``trenchplan solve`` makes (:func:`planner.run.solve_file`), with one built
:class:`planner.schedule.ScheduleSolver` per structure kept per thread (:func:`cached_solve`).
Only plain strings cross the process boundary, so every worker builds its own CasADi objects.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import replace
from pathlib import Path

from planner import run
from planner.batch.folders import ATTEMPT_PREFIX, STAGE_SUFFIX, commit_stage, take_token
from planner.batch.records import RECORD, Job, one_line, write_record, failure_record, result_record
from planner.interrupts import check as check_interrupt, deferred
from planner.io import remove_file
from planner.log import worker_to_stderr
from planner.schedule import ScheduleSolver, structure_key
from planner.tasks.result import TaskResult


#: Built solvers kept per worker thread (least recently used dropped first).
MAX_CACHED_SOLVERS = 32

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



def solve_job(job: Job, plots: bool = False, warm_start: bool = False, attempt: str = "") -> dict:
    """Solve one problem in this process, write its files and its record; return the record.

    Never raises for a problem's own failure: it is recorded as ``error`` with one line.

    ``attempt`` (a Dask worker, which can finish after its timeout is recorded) is the
    path of the attempt's token file, made by the client: the files are written into
    a staging folder beside ``job.out`` and moved into place only by the one of
    worker and client that removes the token first (:func:`commit_stage`); a worker
    that loses (the client recorded a timeout or was interrupted meanwhile)
    discards its files and leaves the folder alone.
    """
    os.environ["OMP_NUM_THREADS"] = "1"  # for libraries loaded from here on (spawned workers inherit it)
    if attempt:
        return _solve_staged(job, plots, warm_start, Path(attempt))
    remove_file(Path(job.out) / RECORD)  # an old record must not vouch for files about to be replaced
    return write_record(_solve_record(job, plots, warm_start), job)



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
            rec = failure_record(job, "error", one_line(exc))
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
        if not take_token(token):
            return _discarded(job)
        return commit_stage(rec, job, stage)
    finally:
        shutil.rmtree(stage, ignore_errors=True)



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



@contextlib.contextmanager
def single_threaded_children():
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



def timeout_message(timeout: float) -> str:
    return f"stopped after the per-problem timeout of {timeout:g} s"


__all__ = ["MAX_CACHED_SOLVERS", "cached_solve", "warm_worker", "solve_job", "solve_spec",
           "single_threaded_children", "timeout_message"]
