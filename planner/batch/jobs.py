"""The problems of a batch: spec files, folders of specs and sweep points as :class:`Job` s, and their lanes.

Each spec is read here once (:func:`planner.run.from_data`) for its structure, by which the
problems are dealt to one lane per worker (:class:`Lanes`): a structure is built by one worker.
"""

from __future__ import annotations

import hashlib
from collections import deque
from pathlib import Path
from typing import Iterable

from planner import run
from planner.batch.records import Job, one_line
from planner.batch.sweep import dump_point, expand_sweep, is_sweep
from planner.errors import BatchError, SpecError
from planner.io import atomic_write_text, open_input
from planner.problem import Problem
from planner.schedule import structure_key
from planner.spec.reading import leading_comment, read_spec_text, read_yaml_text


def collect(inputs: Iterable[str | Path], out_dir: str | Path) -> list[Job]:
    """The problems named by ``inputs``; sweep points are written to ``DIR/<name>/spec.yaml``.

    A folder contributes its ``*.yaml`` / ``*.yml`` files (sorted, not
    recursive). A missing path raises :class:`BatchError`; a file that is not a
    valid spec becomes a job that fails with the spec's one-line error.
    """
    out = Path(out_dir)
    files: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            found = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
            if not found:
                raise BatchError(f"trenchplan batch: {item}: no *.yaml spec in this folder")
            files += found
        elif p.exists() or p.is_symlink():
            files.append(p)
        else:
            raise BatchError(f"trenchplan batch: {item}: no such spec file or folder")
    for f in files:  # before anything is written: a FIFO, a device or a huge file is bad input, not a problem
        open_input(f, "spec").close()
    jobs: list[Job] = []
    used: set[str] = set()

    def unique(name: str) -> str:
        base, i = name, 2
        while name in used:
            name, i = f"{base}-{i}", i + 1
        used.add(name)
        return name

    for f in files:
        try:
            text = read_spec_text(f)
            data = read_yaml_text(text, str(f))
        except SpecError as exc:
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), error=str(exc)))
            continue
        if not is_sweep(data):
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), _sha(text), **_group(data, text, f)))
            continue
        try:
            sweep = expand_sweep(data, str(f))
        except SpecError as exc:
            name = unique(f.stem)
            jobs.append(Job(name, str(f), str(out / name), error=str(exc)))
            continue
        for point in sweep.points:
            name = unique(point.name)
            text = dump_point(point, sweep)
            spec_path = out / name / "spec.yaml"
            if not (spec_path.is_file() and _text_or_none(spec_path) == text):
                atomic_write_text(spec_path, text)
            jobs.append(Job(name, str(spec_path), str(out / name), _sha(text), dict(point.values),
                            sweep.name, **_group(read_yaml_text(text, str(spec_path)), text, spec_path)))
    return jobs



def _text_or_none(path: Path) -> str | None:
    try:
        return read_spec_text(path)
    except SpecError:
        return None


def _sha(text: str) -> str:
    return hashlib.sha1(text.encode()).hexdigest()



def _group(data, text: str, path: Path) -> dict:
    """A spec's ``group`` (the structure tag of a single-pass problem; '' for a task) or its ``error``.

    The spec is read here once (:func:`planner.run.from_data`); one that does not load is a
    job whose worker records the one-line reason, ordered last.
    """
    try:
        planned = run.from_data(data, str(path), leading_comment(text))
    except Exception as exc:  # noqa: BLE001 - a spec the planner cannot read is that problem's error, not the batch's
        return {"error": one_line(exc)}
    return {"group": structure_key(planned).tag if isinstance(planned, Problem) else ""}



class Lanes:
    """One queue of problems per worker, grouped by structure, with work stealing.

    The structure groups are dealt to the lanes (largest first, onto the lane
    with the fewest problems), so each structure is built by one worker rather
    than by all of them; a worker whose lane runs dry takes the last problem of
    the longest lane. Jobs without a group (specs that do not load) are dealt
    one by one. Input order is kept within a group.
    """

    def __init__(self, jobs: list[Job], lanes: int):
        groups: dict[str, list[Job]] = {}
        for j in jobs:
            groups.setdefault(j.group or f"\0{j.name}", []).append(j)
        self.queues: list[deque[Job]] = [deque() for _ in range(max(lanes, 1))]
        for g in sorted(groups.values(), key=len, reverse=True):
            min(self.queues, key=len).extend(g)

    def next(self, lane: int) -> Job | None:
        if self.queues[lane]:
            return self.queues[lane].popleft()
        longest = max(self.queues, key=len)
        return longest.pop() if longest else None

    def __len__(self) -> int:
        return sum(map(len, self.queues))


__all__ = ["collect", "Lanes"]
