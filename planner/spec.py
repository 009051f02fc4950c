"""YAML problem specs: validated with pydantic, converted to a :class:`planner.problem.Problem`.

A spec is SI throughout; angles are in degrees in fields named ``*_deg`` and
become radians in the Problem. Unknown keys, wrong types and out-of-range
values are rejected with the YAML path and a one-line reason, e.g.::

    problems/x.yaml: constraints.slip_angle_t_deg[1] = 120: allowed [-90, 90] deg

Soil, wheel and rover are preset names from :mod:`dynamics.presets`, explicit
values, or a preset with overrides::

    soil: lunar                                  # a preset
    soil: {preset: lunar, cohesion: 500}         # a preset with an override
    soil: {file: soil.yaml}                      # a soil file (trenchplan calibrate --out)
    rover: {preset: k10-mini, wheel: {preset: k10-mini, width: 0.06}}

Range checks of physical parameters are the ones of :mod:`dynamics.params`
(one source of truth); their :class:`dynamics.errors.ParameterError` is
re-raised as :class:`SpecError` with the YAML path. See docs/planner_usage.md
for every key.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator, PrivateAttr, Strict,
                      field_validator, model_validator)
from pydantic_core import PydanticCustomError

from dynamics import presets
from dynamics.branching import SHARPNESS_MAX, SHARPNESS_MIN
from dynamics.errors import ParameterError
from dynamics.params import DEG, MAX_LOAD, MIN_LOAD, MIN_SINKAGE, Rover, Soil, Wheel
from dynamics.rover import WheelPosition, static_loads
from dynamics.trench import DEFAULT_TRENCH_MODEL
from planner import targets as tg
from planner.errors import SpecError
from planner.problem import (INF, WHEEL_POSITIONS, Constraints, Interval, Problem,
                             SolverOptions, Target, Weights)


# ---------------------------------------------------------------- value types

def _fmt(x: float) -> str:
    return "inf" if x == math.inf else "-inf" if x == -math.inf else f"{x:g}"


def _ranged(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False, hi_open: bool = False,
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


def _ranged_int(lo: int, hi: int):
    def check(v: int) -> int:
        if not lo <= v <= hi:
            raise PydanticCustomError("range", "allowed integers in [{lo}, {hi}]", {"lo": lo, "hi": hi})
        return v

    return Annotated[int, Strict(), AfterValidator(check)]


Real = _ranged()
Positive = _ranged(0.0, lo_open=True)
NonNegative = _ranged(0.0)
Length = _ranged(0.0, 100.0, lo_open=True, unit="m")
SlipRatio = _ranged(-1.0, 1.0, hi_open=True)
SlipAngleDeg = _ranged(-90.0, 90.0, unit="deg")


def _preset_name(v: Any) -> Any:
    """Let ``soil: lunar`` stand for ``soil: {preset: lunar}``."""
    return {"preset": v} if isinstance(v, str) else v


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _pair_ordered(v: tuple[float, float]) -> tuple[float, float]:
    if v[0] > v[1]:
        raise PydanticCustomError("order", "lower bound above upper bound")
    return v


# ---------------------------------------------------------------- physical parameters

class SoilSpec(_Model):
    """Soil: a preset name, explicit :class:`dynamics.params.Soil` fields, or a preset or file with overrides.

    ``file`` is a soil YAML file (the same keys, as written by ``trenchplan
    calibrate --out``; :mod:`planner.soil_file`), relative to the spec's folder.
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
            from planner.soil_file import load_soil_file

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
                raise _Missing("soil", missing)
            return Soil(**changes)
        base = _preset("soil", presets.soil, self.preset)
        source = changes.pop("source", None)
        if not changes:
            return base if source is None else base.replace(source=source)
        changed = ", ".join(sorted(changes))
        return base.replace(source=source or f"{base.source}; overridden in spec: {changed}", **changes)


