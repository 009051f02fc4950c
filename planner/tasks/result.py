"""The outcome of a task as plain data, and its files: result.json and terrain.npz (atomic writes)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.io import atomic_write, atomic_write_json, remove_file
from planner.result import _jsonable  # one JSON conversion for results of both kinds

RESULT_JSON = "result.json"
TERRAIN_NPZ = "terrain.npz"

#: Statuses of a task (those of a single-pass solve; "success" when the task's goal is verified on the terrain).
TASK_STATUSES = ("success", "infeasible", "not-converged", "verification-failed")


@dataclass
class TaskResult:
    """A task's status, message, parsed problem, passes in order, totals, task block and terrain (SI)."""

    name: str
    kind: str
    status: str
    message: str
    problem: dict
    passes: list
    totals: dict
    task_block: dict
    x: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    y: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    z: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    z0: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    site: dict = field(default_factory=dict)
    snapshots: list = field(default_factory=list, repr=False)  # (label, z) after each working pass

    @property
    def success(self) -> bool:
        return self.status == "success"

    def summary_line(self) -> str:
        """One line for the terminal: name, status, why, the planning time by part."""
        t = self.totals.get("planning_time", {})
        parts = ", ".join(f"{k} {v:.1f} s" for k, v in t.items())
        return f"{self.name}: {self.status} -- {self.message}" + (f" [planning: {parts}]" if parts else "")

    def to_dict(self) -> dict:
        """The JSON of result.json: status, message, problem, passes, totals and ``cable`` or ``footprint``...."""
        out = {"name": self.name, "task": self.kind, "status": self.status, "message": self.message,
               "problem": self.problem, "passes": [p.to_dict() for p in self.passes], "totals": self.totals}
        if self.kind == "cable_burial":
            out["cable"] = self.task_block
        else:
            out.update(self.task_block)
        return _jsonable(out)


def write_task_result(result: TaskResult, out_dir: str | Path, *, plots: bool = False) -> dict[str, Path]:
    """``terrain.npz`` (x (nx,), y (ny,), z, z0 (nx, ny) [m]), (``plots``) the PNGs, ``result.json`` last.

    As :func:`planner.output.write_result`: an older result.json is removed first and the new
    one written after everything else, so a folder interrupted mid-way has none.
    """
    out = Path(out_dir)
    remove_file(out / RESULT_JSON)

    def npz(f):
        np.savez(f, x=result.x, y=result.y, z=result.z, z0=result.z0)

    paths = {TERRAIN_NPZ: atomic_write(out / TERRAIN_NPZ, npz, mode="wb")}
    if plots:
        from planner.tasks.plots import write_task_plots

        paths.update(write_task_plots(result, out))
    return {RESULT_JSON: atomic_write_json(out / RESULT_JSON, result.to_dict()), **paths}


__all__ = ["TaskResult", "TASK_STATUSES", "RESULT_JSON", "TERRAIN_NPZ", "write_task_result"]
