"""Why a schedule problem has no solution: station-local limits certified on a fine exact grid.

Station-local limits (traction, lateral, torque, sinkage) are the same at
every station -- the physics does not depend on the target -- and a constant
schedule meets every rate limit, so a limit that no point of a fine exact grid
meets alone certifies infeasibility (up to the grid's resolution), and the
message names the violated group and by how much.
"""

from __future__ import annotations

import numpy as np

from dynamics.params import DEG
from planner.schedule.evaluation import grid_evaluation, station_penalty, station_violations
from planner.problem import Problem
from planner.schedule.starts import coarse_grid
from planner.schedule.verify import VerificationReport

#: (s_t, beta_t, s_d) points of the exact grid that certifies station-local infeasibility.
DIAGNOSIS_GRID = (21, 19, 11)

#: IPOPT return statuses that suggest an infeasible (smooth) problem.
_IPOPT_INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed", "Search_Direction_Becomes_Too_Small",
                     "Not_Enough_Degrees_Of_Freedom", "Error_In_Step_Computation")


def precheck(problem: Problem) -> str:
    """Infeasibility that needs no solver (an impossible fixed sinkage); "" if none."""
    c = problem.constraints
    if problem.sinkage_mode == "fixed" and problem.fixed_sinkage > c.max_sinkage:
        return (f"sinkage: fixed sinkage {problem.fixed_sinkage * 1e3:.3g} mm > max_sinkage "
                f"{c.max_sinkage * 1e3:.3g} mm")
    return ""


def fine_grid(problem: Problem) -> tuple[np.ndarray, dict]:
    """The diagnosis grid (:data:`DIAGNOSIS_GRID`) and its exact evaluation."""
    fine = coarse_grid(problem, *DIAGNOSIS_GRID)
    return fine, grid_evaluation(problem, fine, exact=True)


def station_limits(problem: Problem, grid: np.ndarray, ev: dict) -> list[str]:
    """Constraint groups no grid point meets even alone, with the best value reached (exact models)."""
    c = problem.constraints
    viol = station_violations(problem, ev)
    parts = []
    if np.nanmin(viol["traction"]) > 0:
        best = int(np.nanargmax(ev["net_traction"]))
        t = ev["net_traction"][best]
        parts.append(
            f"traction: best achievable net traction {t:.3g} N < margin {c.traction_margin:.3g} N at every "
            f"station (at s_t {grid[0, best]:.2f}, beta_t {grid[1, best] / DEG:.0f} deg, s_d "
            f"{grid[2, best]:.2f}, exact-model grid search); driving wheels can pull at most {np.nanmax(ev['driving_pull']):.3g} N "
            f"against at least {np.nanmin(ev['trenching_resistance']):.3g} N trenching resistance")
    if np.nanmin(viol["lateral"]) > 0:
        parts.append(f"lateral: the trenching wheel's side force exceeds the driving wheels' grip by at "
                     f"least {np.nanmin(viol['lateral']):.3g} N")
    if np.nanmin(viol["torque"]) > 0:
        parts.append(f"torque: smallest achievable wheel torque {np.nanmin(viol['torque']) + c.max_torque:.3g} N m "
                     f"> max_torque {c.max_torque:.3g} N m")
    if np.nanmin(viol["sinkage"]) > 0:
        z = np.nanmin(viol["sinkage"]) + c.max_sinkage
        parts.append(f"sinkage: smallest achievable sinkage {z * 1e3:.3g} mm > max_sinkage "
                     f"{c.max_sinkage * 1e3:.3g} mm")
    pen = station_penalty(problem, ev)
    if not parts and np.all(pen > 0):
        parts.append("traction, lateral, torque and sinkage limits: no grid point meets them together "
                     f"(least total violation {np.min(pen):.3g})")
    return parts


def station_limits_fine(problem: Problem) -> list[str]:
    """:func:`station_limits` on the diagnosis grid."""
    return station_limits(problem, *fine_grid(problem))


def failure(problem: Problem, status: str, iterations: int, report: VerificationReport) -> tuple[str, str]:
    """Status and message when IPOPT did not succeed (its return ``status`` after ``iterations``).

    "infeasible" needs evidence: a station-local limit that no point of the
    fine exact grid meets (module doc). Anything else is "not-converged" with
    IPOPT's return status.
    """
    limits = station_limits_fine(problem)
    if limits:
        return "infeasible", "; ".join(limits)
    if status in _IPOPT_INFEASIBLE:
        return "not-converged", (f"IPOPT returned {status} on the smooth model although the exact grid "
                                 f"has feasible points (raise solver.sharpness or multistart); at its last point "
                                 f"{report.message()}")
    # the last run's count, not the solve's total (the summary's, over every start): say which, and the limit
    runs = f"{iterations} iteration{'' if iterations == 1 else 's'} of its last run"
    return "not-converged", (f"IPOPT returned {status} after {runs} (solver.max_iter = {problem.solver.max_iter}); "
                             f"{report.message()}")


__all__ = ["DIAGNOSIS_GRID", "precheck", "fine_grid", "station_limits", "station_limits_fine", "failure"]
