"""Batch solving: many specs and sweeps on a local process pool, or on Dask distributed.

    from planner.batch import run_batch
    report = run_batch(["problems/sweeps/toyoura-depths.yaml"], "out/sweep", workers=2)
    report.summary_line(), report.records, report.paths      # DIR/<name>/..., DIR/summary.csv, PNGs

Each problem is what ``trenchplan solve`` writes into ``DIR/<name>/`` plus its record
``batch.json``, written last; a rerun skips the problems finished for the same spec text.
Modules, one job each: :mod:`.sweep` (sweep files), :mod:`.jobs` (the problems and their lanes),
:mod:`.worker` (a problem solved in a worker, the solver cache), :mod:`.records`, :mod:`.folders`
(earlier answers set aside, attempts, the lock), :mod:`.local` (the pebble pool),
:mod:`.dask_cluster` (Dask), :mod:`.report` and :mod:`.plots` (summary.csv and its PNGs),
:mod:`.runner` (:func:`run_batch`). Behaviour and protocol: docs/batch.md.
"""

from planner.batch.dask_cluster import dask_available, dask_client, run_dask
from planner.batch.folders import PREVIOUS, clear_stale_attempts, set_aside
from planner.batch.jobs import Lanes, collect
from planner.batch.local import run_local
from planner.batch.records import RECORD, UNFINISHED, Job, failure_record, read_record, result_record
from planner.batch.report import COLUMNS, SUMMARY_CSV, BatchReport, summary_csv, write_summary
from planner.batch.runner import MAX_WORKERS, run_batch
from planner.batch.worker import cached_solve, solve_job, solve_spec
from planner.errors import BatchError

__all__ = ["Job", "BatchError", "BatchReport", "collect", "cached_solve", "solve_job", "run_local",
           "run_dask", "Lanes", "dask_client", "dask_available", "run_batch", "read_record",
           "result_record", "failure_record", "summary_csv", "write_summary", "solve_spec", "set_aside",
           "clear_stale_attempts", "RECORD", "SUMMARY_CSV", "PREVIOUS", "COLUMNS", "UNFINISHED",
           "MAX_WORKERS"]
