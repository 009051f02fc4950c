"""The options of a route search, in one object with its defaults written once (:class:`RouteOptions`)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RouteOptions:
    """How :func:`planner.routes.plan_route` searches (SI, radians); a task's ``routes:`` section builds one.

    Attributes
    ----------
    planner : "RRT", "EST" or "KPIECE1"
        OMPL's control planner.
    runs : int
        Seeded searches, the best kept (1..999).
    time_limit : float
        Seconds per search, a safety net behind ``max_checks`` (it stops earlier at its first solution).
    max_checks : int or None
        A search stops after this many state validity checks: a budget that does not depend on the
        machine's load, so a seeded plan repeats even when a run fails. None: ``time_limit`` only.
    max_speed : float
        Largest rim speed r omega [m/s].
    max_curvature : float
        Largest |curvature| [1/m] (turning radius 1 / max_curvature).
    goal_tolerance, goal_tolerance_yaw : float
        Position [m] and heading [rad] tolerance of the goal region, both > 0.
    traction_margin : float
        Least net traction margin [N] a pose needs on its slope (both directions).
    reverse_cost : float
        In [1, 100]: a reverse metre (second) counts this many forward ones, in the choice of the best
        run and in the shortcuts (a rover backs up blind of its front cameras); 1: length alone.
    objective : "length" or "duration"
        What the best of the runs minimises.
    resolution : float
        Largest travel between checked poses [m] (propagation and verification).
    max_control_steps : int
        Longest a control is held, in propagation steps.
    shortcut_iterations : int
        Dubins / Reeds-Shepp shortcut attempts per run (0: no shortening).
    connect_radius : float
        Within this distance of the goal [m], a state from which a valid Dubins / Reeds-Shepp curve
        reaches the goal pose ends the search (the curve is appended); 0: off.
    reverse : bool
        Allow driving backwards (Reeds-Shepp curves). False: forward only (Dubins curves), routes
        without cusps, but it needs room to turn.
    """

    planner: str = "RRT"
    runs: int = 2
    time_limit: float = 60.0
    max_checks: int | None = 300_000
    max_speed: float = 0.1
    max_curvature: float = 5.0
    goal_tolerance: float = 0.03
    goal_tolerance_yaw: float = math.radians(10.0)
    traction_margin: float = 0.0
    reverse_cost: float = 2.0
    objective: str = "length"
    resolution: float = 0.005
    max_control_steps: int = 40
    shortcut_iterations: int = 100
    connect_radius: float = 0.4
    reverse: bool = True


__all__ = ["RouteOptions"]
