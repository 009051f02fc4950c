"""Reading spec files: YAML 1.2 numbers, duplicate keys refused, every failure one :class:`SpecError` line.

Plain data only: the schema (:mod:`planner.spec.schema`) validates it, and
:mod:`planner.run` tells a single-pass spec from a multi-pass task by it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from planner.errors import SpecError
from planner.io import read_input_text


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads YAML 1.2 floats such as ``1e-3`` (YAML 1.1 reads them as strings)."""


def _mapping_without_duplicates(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    """A YAML mapping; a key given twice is an error (PyYAML would silently keep the last)."""
    seen = set()
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode):  # `? [a, b]` or `{a: 1}: 2`: unhashable in Python
            raise yaml.constructor.ConstructorError(None, None, "a key must be a plain name, not a list or mapping",
                                                    key_node.start_mark)
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)$|^[-+]?(?:\d+\.\d*|\.\d+)$|"
               r"^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$", re.X),
    list("-+0123456789."),
)


def leading_comment(text: str) -> str:
    """The comment block at the top of a spec (what it shows), without the ``#`` marks."""
    lines = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            lines.append(s.lstrip("#").strip())
        elif s or lines:
            break
    return " ".join(lines).strip()


def is_task_data(data: Any) -> bool:
    """True for spec data with a top-level ``task:`` key: a multi-pass task, not a single-pass spec.

    :mod:`planner.run` dispatches on it; :func:`parse_spec` uses it to refuse a task.
    """
    return isinstance(data, dict) and "task" in data


def read_yaml_text(text: str, source: str = "<spec>") -> Any:
    """Plain data of YAML text (YAML 1.2 floats, duplicate keys rejected); a one-line :class:`SpecError` if invalid."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(f"{source}:{where} invalid YAML: {problem}") from None
    except RecursionError:
        raise SpecError(f"{source}: invalid YAML: nested too deeply") from None


def read_spec_text(path: str | Path) -> str:
    """The text of a spec file (a regular file of at most :data:`planner.io.INPUT_KINDS`'s size); one-line :class:`SpecError`."""
    return read_input_text(path, "spec")


def read_yaml_file(path: str | Path) -> Any:
    """Plain data of a YAML file (see :func:`read_yaml_text`): sweep files and spec files alike."""
    return read_yaml_text(read_spec_text(path), str(path))


def read_spec_data(path: str | Path) -> tuple[Any, str, str]:
    """(YAML data, leading comment, source name) of a spec file, unvalidated; one-line :class:`SpecError`."""
    text = read_spec_text(path)
    return read_yaml_text(text, str(path)), leading_comment(text), str(path)


__all__ = ["read_yaml_text", "read_spec_text", "read_yaml_file", "read_spec_data", "leading_comment", "is_task_data"]
