"""A task being carried out (:class:`TaskRun`): its state and what it does, one module per job.

A task is a thin layer over the single-pass solver: every working pass is a
:class:`planner.problem.Problem` solved and verified by :func:`planner.schedule.solve`, then
carried out on the height map by :func:`dynamics.multipass.working_pass`; between passes the rover
transits with :func:`planner.routes.plan_route`. How passes, leads, own work and the order
work: docs/multipass.md, "How a task runs".
"""

from __future__ import annotations

from planner.tasks.leads import Leads
from planner.tasks.own_work import OwnWork
from planner.tasks.state import TaskState
from planner.tasks.transits import Transits
from planner.tasks.working import WorkingPasses


class TaskRun(WorkingPasses, Transits, Leads, OwnWork, TaskState):
    """A task being carried out: the terrain, the rover's pose and the records so far (:class:`TaskState`),
    with its working passes, transits, leads and own-work labels."""


__all__ = ["TaskRun"]
