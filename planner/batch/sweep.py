"""Sweep specs: one base spec expanded over a grid of values at spec field paths.

A sweep file has a single top-level key ``sweep``::

    sweep:
      name: k10-depths                  # optional; default: the file's stem
      base: k10-rear.yaml               # a spec file (relative to this file) or an inline spec mapping
      set:                              # optional: fixed changes applied to every point
        trench.stations: 9
      grid:                             # the cartesian product; the last key varies fastest
        soil.friction_angle_deg: [30, 35, 40]
        target.depth: [0.008, 0.010, 0.012]

Field paths are the YAML paths of the spec (the ones :class:`planner.spec.SpecError`
names, see docs/planner_usage.md): ``soil.friction_angle_deg``, ``rover.mass``,
``rover.wheel.width``, ``target.depth``, ``constraints.traction_margin``,
``constraints.slip_ratio_t[1]``, ``trench.speed``... A preset given by name
(``soil: toyoura``) becomes ``{preset: toyoura}`` before a field below it is set,
exactly as the spec reads it. Each point is an ordinary spec (validated by
:mod:`planner.spec` when it is solved, so a bad value fails that point alone,
naming the field and the allowed range); its name is ``<sweep name>-<index>``.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from planner.errors import SpecError
from planner.spec.reading import read_yaml_file

_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")
_SWEEP_KEYS = ("name", "base", "set", "grid")
#: Most points one sweep may have (each is a spec file and a solve): checked before any point is made.
MAX_SWEEP_POINTS = 10_000


@dataclass(frozen=True)
class SweepPoint:
    """One expanded spec: ``name``, the plain spec ``data`` and the grid ``values`` {path: value}."""

    name: str
    data: dict
    values: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep: name, source file, grid axes {path: values} and the expanded points (grid order)."""

    name: str
    source: str
    axes: dict[str, list]
    points: list[SweepPoint]


def is_sweep(data: Any) -> bool:
    """True when plain YAML data is a sweep (a mapping whose only key is ``sweep``)."""
    return isinstance(data, dict) and "sweep" in data


def parse_path(path: str) -> list[str | int]:
    """``"constraints.slip_ratio_t[1]"`` -> ``["constraints", "slip_ratio_t", 1]``; ValueError if malformed."""
    out: list[str | int] = []
    for part in path.split("."):
        m = _SEGMENT.match(part)
        if not m:
            raise ValueError(f"'{path}' is not a field path (keys joined by '.', list indices as [i])")
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def set_path(data: dict, path: str, value: Any) -> None:
    """Set ``value`` at the spec field ``path`` in ``data`` (in place), creating mappings as needed.

    A string standing for a preset (``soil: toyoura``) becomes ``{preset: toyoura}``
    when a field below it is set, as the spec's own reading of a preset name.
    """
    keys = parse_path(path)
    node: Any = data
    for i, k in enumerate(keys[:-1]):
        nxt = keys[i + 1]
        if isinstance(k, int):
            if not isinstance(node, list) or k >= len(node):
                raise ValueError(f"{path}: no list element [{k}] there")
            child = node[k]
        else:
            child = node.get(k)
            if child is None:
                child = node[k] = {} if isinstance(nxt, str) else None
            elif isinstance(child, str) and isinstance(nxt, str):
                child = node[k] = {"preset": child}
        here = ".".join(map(str, keys[:i + 1]))
        if isinstance(nxt, int) and not isinstance(child, list):
            raise ValueError(f"{path}: no list at '{here}' in the base spec (set the whole list)")
        if isinstance(nxt, str) and not isinstance(child, dict):
            raise ValueError(f"{path}: '{here}' is not a mapping in the base spec")
        node = child
    last = keys[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ValueError(f"{path}: no list element [{last}] in the base spec")
    elif not isinstance(node, dict):
        raise ValueError(f"{path}: not a mapping in the base spec")
    node[last] = value


def expand_sweep(data: dict, source: str = "<sweep>") -> Sweep:
    """Expand plain sweep data (as loaded from YAML) into its points; raises :class:`SpecError` (one line)."""
    body = data.get("sweep")
    if not isinstance(body, dict):
        raise SpecError(f"{source}: sweep: expected a mapping with keys {', '.join(_SWEEP_KEYS)}", "sweep")
    extra = sorted(set(data) - {"sweep"})
    if extra:
        raise SpecError(f"{source}: {extra[0]}: unknown key beside sweep; a sweep file has the one key sweep", extra[0])
    unknown = sorted(set(body) - set(_SWEEP_KEYS))
    if unknown:
        raise SpecError(f"{source}: sweep.{unknown[0]}: unknown key; allowed: {', '.join(_SWEEP_KEYS)}",
                        f"sweep.{unknown[0]}")
    name = body.get("name") or Path(source).stem
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name):
        raise SpecError(f"{source}: sweep.name = {name!r}: allowed letters, digits and _ . + -", "sweep.name")
    base = _base(body.get("base"), source)
    grid = body.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise SpecError(f"{source}: sweep.grid: expected a mapping of field paths to lists of values", "sweep.grid")
    axes: dict[str, list] = {}
    for path, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SpecError(f"{source}: sweep.grid.{path}: expected a non-empty list of values", f"sweep.grid.{path}")
        axes[str(path)] = values
    n_points = math.prod(len(v) for v in axes.values())
    if n_points > MAX_SWEEP_POINTS:
        raise SpecError(f"{source}: sweep.grid: {n_points:.3g} points: allowed at most {MAX_SWEEP_POINTS} "
                        "(split the sweep)", "sweep.grid")
    fixed = body.get("set") or {}
    if not isinstance(fixed, dict):
        raise SpecError(f"{source}: sweep.set: expected a mapping of field paths to values", "sweep.set")
    try:
        for path, value in fixed.items():
            set_path(base, str(path), value)
        base.pop("name", None)
        points = []
        combos = list(itertools.product(*axes.values()))
        width = max(3, len(str(len(combos) - 1)))
        for i, combo in enumerate(combos):
            spec = copy.deepcopy(base)
            values = dict(zip(axes, combo))
            for path, value in values.items():
                set_path(spec, path, value)
            point_name = f"{name}-{i:0{width}d}"
            spec = {"name": point_name, **spec}
            points.append(SweepPoint(point_name, spec, values))
    except ValueError as exc:
        raise SpecError(f"{source}: sweep: {exc}", "sweep") from None
    return Sweep(name, source, axes, points)


def _base(base: Any, source: str) -> dict:
    if isinstance(base, dict):
        return copy.deepcopy(base)
    if not isinstance(base, str):
        raise SpecError(f"{source}: sweep.base: expected a spec file name or an inline spec mapping", "sweep.base")
    path = Path(base)
    if not path.is_absolute():
        path = Path(source).parent / path
    data = read_yaml_file(path)
    if not isinstance(data, dict) or is_sweep(data):
        raise SpecError(f"{source}: sweep.base = '{base}': not a problem spec", "sweep.base")
    return data


def dump_point(point: SweepPoint, sweep: Sweep) -> str:
    """YAML text of one expanded spec, with a comment saying where it came from."""
    where = ", ".join(f"{k} = {v!r}" for k, v in point.values.items())
    return f"# {point.name}: point of the sweep {sweep.source} ({where})\n" + yaml.safe_dump(
        point.data, sort_keys=False, default_flow_style=None)


__all__ = ["MAX_SWEEP_POINTS", "Sweep", "SweepPoint", "is_sweep", "parse_path", "set_path", "expand_sweep",
           "dump_point"]
