"""Plans that survive the soil being other than assumed: robust schedules over soil scenarios.

    from planner.robust import solve, RobustSolver
    result = solve(problem)      # problem.robust set (a spec's robust: key); result.robust: every scenario

Modules: :mod:`.nlp` (one schedule, a station block per scenario, the soils as parameters),
:mod:`.solver` (:class:`RobustSolver`: the single-pass solver's steps on the robust NLP, every
scenario verified on the exact models), :mod:`.replan` (closed-loop replanning against a simulated rover)
and :mod:`.replan_output` (its files and ``trenchplan replan``). docs/robust.md.
"""

from planner.robust.nlp import RobustKey, RobustNLP, build_robust_nlp, robust_key, soil_inputs
from planner.robust.solver import RobustReport, RobustSolver, robust_verify, scenario_problem, solve
from planner.robust.replan import Noise, ReplanResult, replan

__all__ = ["RobustKey", "RobustNLP", "build_robust_nlp", "robust_key", "soil_inputs", "RobustReport", "RobustSolver",
           "robust_verify", "scenario_problem", "solve", "Noise", "ReplanResult", "replan"]
