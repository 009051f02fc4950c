"""Terrain height map on a regular grid, and carving a trench cross-section along a path.

Frame (SI, metres): x, y horizontal, z up; a :class:`HeightMap` holds the surface
height ``z[i, j]`` [m] at the node ``(x0 + i spacing, y0 + j spacing)`` (numpy
``indexing="ij"``: first index along x). Between nodes the surface is the
bilinear interpolant: C0 everywhere, smooth inside each cell, with kinks on
the grid lines (no smooth variant: the kinks are where the data has them).

:func:`apply_cross_section` adds a trench cross-section (the ``dz`` of
:mod:`dynamics.trench`: relative to the undisturbed surface, lateral ``y``
positive to the right of the direction of travel) perpendicular to a polyline
path, so the single-pass model of Pavlov & Johnson (ICRA 2019, Sec. II-B,
Fig. 5) can be chained along a route (multi-pass planning).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .branching import EXACT
from .errors import ParameterError, check_range


def _hat(t):
    """Linear B-spline max(1 - |t|, 0): the bilinear weights are products of two of these."""
    return EXACT.relu(1 - EXACT.abs(t, 1.0), 1.0)


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.number)) and not isinstance(v, bool)


@dataclass(frozen=True, eq=False)
class HeightMap:
    """Surface heights z [m] on a regular grid; read-only (``z`` is copied and frozen).

    Parameters
    ----------
    x0, y0 : float
        Position [m] of node ``z[0, 0]``.
    spacing : float
        Grid spacing [m] along x and y, > 0.
    z : array-like, shape (nx, ny), nx, ny >= 2
        Heights [m], z up; ``z[i, j]`` at ``(x0 + i spacing, y0 + j spacing)``.
    """

    x0: float
    y0: float
    spacing: float
    z: np.ndarray = field(repr=False)

    def __post_init__(self):
        check_range("spacing", self.spacing, 0, None, lo_open=True, unit="m")
        check_range("x0", self.x0, unit="m")
        check_range("y0", self.y0, unit="m")
        z = np.array(self.z, dtype=float)  # a copy: the caller's array stays theirs
        if z.ndim != 2:
            raise ParameterError("z.ndim", z.ndim, "2 (nx, ny)")
        for axis, n in zip("xy", z.shape):
            check_range(f"z.shape n{axis}", n, 2, None)
        if not np.all(np.isfinite(z)):
            raise ParameterError("z", float(z[~np.isfinite(z)][0]), "finite values", "m")
        z.setflags(write=False)
        object.__setattr__(self, "z", z)

    @staticmethod
    def flat(x_range: tuple[float, float], y_range: tuple[float, float], spacing: float,
             height: float = 0.0) -> "HeightMap":
        """A level map of ``height`` [m] covering at least ``x_range`` x ``y_range`` [m]."""
        n = [int(np.ceil((hi - lo) / spacing - 1e-9)) + 1 for lo, hi in (x_range, y_range)]
        return HeightMap(x_range[0], y_range[0], spacing, np.full(n, float(height)))

    @property
    def x_nodes(self) -> np.ndarray:
        """Node x coordinates [m], shape (nx,)."""
        return self.x0 + self.spacing * np.arange(self.z.shape[0])

    @property
    def y_nodes(self) -> np.ndarray:
        """Node y coordinates [m], shape (ny,)."""
        return self.y0 + self.spacing * np.arange(self.z.shape[1])

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max)) [m] of the map."""
        return ((self.x0, float(self.x_nodes[-1])), (self.y0, float(self.y_nodes[-1])))

    def check_inside(self, x: float, y: float) -> None:
        """Raise :class:`ParameterError` naming x or y and the map's range if (x, y) is off the map."""
        (xl, xh), (yl, yh) = self.bounds
        check_range("x", x, xl, xh, unit="m")
        check_range("y", y, yl, yh, unit="m")

    @functools.cached_property
    def _z_dm(self) -> ca.DM:
        return ca.DM(self.z)

    def height(self, x, y):
        """Surface height z [m] at (x, y) [m], bilinear; floats give a float, casadi SX/MX an expression.

        z(x, y) = hx^T Z hy with hx_i = hat((x - x_i) / spacing), hy_j likewise: the
        tensor-product linear interpolant, written once for numbers and symbols.
        Numeric queries off the map raise :class:`ParameterError`; symbolic ones are
        not checked and fade to 0 within one spacing outside the map, so an NLP must
        bound x, y to :attr:`bounds`. Cost: nx + ny hats and an nx x ny product.
        """
        numeric = _is_number(x) and _is_number(y)
        if numeric:
            x, y = float(x), float(y)  # numpy scalars would turn the DM arithmetic into numpy's
            self.check_inside(x, y)
        hx = _hat((x - ca.DM(self.x_nodes)) / self.spacing)
        hy = _hat((y - ca.DM(self.y_nodes)) / self.spacing)
        z = ca.mtimes(ca.mtimes(hx.T, self._z_dm), hy)
        return float(z) if numeric else z

    @functools.cached_property
    def function(self) -> ca.Function:
        """casadi.Function (x, y) -> z [m], scalars, from :meth:`height` (MX: the grid stays one constant)."""
        x, y = ca.MX.sym("x"), ca.MX.sym("y")
        return ca.Function("height_map", [x, y], [self.height(x, y)], ["x", "y"], ["z"])


