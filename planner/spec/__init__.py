"""YAML problem specs: read (:mod:`.reading`), validated with pydantic (:mod:`.schema`, :mod:`.loader`), typed.

A spec is SI throughout; angles are in degrees in fields named ``*_deg`` and become
radians in the :class:`planner.problem.Problem`. Unknown keys, wrong types and
out-of-range values are one line naming the YAML path and the allowed range::

    problems/x.yaml: constraints.slip_angle_t_deg[1] = 120: allowed [-90, 90] deg

Soil, wheel and rover are preset names from :mod:`dynamics.presets`, explicit values,
or a preset with overrides::

    soil: lunar                                  # a preset
    soil: {preset: lunar, cohesion: 500}         # a preset with an override
    soil: {file: soil.yaml}                      # a soil file (trenchplan calibrate --out)
    rover: {preset: k10-mini, wheel: {preset: k10-mini, width: 0.06}}

Range checks of physical parameters are those of :mod:`dynamics.params` (one source of
truth), re-raised with the YAML path. Modules: :mod:`.fields` (value types),
:mod:`.soil` (soils and soil files), :mod:`.rover`, :mod:`.target_kinds` (trench layout,
target kinds) with the target builders of :mod:`.targets`, :mod:`.options` (constraints,
objective, sinkage, solver), :mod:`.schema` (:class:`Spec`), :mod:`.loader`. Every key:
docs/planner_usage.md. A file of either kind (single-pass or task): :mod:`planner.run`.
"""

from planner.errors import SoilFileError, SpecError
from planner.problem import WHEEL_POSITIONS
from planner.spec.loader import load_problem, load_spec, load_spec_text, parse_spec, validate_spec
from planner.spec.options import ConstraintsSpec, ObjectiveSpec, SinkageSpec, SolverSpec
from planner.spec.reading import is_task_data, read_spec_data, read_spec_text, read_yaml_file, read_yaml_text
from planner.spec.rover import RoverSpec, WheelSpec
from planner.spec.schema import BaseSpec, Spec
from planner.spec.soil import SoilSpec, load_soil_file, soil_from_argument, soil_mapping, write_soil_file
from planner.spec.target_kinds import MAX_STATIONS, TARGET_KINDS, TargetSpec, TrenchSpec

__all__ = ["SpecError", "Spec", "BaseSpec", "load_spec", "load_spec_text", "parse_spec", "load_problem",
           "validate_spec", "TARGET_KINDS", "WHEEL_POSITIONS", "MAX_STATIONS", "TargetSpec", "TrenchSpec",
           "SoilSpec", "WheelSpec", "RoverSpec", "ConstraintsSpec", "ObjectiveSpec", "SinkageSpec", "SolverSpec",
           "SoilFileError", "load_soil_file", "write_soil_file", "soil_from_argument", "soil_mapping",
           "read_yaml_text", "read_yaml_file", "read_spec_text", "read_spec_data", "is_task_data"]