class WheelSpec(_Model):
    """Wheel: a preset name, explicit :class:`dynamics.params.Wheel` fields, or a preset with overrides."""

    preset: str | None = None
    radius: Real | None = None
    width: Real | None = None
    grouser_height: Real | None = None
    grouser_tip_ratio: Real | None = None
    grouser_fill: Real | None = None
    name: str | None = None

    def build(self, path: str, base: Wheel | None = None) -> Wheel:
        """The Wheel; without a preset, overrides apply to ``base`` (the rover preset's wheel) if given."""
        changes = {k: v for k, v in self.model_dump(exclude={"preset"}).items() if v is not None}
        if self.preset is None and base is not None:
            return base.replace(**changes) if changes else base
        if self.preset is None:
            missing = [k for k in ("radius", "width") if k not in changes]
            if missing:
                raise _Missing(path, missing)
            return Wheel(**changes)
        base = _preset(path, presets.wheel, self.preset)
        return base.replace(**changes) if changes else base


class RoverSpec(_Model):
    """Rover: a preset name, explicit :class:`dynamics.params.Rover` fields, or a preset with overrides."""

    preset: str | None = None
    mass: Real | None = None
    wheelbase: Real | None = None
    track: Real | None = None
    cg_x: Real | None = None
    pivot_x: Real | None = None
    pivot_height: Real | None = None
    gravity: Real | None = None
    wheel: Annotated[WheelSpec, BeforeValidator(_preset_name)] | None = None
    name: str | None = None

    def build(self) -> Rover:
        changes = {k: v for k, v in self.model_dump(exclude={"preset", "wheel"}).items() if v is not None}
        if self.preset is None:
            missing = [k for k in ("mass", "wheelbase", "track", "wheel") if k not in changes and
                       not (k == "wheel" and self.wheel is not None)]
            if missing:
                raise _Missing("rover", missing)
            return Rover(wheel=self.wheel.build("rover.wheel"), **changes)
        base = _preset("rover", presets.rover, self.preset)
        if self.wheel is not None:
            changes["wheel"] = self.wheel.build("rover.wheel", base.wheel)
        return base.replace(**changes) if changes else base


class _Missing(Exception):
    def __init__(self, path: str, keys: list[str]):
        super().__init__(f"{path}: missing {', '.join(keys)} (needed without a preset)")
        self.path = path


class _BadPreset(Exception):
    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path


def _preset(path: str, getter, name: str):
    try:
        return getter(name)
    except presets.UnknownPreset as exc:
        allowed = str(exc).split("allowed", 1)[-1].strip()
        raise _BadPreset(f"{path}.preset", f"{path}.preset = '{name}': unknown preset, allowed {allowed}")


# ---------------------------------------------------------------- trench, target

#: Most stations a trench may have, however they are given (a count, or a spacing) [-].
MAX_STATIONS = 5000


class TrenchSpec(_Model):
    """Along-track layout: ``length`` [m], ``stations`` (count) or ``spacing`` [m], ``speed`` [m/s]."""

    length: Length
    stations: _ranged_int(2, MAX_STATIONS) | None = None
    spacing: Positive | None = None
    speed: _ranged(1e-6, 10.0, unit="m/s")  # a micrometre per second: slower overflows dt = dx / speed
    start: _ranged(-1e3, 1e3, unit="m") = 0.0

    @model_validator(mode="after")
    def _one_layout(self):
        if (self.stations is None) == (self.spacing is None):
            raise PydanticCustomError("layout", "give exactly one of stations (a count) or spacing [m]")
        if self.spacing is not None and self.spacing > self.length:
            raise PydanticCustomError("layout", "spacing must not exceed length")
        if self.spacing is not None and self.n_stations() > MAX_STATIONS:  # before any array is made
            least = self.length / (MAX_STATIONS - 1)
            raise PydanticCustomError("layout", f"spacing {self.spacing:g} m gives {self.n_stations():g} stations "
                                                f"over {self.length:g} m: allowed at most {MAX_STATIONS} "
                                                f"(a spacing above {least:.3g} m)")
        return self

    def n_stations(self) -> int:
        """Number of stations of :meth:`positions`, without making them."""
        if self.stations is not None:
            return self.stations
        n = int(math.floor(self.length / self.spacing + 1e-9))
        return n + 1 + (n * self.spacing < self.length - 1e-9)  # + the trench's end

    def positions(self) -> np.ndarray:
        """Station positions x [m], first at ``start``, last at ``start + length``."""
        if self.stations is not None:
            return self.start + np.linspace(0.0, self.length, self.stations)
        n = int(math.floor(self.length / self.spacing + 1e-9))
        x = self.start + self.spacing * np.arange(n + 1)
        if x[-1] < self.start + self.length - 1e-9:  # keep the trench's end as a station
            x = np.append(x, self.start + self.length)
        return x


