"""The Dask backend: the same lanes on ``dask.distributed`` workers, one problem in flight per worker thread.

The spec files and the output folder must be at the same paths on the workers (a shared
file system); a problem runs as an attempt with a token file (:mod:`planner.batch.folders`),
so that a worker finishing after its timeout was recorded discards its result. Optional:
``distributed`` is imported only when a Dask run is asked for.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import socket
import time
import uuid
from pathlib import Path
from typing import Callable

from planner.batch.folders import ATTEMPT_PREFIX, take_token, set_aside
from planner.batch.jobs import Lanes
from planner.batch.records import Job, one_line, recorded, write_record, failure_record
from planner.batch.worker import single_threaded_children, timeout_message, solve_job, warm_worker
from planner.errors import BatchError
from planner.log import level as log_level


def dask_available() -> bool:
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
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
                         f"tcp://HOST:PORT ({one_line(exc)})") from None
    if protocol not in ("tcp", "tls"):
        return  # inproc:// and other transports: left to the client
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise BatchError(f"trenchplan batch: --scheduler {scheduler}: cannot connect ({one_line(exc)})") from None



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
        with single_threaded_children(), dask.config.set({"distributed.worker.profile.enabled": False}):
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
        raise BatchError(f"trenchplan batch: --scheduler {scheduler}: cannot connect ({one_line(exc)})") from None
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
                    error = one_line(exc)
                if take_token(token(job)):  # its worker did not commit: nothing of it is in the folder
                    rec = write_record(failure_record(job, "error", error or "the worker did not write its files"), job)
                elif error is not None:  # the worker committed: keep the record it wrote
                    rec = recorded(job) or write_record(failure_record(job, "error", error), job)
                done(rec)
                free.append(lane)
            now = time.monotonic()
            late = [f for f, (_, _, t) in active.items() if timeout is not None and now - t > timeout]
            if late:
                running = client.processing() if owned else {}
                hosts = []
                for fut in late:
                    lane, job, _ = active.pop(fut)
                    if not take_token(token(job)):
                        active[fut] = (lane, job, math.inf)  # it finished first and is committing: wait for it
                        continue
                    fut.cancel()
                    done(write_record(failure_record(job, "timeout", timeout_message(timeout)), job))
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
            take_token(token(job))  # its worker, if it goes on, discards its result: the folder stays as it is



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


__all__ = ["dask_available", "check_scheduler", "dask_client", "run_dask"]
