"""Multi-pass tasks on a height map (issue 9): ``task: cable_burial`` and ``task: ramp``.

    from planner.tasks import load_task, plan_task, solve_task_file
    task = load_task("problems/cable-burial.yaml")      # validated, SI (SpecError: one line, exit 2)
    result = plan_task(task)                            # TaskResult: status, message, passes, totals, terrain
    result, paths = solve_task_file("problems/ramp.yaml", "out/ramp")   # + result.json, terrain.npz, PNGs

Modules: :mod:`.spec` (schema, :class:`Task`), :mod:`.work` (the task's state, working passes through
the single-pass solver and :func:`dynamics.multipass.working_pass`, transits through
:func:`planner.routes.plan_route`, the pass order), :mod:`.cable`, :mod:`.ramp` (the two tasks),
:mod:`.result` (TaskResult and its files), :mod:`.plots` (the PNGs).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.tasks.result import TaskResult, write_task_result
from planner.tasks.spec import TASK_KINDS, Task


def step_line(index: int, record) -> str:
    """One line on a completed step of a task (``--progress``): its number, kind, length, time and message."""
    import numpy as np

    path = np.asarray(record.path)
    length = float(np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1).sum()) if len(path) > 1 else 0.0
    return f"step {index}: {record.kind}, {length:.2f} m, {record.duration:.0f} s -- {record.message}"


def plan_task(task: Task, on_record=None) -> TaskResult:
    """Carry out ``task`` pass by pass; an impossible task ends with status infeasible and why (never raises).

    ``on_record(record)``, if given, is called with each step (transit, working pass, lay)
    as soon as it is done: the hook behind ``trenchplan solve --progress`` on a task.
    """
    from planner.tasks.cable import plan_cable_burial
    from planner.tasks.ramp import plan_ramp
    from planner.tasks.work import TaskFailed, TaskRun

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


def is_task_data(data) -> bool:
    """True for YAML data that describes a task (a top-level ``task:`` key)."""
    return isinstance(data, dict) and "task" in data


def is_task_file(path: str | Path) -> bool:
    """True if the spec file at ``path`` is a task spec (a one-line SpecError if it cannot be read)."""
    from planner.spec_loader import read_spec_data

    return is_task_data(read_spec_data(path)[0])


def load_task(path: str | Path) -> Task:
    """Read and validate a task spec file (``task: cable_burial | ramp``); every failure is one SpecError line."""
    from planner.spec_loader import read_spec_data, validate_spec

    data, comment, source = read_spec_data(path)
    kind = data.get("task") if isinstance(data, dict) else None
    from planner.spec import SpecError

    if kind not in TASK_KINDS:
        raise SpecError(f"{source}: task = {kind!r}: allowed {', '.join(TASK_KINDS)}", "task")
    spec = validate_spec(TASK_KINDS[kind], data, source, comment)
    return spec.to_task()


def solve_task_file(spec_path: str | Path, out_dir: str | Path, *, plots: bool = True,
                    trench_model: str | None = None, progress: bool = False,
                    compile: bool | None = None) -> tuple[TaskResult, dict]:
    """Load a task spec, carry it out, write terrain.npz, (``plots``) the PNGs and result.json into ``out_dir``.

    The library call behind ``trenchplan solve`` for ``task:`` specs; an output folder that
    cannot be written and an invalid spec fail before any work. ``trench_model`` overrides
    the spec's reading of the trench model, ``compile`` its ``solver.compile``.
    """
    from dataclasses import replace

    from planner.io import check_output_dir

    check_output_dir(out_dir)
    task = load_task(spec_path)
    if trench_model is not None:
        task = replace(task, trench_model=trench_model)
    if compile is not None:
        task = replace(task, solver=replace(task.solver, compile=bool(compile)))
    on_record = None
    if progress:
        import itertools
        import sys

        steps = itertools.count(1)

        def on_record(record):
            print(step_line(next(steps), record), file=sys.stderr, flush=True)

    result = plan_task(task, on_record=on_record)
    return result, write_task_result(result, out_dir, plots=plots)




__all__ = ["Task", "TaskResult", "TASK_KINDS", "plan_task", "step_line", "load_task", "is_task_data", "is_task_file",
           "solve_task_file",
           "write_task_result"]
