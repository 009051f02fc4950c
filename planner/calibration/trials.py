"""Measured single-wheel trials: the CSV columns and their reading (one-line errors).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass

import numpy as np

from dynamics.params import DEG
from planner.errors import CalibrationInputError
from planner.io import read_input_text


#: Columns of a trials file (see data/wheel_testbed_trials.csv for their meaning).
TRIAL_COLUMNS = ("slip_angle_deg", "slip_ratio", "load_N", "Fx_N", "Fy_N", "sinkage_mm")



@dataclass(frozen=True)
class Trials:
    """Measured steady-state single-wheel trials, SI (angles rad, sinkage m of the grouser tips)."""

    slip_angle: np.ndarray
    slip_ratio: np.ndarray
    load: np.ndarray
    Fx: np.ndarray
    Fy: np.ndarray
    sinkage: np.ndarray
    #: Measured trench depth [m] per trial (NaN where not measured), or None: no depths (a trials file has none).
    depth: np.ndarray | None = None
    header: str = ""
    source: str = ""

    def __len__(self) -> int:
        return int(self.load.size)

    def subset(self, mask: np.ndarray) -> "Trials":
        keys = ("slip_angle", "slip_ratio", "load", "Fx", "Fy", "sinkage")
        depth = None if self.depth is None else self.depth[mask]
        return Trials(**{k: getattr(self, k)[mask] for k in keys}, depth=depth, header=self.header,
                      source=self.source)

    @property
    def slip_angle_deg(self) -> np.ndarray:
        return np.round(self.slip_angle / DEG, 6)



def load_trials(path: str) -> Trials:
    """Read a trials CSV (``#`` header lines, then the columns :data:`TRIAL_COLUMNS`)."""
    lines = read_input_text(path, "trials").splitlines()  # a regular file of bounded size, or one line
    header = "\n".join(ln for ln in lines if ln.startswith("#"))
    body = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    rows = list(csv.reader(body))
    if not rows or tuple(c.strip() for c in rows[0]) != TRIAL_COLUMNS:
        raise CalibrationInputError(f"trials = '{path}': first data line must be the columns "
                                    f"{','.join(TRIAL_COLUMNS)}")
    values = []
    for i, row in enumerate(rows[1:], start=2):
        try:
            v = [float(x) for x in row]
        except ValueError:
            raise CalibrationInputError(f"trials = '{path}': data row {i - 1} is not numeric") from None
        if len(v) != len(TRIAL_COLUMNS) or not all(map(math.isfinite, v)):
            raise CalibrationInputError(f"trials = '{path}': data row {i - 1} needs {len(TRIAL_COLUMNS)} "
                                        "finite numbers")
        values.append(v)
    if not values:
        raise CalibrationInputError(f"trials = '{path}' holds no trials")
    a = np.array(values)
    checks = (("slip_angle_deg", 0, -90, 90), ("slip_ratio", 1, -1, 0.999), ("load_N", 2, 1e-6, 1e5),
              ("sinkage_mm", 5, 0, 1e3))
    for name, j, lo, hi in checks:
        bad = (a[:, j] < lo) | (a[:, j] > hi)
        if bad.any():
            raise CalibrationInputError(f"trials.{name} = {a[bad, j][0]:g} is out of range: allowed [{lo:g}, {hi:g}]")
    return Trials(slip_angle=a[:, 0] * DEG, slip_ratio=a[:, 1], load=a[:, 2], Fx=a[:, 3], Fy=a[:, 4],
                  sinkage=a[:, 5] * 1e-3, header=header, source=path)


__all__ = ["TRIAL_COLUMNS", "Trials", "load_trials", "CalibrationInputError"]
