"""Validating spec data against the schema: pydantic's errors as one :class:`SpecError` line each.

Every failure names the file, the YAML path and the allowed values, e.g.::

    problems/x.yaml: constraints.slip_angle_t_deg[1] = 120: allowed [-90, 90] deg
"""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Annotated, Any, Union

from pydantic import BaseModel, ValidationError

from planner.errors import SpecError
from planner.problem import Problem
from planner.spec.fields import show
from planner.spec.reading import is_task_data, leading_comment, read_spec_text, read_yaml_text
from planner.spec.schema import Spec
from planner.spec.target_kinds import RENAMED_KINDS, TARGET_KINDS, TargetBase, TargetSpec


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (("." if out else "") + str(part))
    return out


def _strip_tags(loc: tuple) -> tuple:
    """Drop the discriminator tag pydantic inserts after ``target`` (``target.ramp.width`` -> ``target.width``)."""
    out = []
    for i, part in enumerate(loc):
        if i > 0 and loc[i - 1] == "target" and part in TARGET_KINDS:
            continue
        if isinstance(part, str) and part.startswith("function-"):  # BeforeValidator wrappers
            continue
        out.append(part)
    return tuple(out)


def _unwrap(t):
    """Strip Optional[...] and Annotated[...] from a field annotation."""
    while True:
        origin = typing.get_origin(t)
        if origin is Annotated:
            inner = typing.get_args(t)[0]
            if typing.get_origin(inner) is Union and all(
                    isinstance(a, type) and issubclass(a, TargetBase) for a in typing.get_args(inner)):
                return TargetSpec
            t = inner
        elif origin in (Union, types.UnionType):
            if all(isinstance(a, type) and issubclass(a, TargetBase) for a in typing.get_args(t)):
                return TargetSpec
            args = [a for a in typing.get_args(t) if a is not type(None)]
            if len(args) != 1:
                return t
            t = args[0]
        else:
            return t


def _model_at(loc: tuple, root: type[BaseModel] = Spec):
    """The pydantic model class at ``loc`` (pydantic's loc, tags included) below ``root``, for listing allowed keys."""
    model: Any = root
    for part in loc:
        if model is TargetSpec:
            model = TARGET_KINDS.get(part)
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or part not in model.model_fields:
            return None
        model = _unwrap(model.model_fields[part].annotation)
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


_TYPE_REASONS = {
    "float_type": "expected a number", "float_parsing": "expected a number",
    "int_type": "expected an integer", "int_parsing": "expected an integer", "int_from_float": "expected an integer",
    "bool_type": "expected true or false", "bool_parsing": "expected true or false",
    "string_type": "expected a string", "tuple_type": "expected a list [lo, hi]",
    "list_type": "expected a list", "model_type": "expected a mapping", "dict_type": "expected a mapping",
    "model_attributes_type": "expected a mapping", "missing": "required key is missing",
    "finite_number": "expected a finite number",
}


def _reason(err: dict, root: type[BaseModel] = Spec) -> str:
    typ = err["type"]
    if typ == "extra_forbidden":
        model = _model_at(err["loc"][:-1], root)
        keys = ", ".join(model.model_fields) if model is not None else ""
        return "unknown key" + (f"; allowed: {keys}" if keys else "")
    if typ == "literal_error":
        return "allowed " + err.get("ctx", {}).get("expected", "").replace("'", "")
    if typ in ("union_tag_invalid", "union_tag_not_found"):
        return "kind must be one of " + ", ".join(TARGET_KINDS)
    if typ in ("too_short", "too_long"):
        return err["msg"].lower()
    return _TYPE_REASONS.get(typ, err["msg"])


def _format(err: dict, source: str, root: type[BaseModel] = Spec) -> str:
    loc = _strip_tags(err["loc"])
    where = _loc(loc) or "<top level>"
    if err["type"] in ("missing", "union_tag_not_found"):
        return f"{source}: {where}{'.kind' if err['type'] == 'union_tag_not_found' else ''}: {_reason(err, root)}"
    if err["type"] == "union_tag_invalid" and err.get("ctx", {}).get("tag") in RENAMED_KINDS:
        old = err["ctx"]["tag"]
        return f"{source}: {where}.kind = '{old}': {RENAMED_KINDS[old]}"
    if isinstance(err.get("input"), dict):  # a model-level rule: the path says enough
        return f"{source}: {where}: {_reason(err, root)}"
    return f"{source}: {where} = {show(err.get('input'))}: {_reason(err, root)}"


def validate_spec(root: type[BaseModel], data: Any, source: str = "<spec>", comment: str = ""):
    """Validate plain data (as loaded from YAML) into the pydantic model ``root``; raises :class:`SpecError`.

    ``root`` is :class:`planner.spec.Spec` or a task schema (:mod:`planner.tasks.spec`); the
    instance gets ``_source`` and ``_comment`` (the spec's leading comment).
    """
    if data is None:
        raise SpecError(f"{source}: empty spec")
    if not isinstance(data, dict):
        raise SpecError(f"{source}: expected a mapping of keys at the top level, got {type(data).__name__}")
    if "sweep" in data and "sweep" not in root.model_fields:  # before: "soil: required key is missing (and 5 more)"
        raise SpecError(f"{source}: sweep: a sweep file stands for many specs: solve it with trenchplan batch", "sweep")
    try:
        spec = root.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        first = errors[0]
        raise SpecError(_format(first, source, root) + more, _loc(_strip_tags(first["loc"]))) from None
    spec._source = source
    spec._comment = comment
    return spec


def parse_spec(data: Any, source: str = "<spec>", comment: str = "") -> Spec:
    """Validate plain data (as loaded from YAML) into a :class:`Spec`; raises :class:`SpecError`."""
    if is_task_data(data):
        raise SpecError(f"{source}: task = {show(data['task'])}: a multi-pass task spec; load it with "
                        f"planner.tasks.load_task (trenchplan solve does)", "task")
    return validate_spec(Spec, data, source, comment)


def load_spec_text(text: str, source: str = "<spec>") -> Spec:
    """Parse and validate YAML text."""
    return parse_spec(read_yaml_text(text, source), source, leading_comment(text))


def load_spec(path: str | Path) -> Spec:
    """Read and validate a YAML spec file; every failure is a one-line :class:`SpecError`."""
    return load_spec_text(read_spec_text(path), str(path))


def load_problem(path: str | Path) -> Problem:
    """``load_spec(path).to_problem()``."""
    return load_spec(path).to_problem()


__all__ = ["validate_spec", "parse_spec", "load_spec_text", "load_spec", "load_problem"]