class GridSpec(_Model):
    """Lateral grid of the target: ``half_width`` [m] (default from the wheel) and ``points``."""

    half_width: _ranged(0.0, 2.0, lo_open=True, unit="m") | None = None
    points: _ranged_int(3, 2001) = tg.DEFAULT_GRID_POINTS


Depth = _ranged(0.0, 1.0, lo_open=True, unit="m")
Width = _ranged(0.0, 2.0, lo_open=True, unit="m")
Offset = _ranged(-1.0, 1.0, unit="m")


class _TargetBase(_Model):
    grid: GridSpec = GridSpec()
    tolerance: _ranged(0.0, 1.0, lo_open=True, unit="m") | None = None  # RMS profile error; None: a third of the depth

    def depth_field(self) -> str:
        """The field that sets the target's depth (named when no trench of the wheel is that deep)."""
        return "depth"

    def y(self, wheel: Wheel) -> np.ndarray:
        return tg.lateral_grid(wheel, self.grid.half_width, self.grid.points)


def _bottom_below_top(m):
    if m.bottom_width >= m.width:
        raise PydanticCustomError("shape", "bottom_width must be below width (the width at the surface)")
    return m


class DepthWidthTarget(_TargetBase):
    """Trapezoid ``depth`` [m] deep, ``width`` [m] at the surface, flat ``bottom_width`` [m] (0 = pointed)."""

    kind: Literal["depth-width"]
    depth: Depth
    width: Width
    bottom_width: _ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    outside_weight: NonNegative = 0.0

    _check = model_validator(mode="after")(_bottom_below_top)

    def build(self, y, x) -> Target:
        return tg.depth_width_target(y, x, depth=self.depth, width=self.width, bottom_width=self.bottom_width,
                                     center_y=self.center_y, outside_weight=self.outside_weight)


class PolylineTarget(_TargetBase):
    """Piecewise-linear profile through ``points`` [[y, z], ...] [m], y increasing, z up."""

    def depth_field(self) -> str:
        return "points"

    kind: Literal["polyline"]
    points: list[tuple[_ranged(-2.0, 2.0, unit="m"), _ranged(-1.0, 1.0, unit="m")]]
    outside_weight: NonNegative = 0.0

    @field_validator("points")
    @classmethod
    def _increasing(cls, pts):
        if len(pts) < 2:
            raise PydanticCustomError("points", "need at least 2 points [y, z]")
        if any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise PydanticCustomError("points", "y must increase strictly from point to point")
        return pts

    def build(self, y, x) -> Target:
        return tg.polyline_target(y, x, self.points, outside_weight=self.outside_weight)


class OneSideTarget(_TargetBase):
    """Cable trench: trapezoid as depth-width, all displaced soil on ``pile_side`` (left or right)."""

    kind: Literal["one-side"]
    depth: Depth
    width: Width
    pile_side: Literal["left", "right"]
    bottom_width: _ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    clean_weight: NonNegative = 1.0

    _check = model_validator(mode="after")(_bottom_below_top)

    def build(self, y, x) -> Target:
        return tg.one_side_target(y, x, depth=self.depth, width=self.width, pile_side=self.pile_side,
                                  bottom_width=self.bottom_width, center_y=self.center_y,
                                  clean_weight=self.clean_weight)


class DepthRampTarget(_TargetBase):
    """Depth varying linearly along the trench from ``depth_start`` (at ``x_start``) to ``depth_end`` (at ``x_end``)."""

    kind: Literal["depth-ramp"]
    depth_start: Depth
    depth_end: Depth
    width: Width
    bottom_width: _ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    x_start: _ranged(-1e3, 1e3, unit="m") | None = None
    x_end: _ranged(-1e3, 1e3, unit="m") | None = None
    outside_weight: NonNegative = 0.0

    def depth_field(self) -> str:
        return "depth_end" if self.depth_end >= self.depth_start else "depth_start"

    _check = model_validator(mode="after")(_bottom_below_top)

    @model_validator(mode="after")
    def _ordered(self):
        if self.x_start is not None and self.x_end is not None and self.x_end <= self.x_start:
            raise PydanticCustomError("order", "x_end must be beyond x_start")
        return self

    def build(self, y, x) -> Target:
        return tg.depth_ramp_target(y, x, depth_start=self.depth_start, depth_end=self.depth_end, width=self.width,
                              bottom_width=self.bottom_width, center_y=self.center_y, x_start=self.x_start,
                              x_end=self.x_end, outside_weight=self.outside_weight)


