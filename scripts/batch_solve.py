"""Batch-solve specs, folders and sweeps from other tools: a thin wrapper of ``trenchplan batch``.

    python scripts/batch_solve.py problems/sweeps/toyoura-depths.yaml --out out/toyoura-depths [--workers 2]
    python scripts/batch_solve.py problems/ --out out/all --dask-local

The arguments are those of ``trenchplan batch`` (planner.commands.batch); from
Python, call :func:`planner.batch.run_batch` directly.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner.cli import main  # noqa: E402

if __name__ == "__main__":  # the guard matters: the worker processes are spawned
    sys.exit(main(["batch", *sys.argv[1:]]))
