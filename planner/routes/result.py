"""The outcome of a route search as plain data (numpy arrays and floats: it pickles)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RoutePlan:
    """A transit route, or why there is none.

    Attributes
    ----------
    status : str
        ``"success"`` or ``"infeasible"``.
    message : str
        One line: what was found, or which check failed (start / goal invalid and why,
        or no route within the time limit).
    path : ndarray (M, 3)
        Poses [x m, y m, yaw rad] along the route, at most ``resolution`` apart
        (the propagator's sub-steps of the final controls); (0, 3) when infeasible.
    controls : ndarray (K, 2)
        Piecewise-constant controls [rim speed r omega m/s (negative: reverse), curvature 1/m].
    durations : ndarray (K,)
        Time each control is held [s].
    duration : float
        Total time [s] (nan when infeasible).
    length : float
        Distance driven [m] (nan when infeasible).
    energy : float or None
        Mechanical wheel energy [J] from the wheel model (None when infeasible).
    planning_time : float
        Wall-clock time of the whole search [s].
    stats : dict
        Plain numbers about the search: ``runs`` (solved count), ``ompl_time`` [s],
        ``shortcut_time`` [s], per-run ``raw_lengths`` / ``lengths`` [m] (nan: no route),
        ``best_run``, ``planner``, ``seed``.
    """

    status: str
    message: str
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    controls: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    durations: np.ndarray = field(default_factory=lambda: np.zeros(0))
    duration: float = float("nan")
    length: float = float("nan")
    energy: float | None = None
    planning_time: float = 0.0
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True for a route found and verified."""
        return self.status == "success"


__all__ = ["RoutePlan"]
