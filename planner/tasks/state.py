"""The state of a task being carried out: terrain, rover pose, the steps so far, the transit checker.

:class:`planner.tasks.work.TaskRun` adds to it the pass's own work (:mod:`.own_work`), its leads
(:mod:`.leads`), the transits (:mod:`.transits`) and the working passes (:mod:`.working`).
"""

from __future__ import annotations

import numpy as np

from dynamics.terrain import HeightMap
from planner.routes import Footprint, KeepOut, Site
from planner.routes.propagate import TerrainRover
from planner.routes.traction import traction_table
from planner.routes.validity import RouteChecker
from planner.tasks.records import PassRecord, TaskFailed
from planner.tasks.spec import Task


class TaskState:
    """A task's state as it is carried out: the terrain, the rover's pose, the records and the planning time."""

    def __init__(self, task: Task, on_record=None):
        """``on_record(record)``, if given, is called with each step as it is completed (progress)."""
        self.task = task
        self.on_record = on_record
        self.site = Site(task.x_range, task.y_range, circles=task.circles, polygons=task.polygons)
        self.footprint = Footprint.of(task.rover)
        h = task.spacing  # the map reaches one node beyond the site (no round-off at its edges)
        self.height_map = HeightMap.flat((task.x_range[0] - h, task.x_range[1] + h),
                                         (task.y_range[0] - h, task.y_range[1] + h), h)
        self.z0 = np.array(self.height_map.z)
        self.pose = tuple(float(v) for v in task.start)
        self.records: list[PassRecord] = []
        self.cable_route: np.ndarray | None = None
        self.cable_half_width = 0.0
        self.cable_work = None  # the work that laid the cable: its passes work beside the corridor
        self.timing = {"ompl": 0.0, "nlp": 0.0, "terrain": 0.0}
        self.n_working = 0
        self.snapshots: list = []  # (label, z) after each working pass, for the pass-by-pass strip
        # The work each trench or pile node belongs to (docs/multipass.md, Own work): 1 + the index in ``works``
        # of the work of the pass that turned it into trench or pile; 0 for none.
        self.works: list = []
        self.made_by = np.zeros(self.height_map.z.shape, dtype=np.int32)
        why = self.site.footprint_violation(self.footprint, *self.pose)
        if why is not None:
            raise TaskFailed("infeasible", f"start pose ({self.pose[0]:g} m, {self.pose[1]:g} m): rover footprint {why}")

    # -- terrain and keep-out -------------------------------------------------------
    @property
    def initial_map(self) -> HeightMap:
        hm = self.height_map
        return HeightMap(hm.x0, hm.y0, hm.spacing, self.z0)

    def keepout(self):
        r = self.task.routes
        return KeepOut(self.height_map, self.z0, trench_depth=r.trench_depth, pile_height=r.pile_height,
                       cable_route=self.cable_route, cable_half_width=self.cable_half_width)

    def checker(self):
        """The transit validity checker on the current terrain (no wheel may enter trenches, piles, the corridor)."""
        t = self.task
        terrain = TerrainRover(t.rover, self.height_map, traction_table(t.soil, t.rover), 0.005)
        return RouteChecker(self.site, self.keepout(), terrain, exempt_wheels=(),
                            traction_margin=t.routes.search.traction_margin)

    def lay(self, record: PassRecord) -> None:
        self.add(record)

    def add(self, record: PassRecord) -> None:
        """Append a completed step (and report it to ``on_record``)."""
        self.records.append(record)
        if self.on_record is not None:
            self.on_record(record)

    # -- totals --------------------------------------------------------------------
    def totals(self) -> dict:
        working = [r for r in self.records if r.kind in ("dig", "backfill", "pile")]
        return {"time": float(sum(r.duration for r in self.records)),
                "energy": float(sum(r.energy for r in self.records)),
                "soil_moved": float(sum(r.soil_moved for r in self.records)),
                "passes": len(working),
                "transits": sum(1 for r in self.records if r.kind == "transit"),
                "planning_time": dict(self.timing)}


__all__ = ["TaskState"]
