"""The ``robust:`` key of a single-pass spec: the soils one schedule must work on (:mod:`planner.robust`).

::

    robust: [lunar, {file: soft.yaml}]                  # a list of soils (presets, files, overrides)
    robust: {soils: [lunar, {preset: toyoura, k_phi: 2.0e6}], objective: mean}
    robust:
      perturb: {k_phi: 30%, sinkage_exponent: 0.1, friction_angle_deg: 2}
      samples: 8          # Latin-hypercube samples around the spec's soil
      seed: 1
      objective: worst    # the worst scenario's objective (default), or mean
      nominal: true       # the spec's own soil is a scenario too (default)

A spread is absolute when it is a number, in the key's own unit (``friction_angle_deg`` in
degrees, ``k_phi`` in N/m^(n+2)), and relative when it is a string ``"P%"``: P percent of the
spec soil's value. A sampled field is uniform on [value - spread, value + spread], the fields
jointly a Latin hypercube of ``samples`` points (one per stratum of each field, seeded).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BeforeValidator, Strict, create_model, model_validator
from pydantic_core import PydanticCustomError

from dynamics.errors import ParameterError
from dynamics.params import DEG, Soil
from planner.errors import SoilFileError, SpecError
from planner.problem import Robust, Scenario
from planner.spec.fields import BadPreset, MissingKeys, Model, preset_name, ranged_int
from planner.spec.soil import SoilSpec, soil_mapping

#: Most scenarios a robust spec may have (the NLP grows linearly with them).
MAX_SCENARIOS = 32
#: The soil keys a ``perturb`` may spread: the numeric keys of a spec's ``soil`` (spec units).
PERTURB_KEYS = tuple(k for k, f in SoilSpec.model_fields.items()
                     if k not in ("preset", "file", "name", "source") and "bool" not in str(f.annotation))
_PERCENT = re.compile(r"^\s*(\d+(?:\.\d*)?|\.\d+)\s*%\s*$")
_SPREAD_RULE = "allowed a number >= 0 (absolute, in the key's unit) or 'P%' (relative, 0 <= P < 100)"


def parse_spread(v: Any) -> tuple[str, float]:
    """("abs", spread in the key's unit) or ("rel", fraction) from a spread as written; ValueError if neither."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        if math.isfinite(v) and v >= 0:
            return ("abs", float(v))
    elif isinstance(v, str):
        m = _PERCENT.match(v)
        if m and float(m.group(1)) < 100:
            return ("rel", float(m.group(1)) / 100)
    raise ValueError(_SPREAD_RULE)


def _spread(v: Any) -> tuple[str, float]:
    try:
        return parse_spread(v)
    except ValueError:
        raise PydanticCustomError("spread", _SPREAD_RULE) from None


Spread = Annotated[Any, AfterValidator(_spread)]
#: ``robust.perturb``: each numeric soil key, optionally a spread (unknown keys are errors naming these).
PerturbSpec = create_model("PerturbSpec", __base__=Model, **{k: (Spread | None, None) for k in PERTURB_KEYS})


def soils_list(v: Any) -> Any:
    """Let ``robust: [a, b]`` stand for ``robust: {soils: [a, b]}``."""
    return {"soils": v} if isinstance(v, list) else v


class RobustSpec(Model):
    """``robust``: ``soils`` (a list) or ``perturb`` with ``samples`` and ``seed``; ``objective``; ``nominal``."""

    soils: list[Annotated[SoilSpec, BeforeValidator(preset_name)]] | None = None
    perturb: PerturbSpec | None = None
    samples: ranged_int(1, MAX_SCENARIOS) | None = None
    seed: ranged_int(0, 2**32 - 1) = 0
    objective: Literal["worst", "mean"] = "worst"
    nominal: Annotated[bool, Strict()] = True

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.soils is None) == (self.perturb is None):
            raise PydanticCustomError("robust", "give soils (a list of soils) or perturb (spreads with samples), "
                                                "one of them")
        if self.perturb is not None:
            if self.samples is None:
                raise PydanticCustomError("robust", "perturb needs samples (how many soils to draw)")
            if not self.perturb.model_dump(exclude_none=True):
                raise PydanticCustomError("robust", "perturb names no soil key; allowed: " + ", ".join(PERTURB_KEYS))
        elif self.samples is not None:
            raise PydanticCustomError("robust", "samples goes with perturb, not with a list of soils")
        count = (len(self.soils) if self.soils is not None else self.samples) + int(self.nominal)
        if self.soils is not None and not self.soils:
            raise PydanticCustomError("robust", "soils is empty: list at least one soil")
        if count > MAX_SCENARIOS:
            raise PydanticCustomError("robust", f"{count} scenarios: allowed at most {MAX_SCENARIOS}")
        return self

    def build(self, soil: Soil, folder: Path, source: str) -> Robust:
        """The :class:`planner.problem.Robust` of this section around the spec's ``soil``; a SpecError names the key."""
        scenarios = [Scenario("nominal", soil)] if self.nominal else []
        if self.soils is not None:
            for i, s in enumerate(self.soils):
                scenarios.append(_listed(s, i, soil, folder, source))
        else:
            scenarios += sample_soils(soil, self.perturb.model_dump(exclude_none=True), self.samples, self.seed,
                                      source)
        names = [sc.name for sc in scenarios]
        scenarios = [sc if names.count(sc.name) == 1 else Scenario(f"{sc.name}#{j}", sc.soil, sc.changes)
                     for j, sc in enumerate(scenarios)]
        return Robust(tuple(scenarios), self.objective)


