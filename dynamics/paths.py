"""Plan-view paths: polylines in the (x, y) plane [m] and the rover poses along them.

A pose is ``(x, y, heading)`` with the heading [rad] counter-clockwise from +x; a
wheel's lateral offset is positive to the right of travel (:mod:`dynamics.rover`).
Plain numpy geometry: the working passes (:mod:`dynamics.multipass`) and the task
planner (:mod:`planner.tasks`) lay out their lines with it.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Rover
from .rover import WHEEL_POSITIONS, wheel_x, wheel_y


def _unit(heading):
    """Forward (cos, sin) and right-of-travel (sin, -cos) unit vectors of headings [rad]."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([c, s], axis=-1), np.stack([s, -c], axis=-1)


def path_headings(path_xy) -> np.ndarray:
    """Heading [rad] of a polyline at each vertex: the tangent of the neighbouring vertices (central)."""
    p = np.asarray(path_xy, dtype=float)
    d = np.gradient(p, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def wheel_poses(rover: Rover, centre_poses) -> dict[str, np.ndarray]:
    """Position -> (N, 2) wheel-contact points [m] of a rover at ``centre_poses`` (N, 3) [x, y, heading]."""
    c = np.asarray(centre_poses, dtype=float)
    fwd, right = _unit(c[:, 2])
    return {p: c[:, :2] + wheel_x(rover, p) * fwd + wheel_y(rover, p) * right for p in WHEEL_POSITIONS}


def centre_poses_for(rover: Rover, position: str, wheel_path) -> np.ndarray:
    """Rover centre poses (N, 3) [x, y, heading] that put wheel ``position`` on ``wheel_path`` (N, 2) [m].

    The heading is the path's tangent (:func:`path_headings`): the rover travels
    along the path, the trenching wheel's slip angle turns the wheel, not the body.
    """
    p = np.asarray(wheel_path, dtype=float)
    heading = path_headings(p)
    fwd, right = _unit(heading)
    xy = p - wheel_x(rover, position) * fwd - wheel_y(rover, position) * right
    return np.column_stack([xy, heading])


def resample(path, spacing: float) -> np.ndarray:
    """The polyline's vertices with every segment split into pieces of at most ``spacing`` [m]."""
    p = np.asarray(path, dtype=float)
    out = [p[0]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, math.ceil(np.linalg.norm(b - a) / spacing - 1e-9))
        out.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
    return np.array(out)


def extend(path, distance: float) -> np.ndarray:
    """The polyline with both ends prolonged straight by ``distance`` [m] (new end vertices)."""
    p = np.asarray(path, dtype=float)
    u0 = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    u1 = (p[-1] - p[-2]) / np.linalg.norm(p[-1] - p[-2])
    return np.vstack([p[0] - distance * u0, p, p[-1] + distance * u1])


def right_normals(path) -> np.ndarray:
    """Unit vectors (N, 2) to the right of travel at each vertex (from :func:`path_headings`)."""
    h = path_headings(path)
    return np.column_stack([np.sin(h), -np.cos(h)])


def offset(path, distance) -> np.ndarray:
    """The polyline moved ``distance`` [m] to the right of travel (left if negative), vertex by vertex.

    ``distance``: one distance, or one per vertex (N,).
    """
    p, d = np.asarray(path, dtype=float), np.asarray(distance, dtype=float)
    return p + (d[:, None] if d.ndim else d) * right_normals(p)


def arc_lengths(path) -> np.ndarray:
    """Distance [m] along the polyline from its first vertex to each vertex (N,)."""
    p = np.asarray(path, dtype=float)
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])


__all__ = ["path_headings", "wheel_poses", "centre_poses_for", "resample", "extend", "right_normals", "offset",
           "arc_lengths"]
