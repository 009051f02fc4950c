"""The options sections a single-pass spec and a task spec share: constraints, objective, sinkage, solver."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Strict, field_validator, model_validator
from pydantic_core import PydanticCustomError

from dynamics.branching import SHARPNESS_MAX, SHARPNESS_MIN
from dynamics.params import DEG, MIN_SINKAGE, Rover
from planner.problem import INF, Constraints, Interval, SolverOptions, Weights
from planner.spec.fields import Model, SlipAngleDeg, SlipRatio, pair_ordered, ranged, ranged_int


class ConstraintsSpec(Model):
    """Constraints; rates are per second of travel, ``null`` means none."""

    enforce_traction: Annotated[bool, Strict()] = True
    traction_margin: ranged(-1e4, 1e4, unit="N") | None = None
    traction_margin_fraction: ranged(-1.0, 1.0) | None = None
    slip_ratio_t: tuple[SlipRatio, SlipRatio] = (-1.0, 0.95)
    slip_angle_t_deg: tuple[SlipAngleDeg, SlipAngleDeg] = (-90.0, 90.0)
    slip_ratio_d: tuple[SlipRatio, SlipRatio] = (0.0, 0.9)
    rate_slip_ratio_t: ranged(0.0, lo_open=True, unit="1/s") | None = None
    rate_slip_angle_t_deg: ranged(0.0, lo_open=True, unit="deg/s") | None = None
    rate_slip_ratio_d: ranged(0.0, lo_open=True, unit="1/s") | None = None
    max_sinkage: ranged(0.0, 2.0, lo_open=True, unit="m") | None = None
    max_torque: ranged(0.0, lo_open=True, unit="N m") | None = None

    _order = field_validator("slip_ratio_t", "slip_angle_t_deg", "slip_ratio_d")(pair_ordered)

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


class ObjectiveSpec(Model):
    """Objective weights: profile match [1/m^2], smoothness of the rates, energy [1/J]."""

    # bounded: a weight of 1e300 overflows IPOPT's objective (Invalid_Number_Detected)
    profile: ranged(0.0, MAX_WEIGHT) = Weights.profile
    smoothness: ranged(0.0, MAX_WEIGHT) = Weights.smoothness
    energy: ranged(0.0, MAX_WEIGHT) = Weights.energy

    def build(self) -> Weights:
        return Weights(profile=self.profile, smoothness=self.smoothness, energy=self.energy)


class SinkageSpec(Model):
    """``mode: load`` (sinkages from the wheel loads) or ``mode: fixed`` with ``value`` [m] (the testbed)."""

    mode: Literal["load", "fixed"] = "load"
    value: ranged(MIN_SINKAGE, 1.0, unit="m") | None = None
    slip_sinkage: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _value_iff_fixed(self):
        if self.mode == "fixed" and self.value is None:
            raise PydanticCustomError("sinkage", "mode fixed needs a value [m]")
        if self.mode == "load" and self.value is not None:
            raise PydanticCustomError("sinkage", "value is only used with mode fixed")
        return self


_SO = SolverOptions()


class SolverSpec(Model):
    """Numerical options, see :class:`planner.problem.SolverOptions`."""

    model: Literal["closed-form", "reference"] = _SO.model
    sharpness: ranged(SHARPNESS_MIN, SHARPNESS_MAX) = _SO.sharpness
    max_iter: ranged_int(1, 100000) = _SO.max_iter
    tol: ranged(0.0, 1.0, lo_open=True, hi_open=True) = _SO.tol
    multistart: ranged_int(1, 1000) = _SO.multistart
    # bounded: 1e-300 fails on rounding (5e-15 N), 1e300 would pass anything
    verify_tol: ranged(1e-9, 0.1) = _SO.verify_tol
    print_level: ranged_int(0, 12) = _SO.print_level
    compile: Annotated[bool, Strict()] = _SO.compile

    def build(self) -> SolverOptions:
        return SolverOptions(**self.model_dump())


__all__ = ["ConstraintsSpec", "MAX_WEIGHT", "ObjectiveSpec", "SinkageSpec", "SolverSpec"]
