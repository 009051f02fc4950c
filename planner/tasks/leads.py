"""Leads: the straight approach to a pass and the way off it, checked every :data:`LEAD_STEP`.

A rover working the same line again rolls in its own earlier ruts, which the transit checker
forbids, so each pass has a lead-in back from its first station and a lead-out on from its last,
up to ``routes.max_lead``, clear of every keep-out but the pass's own (docs/multipass.md, Leads).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from dynamics.paths import arc_lengths
from planner.routes.validity import RouteChecker
from planner.tasks.geometry import LEAD_STEP, along_poses


#: A lead goes this far [m] beyond the first pose the transit checker accepts (every pose up to it
#: accepted too): the route search checks its states with a padded, stricter checker except within a
#: few steps of its start and goal, so a transit must not start or end on the edge of a rut.
LEAD_MARGIN = 0.05


class Leads:
    """The straight lead-in and lead-out of a pass, and the footprint and station checks along it."""

    def lead_checker(self, own: np.ndarray, base, corridor: bool = True):
        """``base`` (the transit checker) with the pass's ``own`` nodes exempt from its keep-out: the leads' check.

        ``corridor=False``: without the cable corridor (a pass's stations are checked against the
        trench and pile of other works first, then against the corridor, each said in its own words).
        """
        keepout = replace(base.keepout, exempt=own) if corridor else replace(base.keepout, exempt=own, cable_route=None)
        return RouteChecker(self.site, keepout, base.terrain,
                            exempt_wheels=base.exempt_wheels, traction_margin=base.traction_margin)

    # -- geometry of a pass ---------------------------------------------------------
    def footprint_clear(self, poses: np.ndarray) -> str | None:
        """None if the rover footprint clears the site and obstacles along the poses (every LEAD_STEP), else why."""
        for _, _, x, y, yaw in along_poses(poses):
            why = self.site.footprint_violation(self.footprint, x, y, yaw)
            if why is not None:
                return f"rover footprint {why} at ({x:.3f} m, {y:.3f} m)"
        return None

    def stations_clear(self, poses: np.ndarray, other, whose: str | None = "not the pass's own work") -> str | None:
        """None if no wheel meets ``other``'s keep-out along the pass's centre ``poses`` (every LEAD_STEP), else why.

        ``other`` is the :meth:`lead_checker` (the pass's own tracks exempt): a trench or pile
        of another work, or the cable corridor, under the pass's stations. ``whose``: said
        after what the wheel meets (None: nothing).
        """
        arcs = arc_lengths(poses[:, :2])
        for k, f, x, y, yaw in along_poses(poses):
            why = other.wheel_violation(x, y, yaw)
            if why is not None:
                return (f"{why}{', ' + whose if whose else ''}, with the rover at ({x:.3f} m, {y:.3f} m), "
                        f"{arcs[k] + f * (arcs[k + 1] - arcs[k]):.2f} m along the pass")
        return None

    def blocked(self, pose, sign: int, other, n: int) -> tuple[int | None, str | None]:
        """First step k in 1..n (LEAD_STEP each, back: sign -1, on: +1) at which a wheel meets ``other``'s keep-out.

        (k, why) or (None, None); ``other`` is the :meth:`lead_checker` (the pass's own tracks exempt).
        """
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        for k in range(1, n + 1):
            d = k * LEAD_STEP
            why = other.wheel_violation(x + sign * d * c, y + sign * d * s, yaw)
            if why is not None:
                where = "before the first" if sign < 0 else "beyond the last"
                return k, (f"{why}, not the pass's own tracks, with the rover at "
                           f"({x + sign * d * c:.3f} m, {y + sign * d * s:.3f} m), {d:.2f} m {where} station")
        return None, None

    def lead(self, pose, sign: int, checker, other=None) -> tuple[float, str | None, str]:
        """Shortest straight lead [m] from ``pose`` (back: sign -1, on: +1) to a pose the transit checker accepts.

        (lead, None, note) or (nan, why, ""). With ``other`` (:meth:`lead_checker`) no wheel
        on the lead may meet a keep-out that is not the pass's own: the lead stops short of
        it, ending on the last pose before it if the transit checker accepts that one
        (shorter than LEAD_MARGIN beyond the first accepted pose; ``note`` says so).
        """
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        n = int(math.floor(self.task.routes.max_lead / LEAD_STEP))
        margin = int(round(LEAD_MARGIN / LEAD_STEP))
        k_block, why_block = self.blocked(pose, sign, other, n) if other is not None else (None, None)
        limit = n if k_block is None else k_block - 1
        last, first_ok = None, None
        for k in range(limit + 1):
            d = k * LEAD_STEP
            p = (x + sign * d * c, y + sign * d * s, yaw)
            why = self.site.footprint_violation(self.footprint, *p)
            if why is not None:
                return math.nan, f"rover footprint {why}", ""
            last = checker.violation(*p)
            if last is None:
                first_ok = k if first_ok is None else first_ok
                if k - first_ok >= margin:
                    return d, None, ""
            else:
                first_ok = None
        if k_block is None:
            return math.nan, last, ""
        if first_ok is not None:
            return limit * LEAD_STEP, None, f"shortened to {limit * LEAD_STEP:.2f} m: {why_block}"
        return math.nan, why_block, ""

    @staticmethod
    def _along(pose, d: float):
        x, y, yaw = pose
        return (x + d * math.cos(yaw), y + d * math.sin(yaw), yaw)


__all__ = ["LEAD_MARGIN", "Leads"]
