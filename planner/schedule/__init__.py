"""The single-pass schedule solver: (s_t, beta_t, s_d) per station that digs the target trench with traction.

    from planner.schedule import solve, ScheduleSolver
    result = solve(problem)                     # a planner.result.Result, verified on the exact models
    solver = ScheduleSolver(problem)            # built once per structure, solves many problems of it

Modules, in the order a solve uses them: :mod:`.stage` (station-local CasADi Functions, built
once, shared by the NLP and the exact evaluation), :mod:`.evaluation` (the stage on schedules and
grids), :mod:`.compiled` (Functions compiled to C, opt-in), :mod:`.nlp` (structure key, layout, the
IPOPT NLP), :mod:`.starts` (grids, anchor stations, initial guesses), :mod:`.grid_search` (the exact
grid search), :mod:`.verify` (exact re-evaluation), :mod:`.diagnosis` (why there is no solution),
:mod:`.result_assembly` (the Result), :mod:`.solver` (:class:`ScheduleSolver`: starts, solves,
back-off, sharpness continuation, classification). Formulation and costs: docs/solver.md.
"""

from planner.result import WarmStart
from planner.schedule.diagnosis import station_limits
from planner.schedule.evaluation import grid_evaluation, station_objective, station_penalty
from planner.schedule.nlp import Z_SCALE, StructureKey, objective_terms_function, schedule_objective, structure_key
from planner.schedule.solver import BACKOFF_ROUNDS, BETA_ZERO, MIRROR_RTOL, ScheduleSolver, canonical_sign, solve
from planner.schedule.starts import coarse_grid

__all__ = ["ScheduleSolver", "solve", "canonical_sign", "MIRROR_RTOL", "BETA_ZERO", "WarmStart", "StructureKey",
           "structure_key", "coarse_grid", "grid_evaluation", "station_objective", "schedule_objective",
           "objective_terms_function", "station_penalty", "station_limits", "Z_SCALE", "BACKOFF_ROUNDS"]
