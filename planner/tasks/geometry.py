"""Sampling along a pass: the rover's poses every :data:`LEAD_STEP`, the surface across its line.
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.paths import right_normals
from dynamics.terrain import HeightMap, evaluate_height


#: Step [m] of the lead-in / lead-out search and of the footprint check along a pass.
LEAD_STEP = 0.01



def along_poses(poses: np.ndarray):
    """(k, f, x, y, heading) every LEAD_STEP along centre poses (N, 3): segment k, fraction f in [0, 1].

    The heading turns the short way between neighbouring poses (headings from
    arctan2 jump by 2 pi where a path runs along -x; a plain linear blend would
    sweep the rover through a half turn between two stations 1 cm apart).
    """
    for k, (a, b) in enumerate(zip(poses[:-1], poses[1:])):
        n = max(1, math.ceil(np.linalg.norm(b[:2] - a[:2]) / LEAD_STEP))
        turn = math.remainder(b[2] - a[2], 2 * math.pi)
        for i in range(n + 1):
            f = i / n
            x, y = a[:2] + (b[:2] - a[:2]) * f
            yield k, f, float(x), float(y), float(a[2] + turn * f)



def across(height_map: HeightMap, path, half_width: float, reduce: str, n: int = 9) -> np.ndarray:
    """Surface [m] at each vertex reduced (min / max / mean) over ``n`` points across it within +-half_width."""
    p = np.asarray(path, dtype=float)
    nr = right_normals(p)
    d = np.linspace(-half_width, half_width, n)
    pts = p[:, None, :] + d[None, :, None] * nr[:, None, :]
    z = evaluate_height(height_map, pts[..., 0], pts[..., 1])
    return getattr(np, reduce)(z, axis=1)


__all__ = ["LEAD_STEP", "along_poses", "across"]