TARGET_KINDS = {"depth-width": DepthWidthTarget, "polyline": PolylineTarget, "one-side": OneSideTarget,
                "depth-ramp": DepthRampTarget}

#: Target kinds renamed, and what to write instead (the loader's message).
RENAMED_KINDS = {"ramp": "renamed to 'depth-ramp' (a trench whose depth ramps along the pass); a ramp of piled "
                         "soil is a multi-pass task: 'task: ramp'"}
TargetSpec = Annotated[Union[DepthWidthTarget, PolylineTarget, OneSideTarget, DepthRampTarget],
                       Discriminator("kind")]


# ---------------------------------------------------------------- constraints, objective, options

class ConstraintsSpec(_Model):
    """Constraints; rates are per second of travel, ``null`` means none."""

    enforce_traction: Annotated[bool, Strict()] = True
    traction_margin: _ranged(-1e4, 1e4, unit="N") | None = None
    traction_margin_fraction: _ranged(-1.0, 1.0) | None = None
    slip_ratio_t: tuple[SlipRatio, SlipRatio] = (-1.0, 0.95)
    slip_angle_t_deg: tuple[SlipAngleDeg, SlipAngleDeg] = (-90.0, 90.0)
    slip_ratio_d: tuple[SlipRatio, SlipRatio] = (0.0, 0.9)
    rate_slip_ratio_t: _ranged(0.0, lo_open=True, unit="1/s") | None = None
    rate_slip_angle_t_deg: _ranged(0.0, lo_open=True, unit="deg/s") | None = None
    rate_slip_ratio_d: _ranged(0.0, lo_open=True, unit="1/s") | None = None
    max_sinkage: _ranged(0.0, 2.0, lo_open=True, unit="m") | None = None
    max_torque: _ranged(0.0, lo_open=True, unit="N m") | None = None

    _order = field_validator("slip_ratio_t", "slip_angle_t_deg", "slip_ratio_d")(_pair_ordered)

    @model_validator(mode="after")
    def _one_margin(self):
        if self.traction_margin is not None and self.traction_margin_fraction is not None:
            raise PydanticCustomError("margin", "give traction_margin [N] or traction_margin_fraction, not both")
        if not self.enforce_traction and (self.traction_margin is not None or
                                          self.traction_margin_fraction is not None):
            raise PydanticCustomError("margin", "a traction margin has no effect with enforce_traction: false")
        return self

    def build(self, rover: Rover) -> Constraints:
        margin = self.traction_margin or 0.0
        if self.traction_margin_fraction is not None:
            margin = self.traction_margin_fraction * rover.weight

        def opt(v, scale=1.0):
            return INF if v is None else v * scale

        return Constraints(
            traction_margin=margin,
            enforce_traction=self.enforce_traction,
            slip_ratio_t=Interval(*self.slip_ratio_t),
            slip_angle_t=Interval(self.slip_angle_t_deg[0] * DEG, self.slip_angle_t_deg[1] * DEG),
            slip_ratio_d=Interval(*self.slip_ratio_d),
            rate_slip_ratio_t=opt(self.rate_slip_ratio_t),
            rate_slip_angle_t=opt(self.rate_slip_angle_t_deg, DEG),
            rate_slip_ratio_d=opt(self.rate_slip_ratio_d),
            max_sinkage=opt(self.max_sinkage),
            max_torque=opt(self.max_torque),
        )


#: Largest objective weight [-]: 1e6 solves like 1 on the test specs, 1e300 overflows IPOPT.
MAX_WEIGHT = 1e6


class ObjectiveSpec(_Model):
    """Objective weights: profile match [1/m^2], smoothness of the rates, energy [1/J]."""

    # bounded: a weight of 1e300 overflows IPOPT's objective (Invalid_Number_Detected)
    profile: _ranged(0.0, MAX_WEIGHT) = Weights.profile
    smoothness: _ranged(0.0, MAX_WEIGHT) = Weights.smoothness
    energy: _ranged(0.0, MAX_WEIGHT) = Weights.energy

    def build(self) -> Weights:
        return Weights(profile=self.profile, smoothness=self.smoothness, energy=self.energy)