def evaluate_height(height_map: HeightMap, x, y) -> np.ndarray:
    """Heights [m] at numpy points (x, y broadcast together), through ``function.map(N)``; validated."""
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if xa.size == 0:
        return np.zeros(xa.shape)
    for name, a in (("x", xa), ("y", ya)):
        bad = a[~np.isfinite(a)]
        for v in ([bad[0]] if bad.size else [a.min(), a.max()]):
            mid = {"x": height_map.x0, "y": height_map.y0}
            mid[name] = float(v)
            height_map.check_inside(**mid)
    n = xa.size
    res = height_map.function.map(n)(xa.reshape(1, n), ya.reshape(1, n))
    return np.asarray(res).reshape(xa.shape)


def _check_path(height_map: HeightMap, path_xy) -> np.ndarray:
    path = np.asarray(path_xy, dtype=float)
    if path.ndim != 2 or path.shape[1] != 2:
        raise ParameterError("path_xy columns", path.shape[-1] if path.ndim else 0, "2 (x, y), shape (N, 2)")
    check_range("path_xy rows", path.shape[0], 2, None)
    for x, y in path:
        height_map.check_inside(x, y)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    check_range("path segment length", float(seg.min()), 0, None, lo_open=True, unit="m")
    return path


def project_to_path(path: np.ndarray, pts: np.ndarray):
    """Nearest-segment coordinates of points: (segment k, along-segment t [m], lateral [m], valid).

    lateral > 0 to the right of travel, i.e. along (u_y, -u_x) for the unit tangent u.
    Points beyond the path's two ends are not valid (the trench starts and ends there);
    points in the outer wedge of a bend take their distance to the vertex.
    """
    n_seg = len(path) - 1
    best = np.full(len(pts), np.inf)
    k_best = np.zeros(len(pts), dtype=int)
    t_best, lat_best = np.zeros(len(pts)), np.zeros(len(pts))
    for k in range(n_seg):
        a, b = path[k], path[k + 1]
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length
        q = pts - a
        along, lat = q @ u, q @ np.array([u[1], -u[0]])
        t = np.clip(along, 0.0, length)
        dist = np.hypot(along - t, lat)
        beyond = ((along < 0) & (k == 0)) | ((along > length) & (k == n_seg - 1))
        dist[beyond] = np.inf
        take = dist < best
        best[take], k_best[take], t_best[take] = dist[take], k, t[take]
        lat_best[take] = np.where(np.sign(lat[take]) < 0, -dist[take], dist[take])
    return k_best, t_best, lat_best, np.isfinite(best)


def apply_cross_section(height_map: HeightMap, path_xy, profile) -> HeightMap:
    """A new map with a trench cross-section added perpendicular to a polyline path.

    Parameters
    ----------
    height_map : HeightMap
    path_xy : array-like (N, 2), N >= 2
        Stations [m] on the map, in the order of travel; consecutive stations distinct.
    profile : callable or (y_grid, dz)
        The cross-section dz [m] relative to the undisturbed surface, as a function of
        the lateral offset y [m] (positive to the right of travel, 0 on the path):

        * ``profile(lateral, arc_length)`` -> dz, numpy arrays of one shape (arc length
          [m] along the path from the first station); it is called for every node, so it
          must return 0 beyond the section's edges, or
        * ``(y_grid, dz)``: ``y_grid`` (M,) increasing [m], ``dz`` (M,) for one section
          everywhere or (N, M) one per station, linear in y between grid points, 0 beyond
          them, and linear in arc length between stations.

    Each node takes the section of its nearest point on the path; nodes beyond the two
    ends are untouched, and the outer side of a bend gets the section of the vertex.
    """
    path = _check_path(height_map, path_xy)
    X, Y = np.meshgrid(height_map.x_nodes, height_map.y_nodes, indexing="ij")
    k, t, lateral, valid = project_to_path(path, np.column_stack([X.ravel(), Y.ravel()]))
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    if callable(profile):
        arc = np.concatenate([[0.0], np.cumsum(seg)])[k] + t
        dz = np.asarray(profile(lateral, arc), dtype=float).reshape(lateral.shape)
    else:
        y_grid, table = np.asarray(profile[0], dtype=float), np.asarray(profile[1], dtype=float)
        table = np.broadcast_to(table, (len(path), len(y_grid))) if table.ndim == 1 else table
        if table.shape != (len(path), len(y_grid)):
            raise ParameterError("dz rows", table.shape[0], f"1 or {len(path)} (one per station)")
        w = t / seg[k]
        dz = np.zeros_like(lateral)
        for kk in np.unique(k):
            m = k == kk
            lo, hi = (np.interp(lateral[m], y_grid, table[kk + i], left=0.0, right=0.0) for i in (0, 1))
            dz[m] = (1 - w[m]) * lo + w[m] * hi
    dz = np.where(valid, dz, 0.0)
    return HeightMap(height_map.x0, height_map.y0, height_map.spacing, height_map.z + dz.reshape(X.shape))


__all__ = ["HeightMap", "evaluate_height", "project_to_path", "apply_cross_section"]
