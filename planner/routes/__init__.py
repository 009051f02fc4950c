"""Kinodynamic transit routes for the rover with OMPL (issue 9, part 2).

    from planner.routes import plan_route, RouteOptions, Site, KeepOut, RoutePlan
    site = Site(x_range=(0, 2), y_range=(0, 1), circles=[(1.0, 0.5, 0.15)])
    keepout = KeepOut(height_map, initial_z, trench_depth=0.005, pile_height=0.005,
                      cable_route=None, cable_half_width=0.05)
    plan = plan_route(site, keepout, rover, soil, start=(0.3, 0.5, 0), goal=(1.7, 0.5, 0),
                      options=RouteOptions(runs=3, goal_tolerance=0.05), trenching_wheel="front-right", seed=0)
    plan.status, plan.message, plan.path, plan.controls, plan.durations, plan.duration, plan.length, plan.energy

Modules, one job each: :mod:`.site` (site rectangle, obstacles, rover footprint),
:mod:`.keepout` (trench / pile / cable-corridor masks for the wheels),
:mod:`.traction` (slip, traction margin and energy against slope from the wheel
model, tabulated per soil), :mod:`.propagate` (kinematics with slip on the height
map), :mod:`.validity` (the state validity check with reasons), :mod:`.shorten`
(Reeds-Shepp shortcuts), :mod:`.options` (RouteOptions), :mod:`.plan` (the OMPL search), :mod:`.result` (RoutePlan).
OMPL is imported inside functions only; results are plain numpy data.
"""

from .keepout import KeepOut
from .options import RouteOptions
from .plan import OBJECTIVES, PLANNERS, plan_route
from .result import RoutePlan
from .site import Footprint, Site

__all__ = ["KeepOut", "Site", "Footprint", "RouteOptions", "RoutePlan", "plan_route", "PLANNERS", "OBJECTIVES"]
