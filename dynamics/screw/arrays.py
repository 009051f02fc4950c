"""Evaluating a screw model's casadi.Function on numpy inputs broadcast together (shared by the rover and the drill)."""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np


def broadcast_inputs(values, names, check: Callable[..., None]) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """(shape, flat arrays) of ``values`` broadcast together; ``check(**{name: v})`` on each one's extremes.

    The first non-finite value of an input, else its minimum and maximum, is
    what ``check`` sees (a one-line :class:`dynamics.errors.ParameterError`).
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in values))
    flat = [a.ravel() for a in arrays]
    for name, a in zip(names, flat):
        if not a.size:
            continue
        bad = a[~np.isfinite(a)]
        for v in ([float(bad[0])] if bad.size else [float(a.min()), float(a.max())]):
            check(**{name: v})
    return arrays[0].shape, flat


def map_outputs(f: ca.Function, shape, flat, outputs) -> dict:
    """f mapped over the flat inputs: dict of arrays of ``shape``, keys ``outputs``."""
    n = int(np.prod(shape))
    if n == 0:
        return {k: np.zeros(shape) for k in outputs}
    res = f.map(n)(*(a.reshape(1, n) for a in flat))
    return {k: np.asarray(v).reshape(shape) for k, v in zip(outputs, res)}
