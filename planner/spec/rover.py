"""Wheels and rovers in specs: a preset name, explicit fields, or a preset with overrides."""

from __future__ import annotations

from typing import Annotated

from pydantic import BeforeValidator

from dynamics import presets
from dynamics.params import Rover, Wheel
from planner.spec.fields import MissingKeys, Model, Real, from_preset, preset_name


class WheelSpec(Model):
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
                raise MissingKeys(path, missing)
            return Wheel(**changes)
        base = from_preset(path, presets.wheel, self.preset)
        return base.replace(**changes) if changes else base


class RoverSpec(Model):
    """Rover: a preset name, explicit :class:`dynamics.params.Rover` fields, or a preset with overrides."""

    preset: str | None = None
    mass: Real | None = None
    wheelbase: Real | None = None
    track: Real | None = None
    cg_x: Real | None = None
    pivot_x: Real | None = None
    pivot_height: Real | None = None
    gravity: Real | None = None
    wheel: Annotated[WheelSpec, BeforeValidator(preset_name)] | None = None
    name: str | None = None

    def build(self) -> Rover:
        changes = {k: v for k, v in self.model_dump(exclude={"preset", "wheel"}).items() if v is not None}
        if self.preset is None:
            missing = [k for k in ("mass", "wheelbase", "track", "wheel") if k not in changes and
                       not (k == "wheel" and self.wheel is not None)]
            if missing:
                raise MissingKeys("rover", missing)
            return Rover(wheel=self.wheel.build("rover.wheel"), **changes)
        base = from_preset("rover", presets.rover, self.preset)
        if self.wheel is not None:
            changes["wheel"] = self.wheel.build("rover.wheel", base.wheel)
        return base.replace(**changes) if changes else base


__all__ = ["WheelSpec", "RoverSpec"]
