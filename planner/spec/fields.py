"""The value types of the spec schema: ranged numbers, the strict model base, preset look-ups.

Every range is one line when violated (``allowed [lo, hi] unit``), named by the
YAML path the loader (:mod:`planner.spec.loader`) puts in front of it.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Strict
from pydantic_core import PydanticCustomError

from dynamics import presets


def _fmt(x: float) -> str:
    return "inf" if x == math.inf else "-inf" if x == -math.inf else f"{x:g}"


def ranged(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False, hi_open: bool = False,
            unit: str = ""):
    """A strict float (ints accepted) in [lo, hi] (brackets per openness); message 'allowed [lo, hi] unit'."""
    allowed = ("(" if lo_open or lo == -math.inf else "[") + f"{_fmt(lo)}, {_fmt(hi)}" + \
              (")" if hi_open or hi == math.inf else "]") + (f" {unit}" if unit else "")

    def check(v: float) -> float:
        bad = not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi)
        if bad:
            raise PydanticCustomError("range", "allowed {allowed}", {"allowed": allowed})
        return float(v)

    return Annotated[float, Strict(), AfterValidator(check)]


def ranged_int(lo: int, hi: int):
    def check(v: int) -> int:
        if not lo <= v <= hi:
            raise PydanticCustomError("range", "allowed integers in [{lo}, {hi}]", {"lo": lo, "hi": hi})
        return v

    return Annotated[int, Strict(), AfterValidator(check)]


Real = ranged()
Positive = ranged(0.0, lo_open=True)
NonNegative = ranged(0.0)
Length = ranged(0.0, 100.0, lo_open=True, unit="m")
SlipRatio = ranged(-1.0, 1.0, hi_open=True)
SlipAngleDeg = ranged(-90.0, 90.0, unit="deg")


def preset_name(v: Any) -> Any:
    """Let ``soil: lunar`` stand for ``soil: {preset: lunar}``."""
    return {"preset": v} if isinstance(v, str) else v


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def pair_ordered(v: tuple[float, float]) -> tuple[float, float]:
    if v[0] > v[1]:
        raise PydanticCustomError("order", "lower bound above upper bound")
    return v


def show(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, dict):
        return "{...}"
    return str(v)


class MissingKeys(Exception):
    def __init__(self, path: str, keys: list[str]):
        super().__init__(f"{path}: missing {', '.join(keys)} (needed without a preset)")
        self.path = path


class BadPreset(Exception):
    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path


def from_preset(path: str, getter, name: str):
    try:
        return getter(name)
    except presets.UnknownPreset as exc:
        allowed = str(exc).split("allowed", 1)[-1].strip()
        raise BadPreset(f"{path}.preset", f"{path}.preset = '{name}': unknown preset, allowed {allowed}")


__all__ = ["ranged", "ranged_int", "Real", "Positive", "NonNegative", "Length", "SlipRatio", "SlipAngleDeg",
           "preset_name", "Model", "pair_ordered", "show", "MissingKeys", "BadPreset", "from_preset"]
