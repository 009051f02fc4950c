""":func:`run_batch`: every problem of the inputs solved into ``DIR``, on a local pool or on Dask."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Iterable

from tqdm import tqdm

from planner.batch.dask_cluster import check_scheduler, dask_available, dask_client, run_dask
from planner.batch.folders import clear_stale_attempts, run_lock
from planner.batch.jobs import collect
from planner.batch.local import run_local
from planner.batch.records import Job, read_record
from planner.batch.report import BatchReport, write_summary
from planner.errors import BatchError
from planner.interrupts import Interrupted
from planner.io import check_output_dir


#: Most worker processes (or LocalCluster workers) a batch starts: far above the cores of any one machine,
#: low enough that a mistyped --workers cannot set up a million process pools.
MAX_WORKERS = 256



def run_batch(inputs: Iterable[str | Path], out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, dask_local: bool = False, timeout: float | None = None,
              force: bool = False, plots: bool = False, warm_start: bool = False, progress: bool | None = None,
              summary_plots: bool = True, max_tasks: int = 0) -> BatchReport:
    """Solve every problem of ``inputs`` into ``out_dir`` (docs/batch.md); the library call of ``trenchplan batch``.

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


__all__ = ["MAX_WORKERS", "run_batch"]
