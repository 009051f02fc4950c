"""Soil YAML files: the fitted soil of ``trenchplan calibrate``, usable as ``soil: {file: ...}`` and ``--soil``.

A soil file is one YAML mapping with the keys of a spec's ``soil`` section
(:class:`planner.spec.SoilSpec`: SI units, ``friction_angle_deg`` in degrees,
``name`` and ``source``), so one schema validates both. Comment lines at the
top say where the values come from. Written atomically.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from dynamics.errors import InputError, ParameterError
from dynamics.params import DEG, Soil
from dynamics.presets import SOILS
from planner.errors import SoilFileError
from planner.io import atomic_write_text

#: Soil fields written to a file, in order (friction_angle is written in degrees).
_FIELDS = tuple(f for f in Soil.__dataclass_fields__)


def soil_mapping(soil: Soil) -> dict:
    """The soil as a spec ``soil`` mapping (plain floats/bools/strings, friction angle in degrees)."""
    out: dict = {}
    for name in _FIELDS:
        v = getattr(soil, name)
        if name == "friction_angle":
            out["friction_angle_deg"] = float(v) / DEG
        elif isinstance(v, bool) or isinstance(v, str):
            out[name] = v
        else:
            out[name] = float(v)
    return out


def write_soil_file(path: str | Path, soil: Soil, comment: str = "") -> Path:
    """Write ``soil`` to ``path`` (YAML, atomically); ``comment`` lines go on top as ``#`` lines."""
    head = "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines())
    body = yaml.safe_dump(soil_mapping(soil), sort_keys=False, allow_unicode=True)
    return atomic_write_text(path, head + body)


def load_soil_file(path: str | Path) -> Soil:
    """Read and validate a soil file; every failure is a one-line :class:`SoilFileError`."""
    from planner.spec import SoilSpec, _BadPreset, _Missing
    from planner.spec_loader import read_yaml_text

    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise SoilFileError(f"soil file '{path}': no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise SoilFileError(f"soil file '{path}': cannot read: {exc.__class__.__name__}") from None
    try:  # the specs' YAML reading: 1e6 is a number, a key given twice and deep nesting are errors
        data = read_yaml_text(text, f"soil file '{path}'")
    except InputError as exc:
        raise SoilFileError(str(exc)) from None
    if not isinstance(data, dict):
        raise SoilFileError(f"soil file '{path}': expected a mapping of soil keys")
    if "file" in data:
        raise SoilFileError(f"soil file '{path}': file = {data['file']!r}: a soil file cannot name another file")
    try:
        spec = SoilSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"]) or "<top level>"
        raise SoilFileError(f"soil file '{path}': {where}: {err['msg']}") from None
    try:
        return spec.build()
    except (ParameterError, _Missing, _BadPreset) as exc:
        raise SoilFileError(f"soil file '{path}': {exc}") from None


def soil_from_argument(value: str) -> Soil:
    """A ``--soil`` argument: a preset name, or a soil file (``.yaml``/``.yml`` or an existing file)."""
    if value in SOILS:
        return SOILS[value]
    if value.endswith((".yaml", ".yml")) or Path(value).is_file():
        return load_soil_file(value)
    if Path(value).is_dir():
        raise SoilFileError(f"soil = '{value}' is a folder: allowed a preset name or a soil file (.yaml)")
    from dynamics.presets import soil

    return soil(value)  # raises UnknownPreset with the allowed names
