"""Multi-pass tasks on a height map: ``task: cable_burial`` and ``task: ramp``.

    from planner.tasks import load_task, plan_task, solve_task_file
    task = load_task("problems/cable-burial.yaml")      # validated, SI (SpecError: one line, exit 2)
    result = plan_task(task)                            # TaskResult: status, message, passes, totals, terrain
    result, paths = solve_task_file("problems/ramp.yaml", "out/ramp")   # + result.json, terrain.npz, PNGs

Modules: :mod:`.spec` (schema, :class:`Task`), :mod:`.work` (:class:`TaskRun`, the task being
carried out, made of :mod:`.state`, :mod:`.own_work`, :mod:`.leads`, :mod:`.transits` and
:mod:`.working`: a working pass through the single-pass solver and
:func:`dynamics.multipass.working_pass`, the pass order), :mod:`.records` (the steps), :mod:`.geometry`,
:mod:`.cable`, :mod:`.ramp` (the two tasks), :mod:`.result` (TaskResult), :mod:`.files` (its
result.json and terrain.npz), :mod:`.plots` (the PNGs). Either kind of spec file: :mod:`planner.run`.
"""

from __future__ import annotations

import itertools
import logging
from pathlib import Path

import numpy as np

from planner.errors import SpecError
from planner.io import check_output_dir
from planner.problem import with_overrides
from planner.spec.loader import validate_spec
from planner.spec.reading import read_spec_data
from planner.tasks.cable import plan_cable_burial
from planner.tasks.files import task_result_from_files, write_task_result
from planner.tasks.ramp import plan_ramp
from planner.tasks.result import TaskResult
from planner.tasks.spec import TASK_KINDS, Task
from planner.tasks.records import TaskFailed
from planner.tasks.work import TaskRun

_log = logging.getLogger(__name__)


def step_line(index: int, record) -> str:
    """One line on a completed step of a task (``--progress``): its number, kind, length, time and message."""
    path = np.asarray(record.path)
    length = float(np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1).sum()) if len(path) > 1 else 0.0
    return f"step {index}: {record.kind}, {length:.2f} m, {record.duration:.0f} s -- {record.message}"


def plan_task(task: Task, on_record=None) -> TaskResult:
    """Carry out ``task`` pass by pass; an impossible task ends with status infeasible and why (never raises).

    ``on_record(record)``, if given, is called with each step (transit, working pass, lay)
    as soon as it is done: the hook behind ``trenchplan solve --progress`` on a task.
    """
    status, message, block = "success", "", {}
    try:
        run = TaskRun(task, on_record=on_record)
    except TaskFailed as exc:
        return TaskResult(task.name, task.kind, exc.status, exc.message, task.to_dict(), [], {}, exc.details)
    try:
        block = (plan_cable_burial if task.kind == "cable_burial" else plan_ramp)(run)
    except TaskFailed as exc:
        status, message, block = exc.status, exc.message, exc.details
    totals = run.totals()
    if status == "success":
        kinds = [r.kind for r in run.records if r.kind != "transit"]
        counts = ", ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds))
        message = (f"{task.kind.replace('_', ' ')} done: {counts} pass(es), {totals['transits']} transit(s), "
                   f"{totals['time']:.0f} s")
        if task.kind == "cable_burial":
            message += f", least cover {1e3 * min(block['cover']):.1f} mm >= {1e3 * task.cable.cover:.1f} mm"
        else:
            message += (f", surface {1e3 * block['height_rms_error']:.1f} mm RMS from the target "
                        f"(tolerance {1e3 * task.ramp.tolerance:.1f} mm)")
    hm = run.height_map
    site = {"x_range": list(task.x_range), "y_range": list(task.y_range), "circles": [list(c) for c in task.circles],
            "polygons": [[list(p) for p in poly] for poly in task.polygons]}
    return TaskResult(task.name, task.kind, status, message, task.to_dict(), run.records, totals, block,
                      x=hm.x_nodes, y=hm.y_nodes, z=np.asarray(hm.z), z0=run.z0, site=site,
                      snapshots=run.snapshots)


def task_from_data(data, source: str = "<spec>", comment: str = "") -> Task:
    """Validate the plain data of a task spec (``task: cable_burial | ramp``) into a :class:`Task`; one SpecError line."""
    kind = data.get("task") if isinstance(data, dict) else None
    if kind not in TASK_KINDS:
        raise SpecError(f"{source}: task = {kind!r}: allowed {', '.join(TASK_KINDS)}", "task")
    return validate_spec(TASK_KINDS[kind], data, source, comment).to_task()


def load_task(path: str | Path) -> Task:
    """Read and validate a task spec file (``task: cable_burial | ramp``); every failure is one SpecError line."""
    data, comment, source = read_spec_data(path)
    return task_from_data(data, source, comment)


def solve_task(task: Task, out_dir: str | Path, *, plots: bool = True, progress: bool = False) -> tuple[TaskResult, dict]:
    """Carry out ``task`` and write terrain.npz, (``plots``) the PNGs and result.json into ``out_dir``.

    ``progress``: one INFO record per completed step (:func:`step_line`) on this module's logger.
    """
    on_record = None
    if progress:
        steps = itertools.count(1)

        def on_record(record):
            _log.info("%s", step_line(next(steps), record))

    result = plan_task(task, on_record=on_record)
    return result, write_task_result(result, out_dir, plots=plots)


def solve_task_file(spec_path: str | Path, out_dir: str | Path, *, plots: bool = True,
                    trench_model: str | None = None, progress: bool = False,
                    compile: bool | None = None) -> tuple[TaskResult, dict]:
    """Load a task spec, carry it out, write terrain.npz, (``plots``) the PNGs and result.json into ``out_dir``.

    An output folder that cannot be written and an invalid spec fail before any work.
    ``trench_model`` overrides the spec's reading of the trench model, ``compile`` its
    ``solver.compile``. Either kind of spec: :func:`planner.run.solve_file`.
    """
    check_output_dir(out_dir)
    task = with_overrides(load_task(spec_path), trench_model=trench_model, compile=compile)
    return solve_task(task, out_dir, plots=plots, progress=progress)


__all__ = ["Task", "TaskResult", "TASK_KINDS", "plan_task", "step_line", "task_from_data", "load_task", "solve_task",
           "solve_task_file", "write_task_result", "task_result_from_files"]
