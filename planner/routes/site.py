"""The work site of a route: its rectangle and its obstacles, and the rover footprint tested against them.

Plain geometry in the plane (x, y) [m], world frame with the yaw measured
counter-clockwise from +x. The rover footprint is the rectangle covering its
four wheels seen from above: ``wheelbase + 2 r`` long and ``track + b`` wide,
centred on the mid-wheelbase (the origin of :class:`dynamics.params.Rover`).
Obstacles block the whole footprint (the body between the wheels too): the
rover is not assumed to straddle anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from dynamics.errors import ParameterError, check_range
from dynamics.params import Rover


def _point_in_polygon(px: float, py: float, poly: tuple) -> bool:
    """Even-odd rule (ray to +x); points on an edge may go either way."""
    inside = False
    n = len(poly)
    for k in range(n):
        x1, y1 = poly[k]
        x2, y2 = poly[(k + 1) % n]
        if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _segments_cross(a, b, c, d) -> bool:
    """True if the closed segments ab and cd intersect (orientation test, collinear overlaps included)."""
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def on(p, q, r):
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if ((o1 > 0) != (o2 > 0)) and ((o3 > 0) != (o4 > 0)) and o1 and o2 and o3 and o4:
        return True
    return ((o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d))
            or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b)))


@dataclass(frozen=True)
class Footprint:
    """Half-length along the heading and half-width across it [m] of the rover's plan-view rectangle."""

    half_length: float
    half_width: float

    @staticmethod
    def of(rover: Rover) -> "Footprint":
        """The rectangle over the four wheels: (wheelbase + 2 r) x (track + b)."""
        return Footprint(0.5 * rover.wheelbase + rover.wheel.radius, 0.5 * (rover.track + rover.wheel.width))

    @property
    def radius(self) -> float:
        """Circumscribed radius [m]."""
        return math.hypot(self.half_length, self.half_width)

    def corners(self, x: float, y: float, yaw: float) -> list[tuple[float, float]]:
        """The four corners [m] (front-left, front-right, rear-right, rear-left) at pose (x, y, yaw)."""
        c, s = math.cos(yaw), math.sin(yaw)
        a, b = self.half_length, self.half_width
        # forward (c, s), left (-s, c)
        return [(x + a * c - b * s, y + a * s + b * c), (x + a * c + b * s, y + a * s - b * c),
                (x - a * c + b * s, y - a * s - b * c), (x - a * c - b * s, y - a * s + b * c)]


@dataclass(frozen=True)
class Site:
    """A rectangular work site with circular and polygonal obstacles (SI, metres).

    Parameters
    ----------
    x_range, y_range : (min, max)
        The site [m]; the whole rover footprint must stay inside it.
    circles : sequence of (x, y, radius)
        Circular obstacles [m], radius > 0.
    polygons : sequence of [(x, y), ...]
        Polygonal obstacles [m], >= 3 vertices each, simple (convex or not), either orientation.
    """

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    circles: tuple = ()
    polygons: tuple = ()
    _poly_bounds: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("x_range", "y_range"):
            lo, hi = (float(v) for v in getattr(self, name))
            check_range(f"site.{name}[0]", lo, unit="m")
            check_range(f"site.{name}[1]", hi, lo, None, lo_open=True, unit="m")
            object.__setattr__(self, name, (lo, hi))
        circles = []
        for k, c in enumerate(self.circles):
            if len(c) != 3:
                raise ParameterError(f"site.circles[{k}] length", len(c), "3 (x, y, radius)")
            x, y, r = (float(v) for v in c)
            check_range(f"site.circles[{k}].x", x, unit="m")
            check_range(f"site.circles[{k}].y", y, unit="m")
            check_range(f"site.circles[{k}].radius", r, 0, None, lo_open=True, unit="m")
            circles.append((x, y, r))
        polygons, bounds = [], []
        for k, p in enumerate(self.polygons):
            pts = tuple((float(v[0]), float(v[1])) for v in p)
            if len(pts) < 3:
                raise ParameterError(f"site.polygons[{k}] vertices", len(pts), "[3, inf)")
            for j, (x, y) in enumerate(pts):
                check_range(f"site.polygons[{k}][{j}].x", x, unit="m")
                check_range(f"site.polygons[{k}][{j}].y", y, unit="m")
            cx = sum(v[0] for v in pts) / len(pts)
            cy = sum(v[1] for v in pts) / len(pts)
            polygons.append(pts)
            bounds.append((cx, cy, max(math.hypot(v[0] - cx, v[1] - cy) for v in pts)))
        object.__setattr__(self, "circles", tuple(circles))
        object.__setattr__(self, "polygons", tuple(polygons))
        object.__setattr__(self, "_poly_bounds", tuple(bounds))

    def footprint_violation(self, fp: Footprint, x: float, y: float, yaw: float) -> str | None:
        """None if the footprint at (x, y, yaw) is inside the site and clear of every obstacle, else why.

        Exact for rectangles against circles (nearest point of the rectangle) and
        polygons (edge crossings and containment either way).
        """
        corners = fp.corners(x, y, yaw)
        (xl, xh), (yl, yh) = self.x_range, self.y_range
        for cx, cy in corners:
            if not (xl <= cx <= xh and yl <= cy <= yh):
                return "leaves the work site"
        c, s = math.cos(yaw), math.sin(yaw)
        a, b, rad = fp.half_length, fp.half_width, fp.radius
        for k, (ox, oy, r) in enumerate(self.circles):
            dx, dy = ox - x, oy - y
            if dx * dx + dy * dy > (r + rad) ** 2:
                continue
            u, v = dx * c + dy * s, -dx * s + dy * c  # obstacle centre in the rover frame (forward, left)
            qu, qv = min(max(u, -a), a), min(max(v, -b), b)
            if (u - qu) ** 2 + (v - qv) ** 2 <= r * r:
                return f"hits obstacle circle {k}"
        for k, (poly, (px, py, pr)) in enumerate(zip(self.polygons, self._poly_bounds)):
            if (px - x) ** 2 + (py - y) ** 2 > (pr + rad) ** 2:
                continue
            if self._rect_meets_polygon(corners, poly, x, y, c, s, a, b):
                return f"hits obstacle polygon {k}"
        return None

    @staticmethod
    def _rect_meets_polygon(corners, poly, x, y, c, s, a, b) -> bool:
        for vx, vy in poly:  # a polygon vertex inside the rectangle
            dx, dy = vx - x, vy - y
            if abs(dx * c + dy * s) <= a and abs(-dx * s + dy * c) <= b:
                return True
        if _point_in_polygon(x, y, poly):  # the rectangle inside the polygon
            return True
        n = len(poly)
        for k in range(n):
            p, q = poly[k], poly[(k + 1) % n]
            for j in range(4):
                if _segments_cross(p, q, corners[j], corners[(j + 1) % 4]):
                    return True
        return False


__all__ = ["Footprint", "Site"]
