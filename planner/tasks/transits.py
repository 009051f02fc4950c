"""Transits: the routes between passes (OMPL through :func:`planner.routes.plan_route`), on the task's seed.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from planner.routes import plan_route
from planner.routes.shorten import set_pose
from planner.tasks.records import PassRecord


class Transits:
    """The rover's transits between passes: :func:`planner.routes.plan_route` from its pose to a lead-in."""

    def _rs_distance(self, a, b) -> float:
        from ompl import base as ob  # OMPL is imported where it is used (planner.routes)

        space = ob.ReedsSheppStateSpace(1.0 / self.task.routes.search.max_curvature)
        sa, sb = space.allocState(), space.allocState()
        set_pose(sa, a)
        set_pose(sb, b)
        return float(space.distance(sa, sb))

    def transit(self, goal, max_checks: int | None = None):
        """Plan a transit from the rover's pose to ``goal``: (the record, or why there is none; the RoutePlan or None).

        The plan's OMPL time is added to :attr:`timing`; the record's ``timing`` holds it too
        (a caller that does not keep the record books that time elsewhere: :meth:`working_pass`).
        ``max_checks``: the search's check budget per run (None: ``routes.max_checks``).
        """
        t, r = self.task, self.task.routes.search
        if math.hypot(goal[0] - self.pose[0], goal[1] - self.pose[1]) <= r.goal_tolerance and \
                abs(math.remainder(goal[2] - self.pose[2], 2 * math.pi)) <= r.goal_tolerance_yaw:
            return PassRecord("transit", np.array([self.pose]), "already there"), None
        options = r if max_checks is None else replace(r, max_checks=max_checks)
        plan = plan_route(self.site, self.keepout(), t.rover, t.soil, self.pose, goal, options,
                          trenching_wheel=None, seed=t.seed + len(self.records))
        self.timing["ompl"] += plan.planning_time
        if not plan.ok:
            return plan.message, plan
        return PassRecord("transit", plan.path, plan.message, duration=plan.duration,
                          energy=float(plan.energy or 0.0), timing={"ompl": plan.planning_time}), plan


__all__ = ["Transits"]
