"""The ``trench`` and ``target`` sections of a single-pass spec: the station layout and the target kinds.

Each target kind builds its :class:`planner.problem.Target` with the builders of
:mod:`planner.spec.targets`; ``kind`` selects the class (:data:`TARGET_KINDS`).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Discriminator, field_validator, model_validator
from pydantic_core import PydanticCustomError

from dynamics.params import Wheel
from planner.problem import Target
import planner.spec.targets as tg
from planner.spec.fields import Length, Model, NonNegative, Positive, ranged, ranged_int


#: Most stations a trench may have, however they are given (a count, or a spacing) [-].
MAX_STATIONS = 5000


class TrenchSpec(Model):
    """Along-track layout: ``length`` [m], ``stations`` (count) or ``spacing`` [m], ``speed`` [m/s]."""

    length: Length
    stations: ranged_int(2, MAX_STATIONS) | None = None
    spacing: Positive | None = None
    speed: ranged(1e-6, 10.0, unit="m/s")  # a micrometre per second: slower overflows dt = dx / speed
    start: ranged(-1e3, 1e3, unit="m") = 0.0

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


class GridSpec(Model):
    """Lateral grid of the target: ``half_width`` [m] (default from the wheel) and ``points``."""

    half_width: ranged(0.0, 2.0, lo_open=True, unit="m") | None = None
    points: ranged_int(3, 2001) = tg.DEFAULT_GRID_POINTS


Depth = ranged(0.0, 1.0, lo_open=True, unit="m")
Width = ranged(0.0, 2.0, lo_open=True, unit="m")
Offset = ranged(-1.0, 1.0, unit="m")


class TargetBase(Model):
    grid: GridSpec = GridSpec()
    tolerance: ranged(0.0, 1.0, lo_open=True, unit="m") | None = None  # RMS profile error; None: a third of the depth

    def depth_field(self) -> str:
        """The field that sets the target's depth (named when no trench of the wheel is that deep)."""
        return "depth"

    def y(self, wheel: Wheel) -> np.ndarray:
        return tg.lateral_grid(wheel, self.grid.half_width, self.grid.points)


def _bottom_below_top(m):
    if m.bottom_width >= m.width:
        raise PydanticCustomError("shape", "bottom_width must be below width (the width at the surface)")
    return m


class DepthWidthTarget(TargetBase):
    """Trapezoid ``depth`` [m] deep, ``width`` [m] at the surface, flat ``bottom_width`` [m] (0 = pointed)."""

    kind: Literal["depth-width"]
    depth: Depth
    width: Width
    bottom_width: ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    outside_weight: NonNegative = 0.0

    _check = model_validator(mode="after")(_bottom_below_top)

    def build(self, y, x) -> Target:
        return tg.depth_width_target(y, x, depth=self.depth, width=self.width, bottom_width=self.bottom_width,
                                     center_y=self.center_y, outside_weight=self.outside_weight)


class PolylineTarget(TargetBase):
    """Piecewise-linear profile through ``points`` [[y, z], ...] [m], y increasing, z up."""

    def depth_field(self) -> str:
        return "points"

    kind: Literal["polyline"]
    points: list[tuple[ranged(-2.0, 2.0, unit="m"), ranged(-1.0, 1.0, unit="m")]]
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


class OneSideTarget(TargetBase):
    """Cable trench: trapezoid as depth-width, all displaced soil on ``pile_side`` (left or right)."""

    kind: Literal["one-side"]
    depth: Depth
    width: Width
    pile_side: Literal["left", "right"]
    bottom_width: ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    clean_weight: NonNegative = 1.0

    _check = model_validator(mode="after")(_bottom_below_top)

    def build(self, y, x) -> Target:
        return tg.one_side_target(y, x, depth=self.depth, width=self.width, pile_side=self.pile_side,
                                  bottom_width=self.bottom_width, center_y=self.center_y,
                                  clean_weight=self.clean_weight)


class DepthRampTarget(TargetBase):
    """Depth varying linearly along the trench from ``depth_start`` (at ``x_start``) to ``depth_end`` (at ``x_end``)."""

    kind: Literal["depth-ramp"]
    depth_start: Depth
    depth_end: Depth
    width: Width
    bottom_width: ranged(0.0, 2.0, unit="m") = 0.0
    center_y: Offset = 0.0
    x_start: ranged(-1e3, 1e3, unit="m") | None = None
    x_end: ranged(-1e3, 1e3, unit="m") | None = None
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


__all__ = ["MAX_STATIONS", "TrenchSpec", "GridSpec", "TargetBase", "DepthWidthTarget", "PolylineTarget",
           "OneSideTarget", "DepthRampTarget", "TARGET_KINDS", "RENAMED_KINDS", "TargetSpec"]