def _listed(spec: SoilSpec, i: int, base: Soil, folder: Path, source: str) -> Scenario:
    where = f"robust.soils[{i}]"
    try:
        soil = spec.build(folder)
    except ParameterError as exc:
        raise SpecError(f"{source}: {where}: {exc}", where) from None
    except (MissingKeys, BadPreset) as exc:
        raise SpecError(f"{source}: {where}: {exc}".replace("soil.preset", f"{where}.preset"), where) from None
    except SoilFileError as exc:
        raise SpecError(f"{source}: {where}: {exc}", where) from None
    overridden = bool(spec.overrides())
    name = (Path(spec.file).stem if spec.file is not None else spec.preset) if not overridden else None
    return Scenario(name or f"soils[{i}]", soil, changes(base, soil))


def changes(base: Soil, soil: Soil) -> tuple[tuple[str, float], ...]:
    """The numeric spec keys (spec units) in which ``soil`` differs from ``base``."""
    a, b = soil_mapping(base), soil_mapping(soil)
    return tuple((k, float(b[k])) for k in PERTURB_KEYS if k in b and b[k] != a[k])


def latin_hypercube(samples: int, dims: int, seed: int) -> np.ndarray:
    """``samples`` x ``dims`` points in [0, 1): each column takes one point in each of ``samples`` strata."""
    rng = np.random.default_rng(seed)
    return np.stack([(rng.permutation(samples) + rng.uniform(size=samples)) / samples for _ in range(dims)], axis=1)


def spread_interval(base: Soil, key: str, spread: tuple[str, float]) -> tuple[float, float]:
    """[lo, hi] of a spread key around ``base``, in the key's spec unit."""
    value = soil_mapping(base)[key]
    kind, s = spread
    half = s if kind == "abs" else abs(value) * s
    return value - half, value + half


def sample_soils(base: Soil, perturb: dict[str, tuple[str, float]], samples: int, seed: int,
                 source: str = "<spec>") -> list[Scenario]:
    """``samples`` soils around ``base``: the ``perturb`` keys (spec names, spreads as :func:`_spread`) on a
    seeded Latin hypercube; an interval that leaves the soil's range is a SpecError naming the key."""
    keys = list(perturb)
    bounds = {k: spread_interval(base, k, perturb[k]) for k in keys}
    for k, (lo, hi) in bounds.items():
        for v in (lo, hi):
            try:
                _with(base, {k: v})
            except ParameterError as exc:
                raise SpecError(f"{source}: robust.perturb.{k}: the spread reaches {v:g}, outside the soil's range: "
                                f"allowed {exc.allowed}", f"robust.perturb.{k}") from None
    u = latin_hypercube(samples, len(keys), seed)
    out = []
    for i in range(samples):
        values = {k: bounds[k][0] + (bounds[k][1] - bounds[k][0]) * u[i, d] for d, k in enumerate(keys)}
        try:
            soil = _with(base, values)
        except ParameterError as exc:  # fields that bound each other (the largest sinkage exponent)
            raise SpecError(f"{source}: robust.perturb: sample {i + 1} leaves the soil's range ({exc.field} = "
                            f"{exc.value:g}: allowed {exc.allowed}); narrow the spreads", "robust.perturb") from None
        out.append(Scenario(f"sample-{i + 1}", soil, tuple((k, float(values[k])) for k in keys)))
    return out


def _with(base: Soil, values: dict[str, float]) -> Soil:
    """``base`` with spec-key values (``friction_angle_deg`` in degrees)."""
    fields = {("friction_angle" if k == "friction_angle_deg" else k): (v * DEG if k == "friction_angle_deg" else v)
              for k, v in values.items()}
    return base.replace(**fields)


__all__ = ["MAX_SCENARIOS", "PERTURB_KEYS", "RobustSpec", "soils_list", "parse_spread", "PerturbSpec", "changes", "latin_hypercube",
           "spread_interval", "sample_soils"]
