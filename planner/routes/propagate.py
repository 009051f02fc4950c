"""Rover kinematics on the terrain: wheel positions, pitch, and motion under (rim speed, curvature).

State (x, y, yaw) [m, m, rad] in the world frame (yaw counter-clockwise from +x);
controls ``rim_speed`` = r omega [m/s] (the wheels' commanded rim speed,
negative to reverse) and ``curvature`` kappa [1/m] (positive turns left).
The rover follows arcs of curvature kappa whatever its speed; slip only slows
it down: the speed of travel is ``v = r omega / rho(s)`` with the steady slip
ratio ``s`` that the wheel model gives on the local slope along the direction
of travel (:mod:`planner.routes.traction`). So

    dx/dt = v cos(yaw),  dy/dt = v sin(yaw),  d(yaw)/dt = v kappa,

integrated exactly along each arc in sub-steps no longer than ``resolution``
(the slope, hence v, is held per sub-step). Where traction is lost (no slip
balances the slope) the rover does not move. Lateral (turning) slip is not
modelled.

Pitch: the slope along the heading from the height map at the four wheel
contact points, ``atan((z_fl + z_fr - z_rl - z_rr) / (2 L))`` (L the wheelbase);
the surface is read bilinearly from the map's nodes (grid bookkeeping, in plain
Python for speed).
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.params import Rover
from dynamics.rover import WHEEL_POSITIONS, wheel_x, wheel_y
from dynamics.terrain import HeightMap

from .traction import TractionTable


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def arc(x: float, y: float, yaw: float, ds: float, curvature: float) -> tuple[float, float, float]:
    """Pose after a signed arc length ``ds`` [m] of constant ``curvature`` [1/m] (exact)."""
    dyaw = curvature * ds
    if abs(dyaw) < 1e-9:
        return x + ds * math.cos(yaw), y + ds * math.sin(yaw), yaw + dyaw
    return (x + (math.sin(yaw + dyaw) - math.sin(yaw)) / curvature,
            y - (math.cos(yaw + dyaw) - math.cos(yaw)) / curvature, yaw + dyaw)


class TerrainRover:
    """The rover on a height map and soil: wheel positions, pitch, and time/arc stepping.

    Parameters
    ----------
    rover : dynamics.params.Rover
    height_map : dynamics.terrain.HeightMap
    table : TractionTable
        Of the rover on the route's soil.
    resolution : float
        Longest sub-step of travel [m].
    """

    def __init__(self, rover: Rover, height_map: HeightMap, table: TractionTable, resolution: float):
        self.rover, self.table, self.resolution = rover, table, resolution
        # (forward, right) offsets of the wheel centres [m]
        self.wheel_offsets = {p: (wheel_x(rover, p), wheel_y(rover, p)) for p in WHEEL_POSITIONS}
        self._x0, self._y0, self._h = height_map.x0, height_map.y0, height_map.spacing
        self._zarr = height_map.z
        self._z = height_map.z.tolist()
        self._nx, self._ny = height_map.z.shape
        self.level = bool(np.all(height_map.z == height_map.z.flat[0]))  # pitch 0 everywhere

    def wheel_points(self, x: float, y: float, yaw: float) -> dict[str, tuple[float, float]]:
        """World (x, y) [m] of each wheel centre; the rover's right is (sin yaw, -cos yaw)."""
        c, s = math.cos(yaw), math.sin(yaw)
        return {p: (x + fx * c + ry * s, y + fx * s - ry * c) for p, (fx, ry) in self.wheel_offsets.items()}

    def height(self, x: float, y: float) -> float:
        """Bilinear surface height [m] (clamped to the map's edge cells)."""
        u = min(max((x - self._x0) / self._h, 0.0), self._nx - 1.000001)
        v = min(max((y - self._y0) / self._h, 0.0), self._ny - 1.000001)
        i, j = int(u), int(v)
        fu, fv = u - i, v - j
        z = self._z
        return ((1 - fu) * ((1 - fv) * z[i][j] + fv * z[i][j + 1])
                + fu * ((1 - fv) * z[i + 1][j] + fv * z[i + 1][j + 1]))

    def pitch(self, x: float, y: float, yaw: float, points: dict | None = None) -> float:
        """Slope along the heading [rad], nose up positive, from the four wheel contact heights.

        ``points``: the :meth:`wheel_points` of the pose, if the caller has them.
        """
        if self.level:
            return 0.0
        w = self.wheel_points(x, y, yaw) if points is None else points
        h = self.height
        rise = (h(*w["front-left"]) + h(*w["front-right"]) - h(*w["rear-left"]) - h(*w["rear-right"]))
        return math.atan2(rise, 2.0 * self.rover.wheelbase)

    def gradient_bound(self, reach: float) -> list:
        """Node raster (nested lists) of the steepest surface gradient [-] within ``reach`` [m] of each node.

        A cell's bilinear gradient is bounded by hypot(largest |dz| along x, along y) / spacing
        over its edges; each node takes the largest bound of the cells within
        ``reach + spacing`` (square window), so it bounds the gradient met by any point
        within ``reach`` of a point whose nearest node it is.
        """
        z, h = self._zarr, self._h
        gx = np.abs(np.diff(z, axis=0))
        gy = np.abs(np.diff(z, axis=1))
        cell = np.hypot(np.maximum(gx[:, :-1], gx[:, 1:]), np.maximum(gy[:-1, :], gy[1:, :])) / h
        node = np.zeros(z.shape)
        for di in (0, 1):
            for dj in (0, 1):
                node[di:di + cell.shape[0], dj:dj + cell.shape[1]] = np.maximum(
                    node[di:di + cell.shape[0], dj:dj + cell.shape[1]], cell)
        k = math.ceil(reach / h) + 1
        out = node.copy()
        nx, ny = z.shape
        for di in range(-k, k + 1):
            for dj in range(-k, k + 1):
                src = node[max(di, 0):nx + min(di, 0), max(dj, 0):ny + min(dj, 0)]
                dst = out[max(-di, 0):nx + min(-di, 0), max(-dj, 0):ny + min(-dj, 0)]
                np.maximum(dst, src, out=dst)
        return out.tolist()

    def node_value(self, raster: list, x: float, y: float) -> float:
        """Value of a node raster at the node nearest to (x, y) [m] (clamped to the map)."""
        i = min(max(int(round((x - self._x0) / self._h)), 0), self._nx - 1)
        j = min(max(int(round((y - self._y0) / self._h)), 0), self._ny - 1)
        return raster[i][j]

    def advance_time(self, x: float, y: float, yaw: float, rim_speed: float, curvature: float,
                     duration: float) -> tuple[float, float, float, float]:
        """Pose after ``duration`` [s] at constant controls, and the arc length travelled [m] (>= 0)."""
        if rim_speed == 0.0 or duration <= 0.0:
            return x, y, yaw, 0.0
        n = max(1, math.ceil(abs(rim_speed) * duration / self.resolution - 1e-9))
        dt = duration / n
        gear = 1.0 if rim_speed > 0 else -1.0
        travelled = 0.0
        for _ in range(n):
            ratio = self.table.speed_ratio_at(gear * self.pitch(x, y, yaw))
            if not ratio > 0.0:  # traction lost (nan): the rover stalls
                break
            ds = rim_speed * ratio * dt
            x, y, yaw = arc(x, y, yaw, ds, curvature)
            travelled += abs(ds)
        return x, y, wrap_angle(yaw), travelled

    def advance_arc(self, x: float, y: float, yaw: float, gear: float, curvature: float, length: float,
                    rim_speed: float):
        """Drive ``length`` [m] of arc in ``gear`` (+1 forward, -1 reverse) at |rim speed| ``rim_speed``.

        Returns the poses after every sub-step (list of (x, y, yaw)), the time taken [s] and the
        mechanical energy [J] (:meth:`TractionTable.energy_at` per metre), or None for the time
        and energy where traction is lost on the way.
        """
        n = max(1, math.ceil(length / self.resolution - 1e-9))
        ds = length / n
        poses, time, energy = [], 0.0, 0.0
        for _ in range(n):
            slope = gear * self.pitch(x, y, yaw)
            ratio = self.table.speed_ratio_at(slope)
            if not ratio > 0.0:
                return poses, None, None
            time += ds / (rim_speed * ratio)
            energy += ds * self.table.energy_at(slope)
            x, y, yaw = arc(x, y, yaw, gear * ds, curvature)
            poses.append((x, y, yaw))
        return poses, time, energy


__all__ = ["wrap_angle", "arc", "TerrainRover"]