class SinkageSpec(_Model):
    """``mode: load`` (sinkages from the wheel loads) or ``mode: fixed`` with ``value`` [m] (the testbed)."""

    mode: Literal["load", "fixed"] = "load"
    value: _ranged(MIN_SINKAGE, 1.0, unit="m") | None = None
    slip_sinkage: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _value_iff_fixed(self):
        if self.mode == "fixed" and self.value is None:
            raise PydanticCustomError("sinkage", "mode fixed needs a value [m]")
        if self.mode == "load" and self.value is not None:
            raise PydanticCustomError("sinkage", "value is only used with mode fixed")
        return self


_SO = SolverOptions()


class SolverSpec(_Model):
    """Numerical options, see :class:`planner.problem.SolverOptions`."""

    model: Literal["closed-form", "reference"] = _SO.model
    sharpness: _ranged(SHARPNESS_MIN, SHARPNESS_MAX) = _SO.sharpness
    max_iter: _ranged_int(1, 100000) = _SO.max_iter
    tol: _ranged(0.0, 1.0, lo_open=True, hi_open=True) = _SO.tol
    multistart: _ranged_int(1, 1000) = _SO.multistart
    # bounded: 1e-300 fails on rounding (5e-15 N), 1e300 would pass anything
    verify_tol: _ranged(1e-9, 0.1) = _SO.verify_tol
    print_level: _ranged_int(0, 12) = _SO.print_level
    compile: Annotated[bool, Strict()] = _SO.compile

    def build(self) -> SolverOptions:
        return SolverOptions(**self.model_dump())


# ---------------------------------------------------------------- the spec

class _RoverSpec(_Model):
    """What a single-pass spec and a multi-pass task spec share: names, soil, rover, trenching wheel,
    where the spec came from, and the mapping of dynamics errors onto YAML paths."""

    name: str | None = None
    description: str | None = None
    soil: Annotated[SoilSpec, BeforeValidator(_preset_name)]
    rover: Annotated[RoverSpec, BeforeValidator(_preset_name)]
    trenching_wheel: WheelPosition

    _source: str = PrivateAttr(default="<spec>")
    _comment: str = PrivateAttr(default="")

    @property
    def source(self) -> str:
        return self._source

    def _soil_and_rover(self) -> tuple[Soil, Rover]:
        """Built soil (a ``file:`` relative to the spec's folder) and rover; a SpecError naming the YAML path."""
        try:
            return self.soil.build(Path(self._source).parent), self.rover.build()
        except ParameterError as exc:
            raise self._parameter_error(exc) from None
        except (_Missing, _BadPreset) as exc:
            raise SpecError(f"{self._source}: {exc}", exc.path) from None

    def _error(self, path: str, value, reason: str) -> SpecError:
        return SpecError(f"{self._source}: {path} = {_show(value)}: {reason}", path)

    def _parameter_error(self, exc: ParameterError) -> SpecError:
        """Map a dynamics field name (``soil.lunar.cohesion``, ``wheel.radius``) to its YAML path."""
        parts = exc.field.split(".")
        attr = parts[-1]
        if parts[0] == "soil":
            path = "soil." + (attr + "_deg" if attr == "friction_angle" else attr)
        elif parts[0] == "wheel":
            path = "rover.wheel." + attr
        else:
            path = exc.field
        return self._error(path, exc.value, f"allowed {exc.allowed}")


