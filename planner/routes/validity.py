"""Is the rover allowed at a pose? The route planner's state validity check, with the reason when not.

A pose (x, y, yaw) is valid when

1. the rover footprint is inside the work site and clear of every obstacle
   (:meth:`planner.routes.site.Site.footprint_violation`);
2. no wheel but the exempt ones (the trenching wheel) touches an open trench, a pile above the
   threshold or the cable corridor (:class:`planner.routes.keepout.KeepOutGrid`,
   conservative over each wheel's plan-view rectangle);
3. the net traction margin on the local slope along the heading, in both
   directions of travel, is at least ``traction_margin`` [N]
   (:class:`planner.routes.traction.TractionTable`; the pitch from
   :meth:`planner.routes.propagate.TerrainRover.pitch`).

The checks run in that order and the first failure is the reason.

:meth:`RouteChecker.padded` gives the stricter checker the search uses: every
check widened by how far the rover can move in half a check step
(``resolution / 2`` of travel), so that any pose between two poses the search
accepted passes the plain check (the route is re-verified with it):

* footprint and wheel areas grown by ``d (1 + kappa_max R)``, ``d = resolution / 2``,
  R the distance of the farthest point (footprint corner, wheel end) from the centre;
* the slope widened by ``d (1 + kappa_max R_w) (G_fl + G_fr + G_rl + G_rr) / (2 L)``:
  the pitch ``atan(rise / 2 L)`` changes at most that much, G_i the steepest
  surface gradient near wheel i (:meth:`TerrainRover.gradient_bound`), R_w the
  wheel-centre radius, L the wheelbase (0 on level ground).
"""

from __future__ import annotations

import math

from dynamics.rover import WHEEL_POSITIONS

from .keepout import KeepOut, describe
from .propagate import TerrainRover
from .site import Footprint, Site


class RouteChecker:
    """Validity of poses for one rover, site, terrain and trenching wheel (see module doc)."""

    def __init__(self, site: Site, keepout: KeepOut, terrain: TerrainRover, *,
                 exempt_wheels: tuple = (), traction_margin: float = 0.0, footprint_pad: float = 0.0,
                 wheel_pad: float = 0.0, slope_pad: tuple | None = None):
        self.site, self.keepout, self.terrain = site, keepout, terrain
        self.grid = keepout.prepare(terrain.rover.wheel, wheel_pad)
        fp = Footprint.of(terrain.rover)
        self.footprint = Footprint(fp.half_length + footprint_pad, fp.half_width + footprint_pad)
        self.exempt_wheels = tuple(exempt_wheels)
        self.checked = tuple(p for p in WHEEL_POSITIONS if p not in exempt_wheels)
        self.traction_margin = traction_margin
        # (gradient raster, coefficient): pad = coefficient x sum of the wheels' local gradient bounds
        self.slope_pad = None if terrain.level else slope_pad

    def padded(self, resolution: float, max_curvature: float) -> "RouteChecker":
        """The stricter checker for poses at most ``resolution`` [m] of travel apart (module doc)."""
        rover, d = self.terrain.rover, 0.5 * resolution
        fp = Footprint.of(rover)
        r_wheel = math.hypot(0.5 * rover.wheelbase, 0.5 * rover.track)
        reach = d * (1 + max_curvature * r_wheel)
        slope_pad = None if self.terrain.level else (self.terrain.gradient_bound(reach),
                                                      reach / (2 * rover.wheelbase))
        return RouteChecker(
            self.site, self.keepout, self.terrain, exempt_wheels=self.exempt_wheels,
            traction_margin=self.traction_margin,
            footprint_pad=d * (1 + max_curvature * fp.radius),
            wheel_pad=d * (1 + max_curvature * (r_wheel + rover.wheel.radius)),
            slope_pad=slope_pad)

    def traction(self, x: float, y: float, yaw: float, points: dict | None = None) -> tuple[float, float]:
        """(pitch [rad], the smallest traction margin of forward and reverse travel [N], over the slope pad)."""
        theta = self.terrain.pitch(x, y, yaw, points)
        m = self.terrain.table.margin_at
        if self.slope_pad is None:
            return theta, min(m(theta), m(-theta))
        raster, coef = self.slope_pad
        if points is None:
            points = self.terrain.wheel_points(x, y, yaw)
        p = coef * sum(self.terrain.node_value(raster, *w) for w in points.values())
        return theta, min(m(theta - p), m(theta + p), m(-theta - p), m(-theta + p))

    def violation(self, x: float, y: float, yaw: float) -> str | None:
        """None if the pose is valid, else one line naming the failed check."""
        why = self.site.footprint_violation(self.footprint, x, y, yaw)
        if why is not None:
            return f"rover footprint {why}"
        points = self.terrain.wheel_points(x, y, yaw)
        why = self.wheel_violation(x, y, yaw, points)
        if why is not None:
            return why
        theta, margin = self.traction(x, y, yaw, points)
        if not margin >= self.traction_margin:
            return (f"traction margin lost on the local slope: {math.degrees(theta):.1f} deg along the heading, "
                    f"margin {margin:.3g} N < {self.traction_margin:.3g} N")
        return None

    def wheel_violation(self, x: float, y: float, yaw: float, points: dict | None = None) -> str | None:
        """Check 2 alone: None if no checked wheel touches the keep-out, else which wheel enters what."""
        c, s = math.cos(yaw), math.sin(yaw)
        if points is None:
            points = self.terrain.wheel_points(x, y, yaw)
        for p in self.checked:
            code = self.grid.wheel_code(*points[p], c, s)
            if code:
                return f"wheel {p} enters the {describe(code)}"
        return None

    def is_valid(self, x: float, y: float, yaw: float) -> bool:
        """``violation(...) is None`` (the callback OMPL calls)."""
        return self.violation(x, y, yaw) is None


__all__ = ["RouteChecker"]
