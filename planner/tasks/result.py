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
               "problem": self.problem, "passes": [p.to_dict() for p in self.passes], "totals": self.totals,
               "site": self.site}
        if self.kind == "cable_burial":
            out["cable"] = self.task_block
        else:
            out.update(self.task_block)
        return _jsonable(out)


def write_task_result(result: TaskResult, out_dir: str | Path, *, plots: bool = False) -> dict[str, Path]:
    """``terrain.npz``, (``plots``) the PNGs, ``result.json`` last.

    ``terrain.npz`` holds x (nx,), y (ny,), z and z0 (nx, ny) [m], the height map after
    each working pass as ``snapshot_z`` (k, nx, ny) [m] with its ``snapshot_labels`` (k,), so
    that :func:`read_task_result` gives back everything the figures draw.

    As :func:`planner.output.write_result`: an older result.json is removed first and the new
    one written after everything else, so a folder interrupted mid-way has none.
    """
    out = Path(out_dir)
    remove_file(out / RESULT_JSON)

    def npz(f):
        labels = np.array([label for label, _ in result.snapshots], dtype=str)
        snaps = np.array([z for _, z in result.snapshots], float).reshape(len(labels), *np.shape(result.z))
        np.savez(f, x=result.x, y=result.y, z=result.z, z0=result.z0, snapshot_z=snaps, snapshot_labels=labels)

    paths = {TERRAIN_NPZ: atomic_write(out / TERRAIN_NPZ, npz, mode="wb")}
    if plots:
        from planner.tasks.plots import write_task_plots

        paths.update(write_task_plots(result, out))
    return {RESULT_JSON: atomic_write_json(out / RESULT_JSON, result.to_dict()), **paths}


_RESULT_KEYS = ("name", "task", "status", "message", "problem", "passes", "totals", "site")


def is_task_result_data(data) -> bool:
    """True for the JSON of a task's result.json (a ``task`` name and its ``passes``)."""
    return isinstance(data, dict) and isinstance(data.get("task"), str) and "passes" in data


def task_result_from_files(data: dict, json_path: str | Path) -> TaskResult:
    """A :class:`TaskResult` from the parsed result.json ``data`` and the ``terrain.npz`` beside ``json_path``.

    Raises :class:`planner.output.ResultFileError` (one line, exit 2) if the terrain file is
    missing or unreadable, or the JSON lacks what a task result holds.
    """
    from planner.output import ResultFileError
    from planner.tasks.work import PassRecord

    npz_path = Path(json_path).parent / TERRAIN_NPZ
    try:
        with np.load(npz_path, allow_pickle=False) as t:
            terrain = {k: np.asarray(t[k]) for k in t.files}
    except FileNotFoundError:
        raise ResultFileError(f"{json_path}: a task result needs its {TERRAIN_NPZ} beside it ({npz_path} is "
                              f"missing)") from None
    except (OSError, ValueError) as exc:
        raise ResultFileError(f"{npz_path}: not a terrain file ({exc.__class__.__name__})") from None
    try:
        x, y, z, z0 = (terrain[k] for k in ("x", "y", "z", "z0"))
        if z.shape != (len(x), len(y)) or z0.shape != z.shape or len(x) < 2 or len(y) < 2:
            raise ValueError(f"z {z.shape}, z0 {z0.shape} against x ({len(x)},), y ({len(y)},)")
        labels = [str(v) for v in terrain.get("snapshot_labels", np.zeros(0, str))]
        snaps = terrain.get("snapshot_z", np.zeros((0,) + z.shape))
        site = data.get("site") or {"x_range": [float(x[0]), float(x[-1])], "y_range": [float(y[0]), float(y[-1])]}
        passes = [PassRecord.from_dict(p) for p in data["passes"]]
        block = data.get("cable", {}) if data["task"] == "cable_burial" else \
            {k: v for k, v in data.items() if k not in _RESULT_KEYS}  # to_dict puts a ramp's block on top
        return TaskResult(str(data.get("name", "")), data["task"], str(data["status"]), str(data.get("message", "")),
                          dict(data.get("problem", {})), passes, dict(data.get("totals", {})), block,
                          x=x, y=y, z=z, z0=z0, site=site, snapshots=list(zip(labels, snaps)))
    except (KeyError, TypeError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise ResultFileError(f"{json_path}: not a complete task result ({msg})") from None


__all__ = ["TaskResult", "TASK_STATUSES", "RESULT_JSON", "TERRAIN_NPZ", "write_task_result",
           "is_task_result_data", "task_result_from_files"]
