"""The schema of a single-pass spec (:class:`Spec`), and what it shares with a task spec (:class:`BaseSpec`).

:meth:`Spec.to_problem` builds the typed :class:`planner.problem.Problem` (SI, radians),
checking what needs several sections at once (the wheel loads, the reachable depth);
a physical parameter out of range (:class:`dynamics.errors.ParameterError`) is re-raised
as a :class:`planner.errors.SpecError` naming its YAML path.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BeforeValidator, PrivateAttr

from dynamics.errors import ParameterError
from dynamics.params import MAX_LOAD, MIN_LOAD, Rover, Soil, Wheel
from dynamics.rover import WheelPosition, static_loads
from dynamics.trench import DEFAULT_TRENCH_MODEL
from planner.errors import SpecError
from planner.problem import Problem, Target
from planner.spec.fields import BadPreset, MissingKeys, Model, preset_name, show
from planner.spec.options import ConstraintsSpec, ObjectiveSpec, SinkageSpec, SolverSpec
from planner.spec.robust import RobustSpec, soils_list
from planner.spec.rover import RoverSpec
from planner.spec.soil import SoilSpec
from planner.spec.target_kinds import TargetSpec, TrenchSpec


class BaseSpec(Model):
    """What a single-pass spec and a multi-pass task spec share: names, soil, rover, trenching wheel,
    where the spec came from, and the mapping of dynamics errors onto YAML paths."""

    name: str | None = None
    description: str | None = None
    soil: Annotated[SoilSpec, BeforeValidator(preset_name)]
    rover: Annotated[RoverSpec, BeforeValidator(preset_name)]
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
        except (MissingKeys, BadPreset) as exc:
            raise SpecError(f"{self._source}: {exc}", exc.path) from None

    def _error(self, path: str, value, reason: str) -> SpecError:
        return SpecError(f"{self._source}: {path} = {show(value)}: {reason}", path)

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


class Spec(BaseSpec):
    """A validated problem spec. Build with :func:`load_spec`; convert with :meth:`to_problem`."""

    trench: TrenchSpec
    target: TargetSpec
    constraints: ConstraintsSpec = ConstraintsSpec()
    objective: ObjectiveSpec = ObjectiveSpec()
    sinkage: SinkageSpec = SinkageSpec()
    loads: Literal["static", "free-pivot"] = "static"
    trench_model: Literal["reference", "paper"] = DEFAULT_TRENCH_MODEL
    solver: SolverSpec = SolverSpec()
    robust: Annotated[RobustSpec, BeforeValidator(soils_list)] | None = None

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
            robust=None if self.robust is None else self.robust.build(soil, Path(self._source).parent, self._source),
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
            where = (f"target.{field} = {show(getattr(self.target, field))}" if field != "points"
                     else f"target.points: deepest point {deepest:g} m below the surface")
            raise SpecError(f"{self._source}: {where}: deeper than any trench this wheel can dig here: allowed up "
                            f"to {limit:g} m ({why}; no trench is deeper than its sinkage)", f"target.{field}")


__all__ = ["BaseSpec", "Spec"]
