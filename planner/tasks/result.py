"""The outcome of a task as plain data (its files: :mod:`planner.tasks.files`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
               "problem": self.problem, "passes": [p.to_dict() for p in self.passes], "totals": self.totals,
               "site": self.site}
        if self.kind == "cable_burial":
            out["cable"] = self.task_block
        else:
            out.update(self.task_block)
        return _jsonable(out)


def is_task_result_data(data) -> bool:
    """True for the JSON of a task's result.json (a ``task`` name and its ``passes``)."""
    return isinstance(data, dict) and isinstance(data.get("task"), str) and "passes" in data


__all__ = ["TaskResult", "TASK_STATUSES", "RESULT_JSON", "TERRAIN_NPZ", "is_task_result_data"]