class Spec(_RoverSpec):
    """A validated problem spec. Build with :func:`load_spec`; convert with :meth:`to_problem`."""

    trench: TrenchSpec
    target: TargetSpec
    constraints: ConstraintsSpec = ConstraintsSpec()
    objective: ObjectiveSpec = ObjectiveSpec()
    sinkage: SinkageSpec = SinkageSpec()
    loads: Literal["static", "free-pivot"] = "static"
    trench_model: Literal["reference", "paper"] = DEFAULT_TRENCH_MODEL
    solver: SolverSpec = SolverSpec()

    def to_problem(self) -> Problem:
        """The typed :class:`Problem` (SI, radians). Raises :class:`SpecError` with the YAML path."""
        soil, rover = self._soil_and_rover()
        wheel = rover.wheel
        self._check_loads(rover)
        if self.sinkage.mode == "fixed" and not self.sinkage.value < wheel.diameter:
            raise self._error("sinkage.value", self.sinkage.value,
                              f"allowed (0, {wheel.diameter:g}) m (below the wheel diameter)")
        if self.loads == "free-pivot" and self.sinkage.mode != "load":
            raise self._error("loads", self.loads, "allowed static with sinkage mode fixed (a held wheel "
                              "carries what it carries); free-pivot needs mode load")
        x = self.trench.positions()
        y = self.target.y(wheel)
        try:
            target = self.target.build(y, x)
        except ValueError as exc:
            raise SpecError(f"{self._source}: target: {exc}", "target") from None
        self._check_reachable(target, wheel)
        target = dataclasses.replace(target, tolerance=self.target.tolerance)
        name = self.name or Path(self._source).stem
        return Problem(
            name=name,
            soil=soil,
            rover=rover,
            trenching_wheel=self.trenching_wheel,
            stations=tuple(float(v) for v in x),
            speed=self.trench.speed,
            target=target,
            constraints=self.constraints.build(rover),
            weights=self.objective.build(),
            sinkage_mode=self.sinkage.mode,
            fixed_sinkage=self.sinkage.value,
            slip_sinkage=self.sinkage.slip_sinkage,
            load_model=self.loads,
            trench_model=self.trench_model,
            solver=self.solver.build(),
            description=(self.description or self._comment).strip(),
        )

    def _check_loads(self, rover: Rover) -> None:
        """The rover's static wheel loads lie in the wheel model's load range (named as rover.mass, not load)."""
        loads = static_loads(rover).values()
        lo, hi = min(loads), max(loads)
        if lo < MIN_LOAD or hi > MAX_LOAD:
            raise self._error("rover.mass", rover.mass, f"its wheel loads ({lo:.3g}-{hi:.3g} N at gravity "
                                                        f"{rover.gravity:g} m/s^2) must lie in [{MIN_LOAD:g}, "
                                                        f"{MAX_LOAD:g}] N, the wheel model's range")

    def _check_reachable(self, target: Target, wheel: Wheel) -> None:
        """A target deeper than any trench this wheel can dig here is an error naming the limit.

        The exact soil-flow model never digs below the sinkage (depth <= h0),
        and takes h0 up to the wheel radius (the projection of eq. 1); a fixed
        sinkage (without slip-sinkage) or ``constraints.max_sinkage`` lowers
        that limit.
        """
        limits = [(wheel.radius, "the wheel radius: the soil-flow model takes sinkages up to r")]
        if self.sinkage.mode == "fixed" and not self.sinkage.slip_sinkage:
            limits.append((self.sinkage.value, "sinkage.value, the fixed sinkage"))
        max_sinkage = self.constraints.build(self.rover.build()).max_sinkage
        if math.isfinite(max_sinkage):
            limits.append((max_sinkage, "constraints.max_sinkage"))
        limit, why = min(limits, key=lambda lw: lw[0])
        deepest = target.depth
        if not deepest > 0:  # e.g. center_y beyond the grid: nothing to dig, a "success" would be silent
            raise SpecError(f"{self._source}: target: no point of it lies below the surface on the lateral grid "
                            f"(y in [{min(target.y):.3g}, {max(target.y):.3g}] m): move it (center_y) or widen "
                            f"target.grid.half_width", "target")
        if deepest > limit:
            field = self.target.depth_field()
            where = (f"target.{field} = {_show(getattr(self.target, field))}" if field != "points"
                     else f"target.points: deepest point {deepest:g} m below the surface")
            raise SpecError(f"{self._source}: {where}: deeper than any trench this wheel can dig here: allowed up "
                            f"to {limit:g} m ({why}; no trench is deeper than its sinkage)", f"target.{field}")



def _show(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, dict):
        return "{...}"
    return str(v)


#: Loader names re-exported from :mod:`planner.spec_loader` (imported lazily: the loader imports this schema).
_LOADER_NAMES = ("load_spec", "load_spec_text", "parse_spec", "load_problem")


def __getattr__(name: str):
    if name in _LOADER_NAMES:
        from planner import spec_loader

        return getattr(spec_loader, name)
    raise AttributeError(f"module 'planner.spec' has no attribute {name!r}")


__all__ = ["SpecError", "Spec", "load_spec", "load_spec_text", "parse_spec", "load_problem", "TARGET_KINDS",
           "WHEEL_POSITIONS"]
