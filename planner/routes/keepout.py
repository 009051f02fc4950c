"""Where the non-trenching wheels must not go: open trenches, spoil piles and the laid cable's corridor.

From the current :class:`dynamics.terrain.HeightMap` ``z`` and the initial surface
``z0`` (same grid) a node is

* in an **open trench** where ``z < z0 - trench_depth``,
* on a **pile** where ``z > z0 + pile_height``,
* in the **cable corridor** where its distance to the cable polyline is at most
  ``cable_half_width``.

:meth:`KeepOut.prepare` turns these into node masks for one wheel size, dilated
so that a lookup at a few points of the wheel gives a conservative answer for
the wheel's whole plan-view rectangle (2 r long, b wide): the wheel is split
along its heading into ``n = ceil(2 r / b)`` sub-rectangles of half-diagonal
``rho``; the bilinear surface of a cell can only cross a threshold if one of
its corner nodes does, so a forbidden point within ``rho`` of a sample lies
within ``rho + sqrt(2) h`` of a forbidden node, and the node nearest to the
sample is within ``h / sqrt(2)`` of the sample: masks are dilated by
``rho + 1.5 sqrt(2) h`` (h the grid spacing). The corridor is marked directly by
distance (``cable_half_width + rho + h / sqrt(2)``). Conservative by at most
about ``rho - b / 2 + 2 h`` (10 mm + 2 h for the K10 mini wheel): a wheel may be
rejected that far from a trench edge, never accepted inside one.

``exempt`` (a node mask) takes nodes out of the trench and pile masks before the
dilation: the working passes' stations and leads are checked with the pass's
own tracks exempt (:meth:`planner.tasks.own_work.OwnWork.own_nodes`); the cable
corridor is never exempt (the stations of the cable's own passes are checked
without it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dynamics.errors import ParameterError, check_range
from dynamics.params import Wheel
from dynamics.terrain import HeightMap

#: Mask bits and the reason each names.
TRENCH, PILE, CABLE = 1, 2, 4
REASONS = {TRENCH: "open trench", PILE: "pile", CABLE: "cable corridor"}


def _dilate(mask: np.ndarray, radius_cells: float) -> np.ndarray:
    """Nodes within ``radius_cells`` (in node spacings) of a True node: a disc as columns of segments."""
    n = int(math.floor(radius_cells))
    nx, ny = mask.shape
    # column-wise running "any" over [j - h, j + h] through a cumulative count
    csum = np.concatenate([np.zeros((nx, 1), dtype=np.int64), np.cumsum(mask, axis=1)], axis=1)
    out = np.zeros_like(mask)
    for di in range(-n, n + 1):
        h = int(math.floor(math.sqrt(max(radius_cells**2 - di * di, 0.0))))
        j = np.arange(ny)
        cols = (csum[:, np.minimum(j + h + 1, ny)] - csum[:, np.maximum(j - h, 0)]) > 0
        if di >= 0:
            out[di:, :] |= cols[:nx - di, :]
        else:
            out[:di, :] |= cols[-di:, :]
    return out


def distance_to_polyline(px: np.ndarray, py: np.ndarray, route: np.ndarray) -> np.ndarray:
    """Euclidean distance [m] of points to a polyline (its segments, ends included)."""
    d = np.full(px.shape, np.inf)
    for (ax, ay), (bx, by) in zip(route[:-1], route[1:]):
        ux, uy = bx - ax, by - ay
        L2 = ux * ux + uy * uy
        t = np.clip(((px - ax) * ux + (py - ay) * uy) / L2, 0.0, 1.0) if L2 > 0 else 0.0
        d = np.minimum(d, np.hypot(px - ax - t * ux, py - ay - t * uy))
    return d


@dataclass(frozen=True, eq=False)
class KeepOut:
    """The terrain of a route and the thresholds of the wheels' no-go areas (SI, metres).

    Parameters
    ----------
    height_map : dynamics.terrain.HeightMap
        Current surface; also the terrain the slopes are read from.
    initial_z : array (nx, ny) or None
        Undisturbed surface on the same grid [m]; None: the current surface (no trench, no pile).
    trench_depth : float
        An open trench is deeper than this below ``initial_z`` [m], > 0.
    pile_height : float
        A pile is higher than this above ``initial_z`` [m], > 0.
    cable_route : array (N, 2) or None
        Laid cable polyline [m], N >= 2.
    cable_half_width : float
        Half-width of the corridor around the cable that no non-trenching wheel may touch [m], >= 0.
    exempt : bool array (nx, ny) or None
        Nodes that count as neither trench nor pile (a pass's own tracks, for its leads); None: none.
    """

    height_map: HeightMap
    initial_z: np.ndarray | None = None
    trench_depth: float = 0.005
    pile_height: float = 0.005
    cable_route: np.ndarray | None = None
    cable_half_width: float = 0.05
    exempt: np.ndarray | None = None

    def __post_init__(self):
        if not isinstance(self.height_map, HeightMap):
            raise ParameterError("keepout.height_map type", 0, "a dynamics.terrain.HeightMap")
        z0 = self.height_map.z if self.initial_z is None else np.array(self.initial_z, dtype=float)
        if z0.shape != self.height_map.z.shape:
            raise ParameterError("keepout.initial_z rows", z0.shape[0] if z0.ndim else 0,
                                 f"shape {self.height_map.z.shape} (the height map's)")
        if not np.all(np.isfinite(z0)):
            raise ParameterError("keepout.initial_z", float(z0[~np.isfinite(z0)][0]), "finite values", "m")
        z0 = z0.copy()
        z0.setflags(write=False)
        object.__setattr__(self, "initial_z", z0)
        check_range("keepout.trench_depth", self.trench_depth, 0, None, lo_open=True, unit="m")
        check_range("keepout.pile_height", self.pile_height, 0, None, lo_open=True, unit="m")
        check_range("keepout.cable_half_width", self.cable_half_width, 0, None, unit="m")
        if self.cable_route is not None:
            route = np.array(self.cable_route, dtype=float)
            if route.ndim != 2 or route.shape[1] != 2:
                raise ParameterError("keepout.cable_route columns", route.shape[-1] if route.ndim else 0,
                                     "2 (x, y), shape (N, 2)")
            check_range("keepout.cable_route rows", route.shape[0], 2, None)
            if not np.all(np.isfinite(route)):
                raise ParameterError("keepout.cable_route", float(route[~np.isfinite(route)][0]),
                                     "finite values", "m")
            route.setflags(write=False)
            object.__setattr__(self, "cable_route", route)
        if self.exempt is not None:
            exempt = np.array(self.exempt, dtype=bool)
            if exempt.shape != self.height_map.z.shape:
                raise ParameterError("keepout.exempt rows", exempt.shape[0] if exempt.ndim else 0,
                                     f"shape {self.height_map.z.shape} (the height map's)")
            exempt.setflags(write=False)
            object.__setattr__(self, "exempt", exempt)

    @staticmethod
    def flat(x_range, y_range, spacing: float = 0.01, height: float = 0.0) -> "KeepOut":
        """Undisturbed level ground covering ``x_range`` x ``y_range`` [m]: nothing kept out but the site."""
        return KeepOut(HeightMap.flat(x_range, y_range, spacing, height))

    def node_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(open trench, pile) boolean node masks (nx, ny), undilated, without the ``exempt`` nodes."""
        z, z0 = self.height_map.z, self.initial_z
        trench, pile = z < z0 - self.trench_depth, z > z0 + self.pile_height
        if self.exempt is not None:
            trench, pile = trench & ~self.exempt, pile & ~self.exempt
        return trench, pile

    def prepare(self, wheel: Wheel, pad: float = 0.0) -> "KeepOutGrid":
        """Dilated masks for lookups at :meth:`KeepOutGrid.wheel_offsets` of a wheel of this size.

        ``pad`` [m] widens every no-go area further (the planner's margin for motion
        between checked poses).
        """
        hm = self.height_map
        h = hm.spacing
        offsets, rho = self.lookup(wheel, pad)
        trench, pile = self.node_masks()
        r_cells = (rho + 1.5 * math.sqrt(2) * h) / h
        code = (_dilate(trench, r_cells).astype(np.uint8) * TRENCH) | (_dilate(pile, r_cells).astype(np.uint8) * PILE)
        if self.cable_route is not None:
            X, Y = np.meshgrid(hm.x_nodes, hm.y_nodes, indexing="ij")
            near = distance_to_polyline(X, Y, self.cable_route) <= self.corridor_reach(wheel, pad)
            code |= near.astype(np.uint8) * CABLE
        return KeepOutGrid(hm.x0, hm.y0, h, code.shape[0], code.shape[1], code.tobytes(), offsets)

    def corridor_reach(self, wheel: Wheel, pad: float = 0.0) -> float:
        """Distance [m] from the cable's axis within which :meth:`prepare` marks a node as cable corridor.

        ``cable_half_width + rho + h / sqrt(2)`` (module doc). A lookup point reads the node
        nearest to it, within ``h / sqrt(2)``: a point farther than this reach plus
        ``h / sqrt(2)`` from the axis is never in the corridor.
        """
        return self.cable_half_width + self.lookup(wheel, pad)[1] + self.height_map.spacing / math.sqrt(2)

    @staticmethod
    def lookup(wheel: Wheel, pad: float = 0.0) -> tuple[tuple, float]:
        """(along-heading lookup offsets [m] from the wheel's centre, half-diagonal ``rho`` [m] of a piece + pad)."""
        n = max(1, math.ceil(2 * wheel.radius / wheel.width - 1e-9))
        piece = 2 * wheel.radius / n
        return tuple(-wheel.radius + (k + 0.5) * piece for k in range(n)), 0.5 * math.hypot(piece, wheel.width) + pad

    def seen_nodes(self, wheel: Wheel, centre_poses) -> np.ndarray:
        """Nodes (nx, ny) the trench and pile lookups can see from a wheel moving along ``centre_poses``.

        ``centre_poses`` (N, 3): the wheel's centre [m] and heading [rad]. A node is seen
        when it lies within the dilation radius ``rho + 1.5 sqrt(2) h`` of the path of one
        of the wheel's lookup points (the poses joined by straight segments), plus ``h / sqrt(2)``
        (a lookup reads the node nearest to its point): only there can a trench or pile node
        make :meth:`prepare`'s masks reject the wheel on its way.
        """
        hm, c = self.height_map, np.asarray(centre_poses, dtype=float)
        offsets, rho = self.lookup(wheel)
        reach = rho + 2 * math.sqrt(2) * hm.spacing
        X, Y = np.meshgrid(hm.x_nodes, hm.y_nodes, indexing="ij")
        seen = np.zeros(X.shape, dtype=bool)
        heading = np.column_stack([np.cos(c[:, 2]), np.sin(c[:, 2])])
        for u in offsets:
            pts = c[:, :2] + u * heading
            box = ((X >= pts[:, 0].min() - reach) & (X <= pts[:, 0].max() + reach)
                   & (Y >= pts[:, 1].min() - reach) & (Y <= pts[:, 1].max() + reach))
            d = distance_to_polyline(X[box], Y[box], pts) if len(pts) > 1 else np.hypot(X[box] - pts[0, 0],
                                                                                          Y[box] - pts[0, 1])
            seen[box] |= d <= reach
        return seen


@dataclass(frozen=True, eq=False)
class KeepOutGrid:
    """Dilated no-go codes on the map's nodes (bits :data:`TRENCH`, :data:`PILE`, :data:`CABLE`).

    ``wheel_offsets`` [m]: the along-heading offsets from a wheel's centre at which to look up.
    """

    x0: float
    y0: float
    spacing: float
    nx: int
    ny: int
    codes: bytes
    wheel_offsets: tuple

    def code_at(self, x: float, y: float) -> int:
        """No-go bits at the node nearest to (x, y) [m]; off the map counts as every bit."""
        i = int(round((x - self.x0) / self.spacing))
        j = int(round((y - self.y0) / self.spacing))
        if 0 <= i < self.nx and 0 <= j < self.ny:
            return self.codes[i * self.ny + j]
        return TRENCH | PILE | CABLE

    def wheel_code(self, x: float, y: float, c: float, s: float) -> int:
        """No-go bits met by a wheel centred at (x, y) [m] heading (c, s) = (cos, sin) of its yaw."""
        code, x0, y0, h, nx, ny, codes = 0, self.x0, self.y0, self.spacing, self.nx, self.ny, self.codes
        for u in self.wheel_offsets:  # code_at, inlined: this runs in OMPL's inner loop
            i = int(round((x + u * c - x0) / h))
            j = int(round((y + u * s - y0) / h))
            code |= codes[i * ny + j] if 0 <= i < nx and 0 <= j < ny else TRENCH | PILE | CABLE
        return code


def describe(code: int) -> str:
    """'open trench', 'pile and cable corridor', ... for a non-zero code."""
    return " and ".join(REASONS[b] for b in (TRENCH, PILE, CABLE) if code & b)


__all__ = ["TRENCH", "PILE", "CABLE", "REASONS", "KeepOut", "KeepOutGrid", "describe", "distance_to_polyline"]
