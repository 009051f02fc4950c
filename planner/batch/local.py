"""The local backend: one spawned :mod:`pebble` worker process per lane, a problem over its timeout ended.

A running IPOPT call cannot be interrupted, so a problem over ``timeout`` is stopped by
ending its worker process, and a fresh one takes the lane's next problem.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import signal
from typing import Callable

from pebble import ProcessExpired, ProcessPool
from pebble.common import process_exit

from planner.batch.folders import attempt_files, remove_entries, set_aside
from planner.batch.jobs import Lanes
from planner.batch.records import Job, one_line, recorded, write_record, failure_record
from planner.batch.worker import single_threaded_children, timeout_message, solve_job, warm_worker
from planner.interrupts import Interrupted, handle_interrupts
from planner.log import level as log_level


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
    rec = recorded(job)
    if rec is not None and rec.get("name") == job.name and rec.get("sha") == job.sha:
        return rec
    remove_entries(attempt_files(job))
    return write_record(failure_record(job, status, message), job)



def run_local(jobs: list[Job], done: Callable[[dict], None], *, workers: int, timeout: float | None,
              plots: bool, warm_start: bool, max_tasks: int = 0) -> None:
    """Run ``jobs`` on ``workers`` spawned worker processes, one :class:`Lanes` lane each; ``done(record)`` as each ends.

    Each worker is a one-process :class:`pebble.ProcessPool` (it ends the process
    of a problem over ``timeout`` and starts a new one). ``max_tasks`` > 0
    replaces a worker after that many problems (1 = a fresh process per problem,
    the benchmark's "no reuse" baseline).
    """
    ctx = multiprocessing.get_context("spawn")
    with single_threaded_children():
        pools = [ProcessPool(max_workers=1, max_tasks=max_tasks, initializer=warm_worker, initargs=(log_level(),),
                             context=ctx)
                 for _ in range(workers)]
    lanes = Lanes(jobs, workers)
    active: dict = {}  # future -> (lane, job)

    def submit(lane: int) -> None:
        job = lanes.next(lane)
        if job is not None:
            set_aside(job)
            with single_threaded_children():  # a replaced worker process inherits it too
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
                    rec = _ended(job, "timeout", timeout_message(timeout))
                except ProcessExpired as exc:
                    rec = _ended(job, "error", f"worker process died (exit code {exc.exitcode})")
                except Exception as exc:  # noqa: BLE001 - e.g. a job that cannot be sent to the worker
                    rec = _ended(job, "error", one_line(exc))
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


__all__ = ["in_pool_worker", "run_local"]
