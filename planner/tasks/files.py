"""A task's files: ``result.json`` and ``terrain.npz``, written atomically and read back."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from planner.errors import ResultFileError
from planner.io import atomic_write, atomic_write_json, open_input, remove_file
from planner.tasks.plots import write_task_plots
from planner.tasks.result import RESULT_JSON, TERRAIN_NPZ, TaskResult
from planner.tasks.records import PassRecord

#: The top-level keys of a task's result.json that are not its task block (a ramp's block sits beside them).
_RESULT_KEYS = ("name", "task", "status", "message", "problem", "passes", "totals", "site")


def write_task_result(result: TaskResult, out_dir: str | Path, *, plots: bool = False) -> dict[str, Path]:
    """``terrain.npz``, (``plots``) the PNGs, ``result.json`` last.

    ``terrain.npz`` holds x (nx,), y (ny,), z and z0 (nx, ny) [m], the height map after
    each working pass as ``snapshot_z`` (k, nx, ny) [m] with its ``snapshot_labels`` (k,), so
    that :func:`task_result_from_files` gives back everything the figures draw.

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
        paths.update(write_task_plots(result, out))
    return {RESULT_JSON: atomic_write_json(out / RESULT_JSON, result.to_dict()), **paths}


def task_result_from_files(data: dict, json_path: str | Path) -> TaskResult:
    """A :class:`TaskResult` from the parsed result.json ``data`` and the ``terrain.npz`` beside ``json_path``.

    Raises :class:`planner.errors.ResultFileError` (one line, exit 2) if the terrain file is
    missing or unreadable, or the JSON lacks what a task result holds.
    """
    npz_path = Path(json_path).parent / TERRAIN_NPZ
    if not os.path.lexists(npz_path):
        raise ResultFileError(f"{json_path}: a task result needs its {TERRAIN_NPZ} beside it ({npz_path} is "
                              f"missing)")
    f = open_input(npz_path, "terrain")  # a regular file of bounded size, or one line
    try:
        with f, np.load(f, allow_pickle=False) as t:
            terrain = {k: np.asarray(t[k]) for k in t.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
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


__all__ = ["write_task_result", "task_result_from_files"]
