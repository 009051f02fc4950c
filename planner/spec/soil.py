"""Soils in specs and in files: the ``soil`` schema and the soil YAML files of ``trenchplan calibrate``.

A soil is a preset name, explicit :class:`dynamics.params.Soil` fields, or a preset or
file with overrides. A soil file is one YAML mapping with the keys of a spec's ``soil``
section (SI units, ``friction_angle_deg`` in degrees, ``name`` and ``source``), so one
schema validates both; comment lines on top say where the values come from. Written
atomically; read with the specs' YAML rules (:mod:`planner.spec.reading`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import yaml
from pydantic import Strict, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from dynamics import presets
from dynamics.errors import InputError, ParameterError
from dynamics.params import DEG, Soil
from dynamics.presets import SOILS
from planner.errors import SoilFileError
from planner.io import atomic_write_text, read_input_text
from planner.spec.fields import BadPreset, MissingKeys, Model, Real, from_preset
from planner.spec.reading import read_yaml_text


class SoilSpec(Model):
    """Soil: a preset name, explicit :class:`dynamics.params.Soil` fields, or a preset or file with overrides.

    ``file`` is a soil YAML file (the same keys, as written by ``trenchplan
    calibrate --out``; :func:`load_soil_file`), relative to the spec's folder.
    """

    preset: str | None = None
    file: str | None = None
    friction_angle_deg: Real | None = None
    cohesion: Real | None = None
    sinkage_exponent: Real | None = None
    k_c: Real | None = None
    k_phi: Real | None = None
    shear_modulus_x: Real | None = None
    shear_modulus_y: Real | None = None
    weight_density: Real | None = None
    c1: Real | None = None
    c2: Real | None = None
    rebound_ratio: Real | None = None
    slip_sinkage: Real | None = None
    exponent_driving: Real | None = None
    exponent_braking: Real | None = None
    exponent_lateral: Real | None = None
    modulus_lateral: Real | None = None
    grouser_thrust_fraction: Real | None = None
    sideways_contact: Annotated[bool, Strict()] | None = None
    side_crossing: Annotated[bool, Strict()] | None = None
    shear_resultant: Annotated[bool, Strict()] | None = None
    name: str | None = None
    source: str | None = None

    @model_validator(mode="after")
    def _one_base(self):
        if self.preset is not None and self.file is not None:
            raise PydanticCustomError("soil_base", "give preset or file, not both")
        return self

    def overrides(self) -> dict[str, float]:
        """Soil dataclass fields (SI, radians) set in the spec."""
        out = {k: v for k, v in self.model_dump(exclude={"preset", "file", "friction_angle_deg"}).items()
               if v is not None}
        if self.friction_angle_deg is not None:
            out["friction_angle"] = self.friction_angle_deg * DEG
        return out

    def build(self, folder: str | Path | None = None) -> Soil:
        """The Soil; a relative ``file`` is read from ``folder`` (the spec's folder; default the working one)."""
        changes = self.overrides()
        if self.file is not None:
            path = Path(self.file)
            if folder is not None and not path.is_absolute():
                path = Path(folder) / path
            base = load_soil_file(path)
            return base.replace(**changes) if changes else base
        if self.preset is None:
            required = ("friction_angle", "cohesion", "sinkage_exponent", "k_c", "k_phi",
                        "shear_modulus_x", "shear_modulus_y")
            missing = [k + ("_deg" if k == "friction_angle" else "") for k in required if k not in changes]
            if missing:
                raise MissingKeys("soil", missing)
            return Soil(**changes)
        base = from_preset("soil", presets.soil, self.preset)
        source = changes.pop("source", None)
        if not changes:
            return base if source is None else base.replace(source=source)
        changed = ", ".join(sorted(changes))
        return base.replace(source=source or f"{base.source}; overridden in spec: {changed}", **changes)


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
    text = read_input_text(path, "soil")  # a regular file of bounded size, or one line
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
    except (ParameterError, MissingKeys, BadPreset) as exc:
        raise SoilFileError(f"soil file '{path}': {exc}") from None


def soil_from_argument(value: str) -> Soil:
    """A ``--soil`` argument: a preset name, or a soil file (``.yaml``/``.yml`` or an existing file)."""
    if value in SOILS:
        return SOILS[value]
    if value.endswith((".yaml", ".yml")) or Path(value).is_file():
        return load_soil_file(value)
    if Path(value).is_dir():
        raise SoilFileError(f"soil = '{value}' is a folder: allowed a preset name or a soil file (.yaml)")
    return presets.soil(value)  # raises UnknownPreset with the allowed names


__all__ = ["SoilSpec", "SoilFileError", "soil_mapping", "write_soil_file", "load_soil_file", "soil_from_argument"]
