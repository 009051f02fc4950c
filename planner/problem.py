"""The typed Problem: plain, immutable, picklable data in SI units.

A YAML spec (:mod:`planner.spec`) is validated and converted into a
:class:`Problem`; the solver (:mod:`planner.schedule`) consumes only this.
Everything here is numbers, tuples and the frozen parameter dataclasses of
:mod:`dynamics.params`, so a Problem pickles as is (the solver is rebuilt from
it wherever it is solved).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Literal

import numpy as np

from dynamics.params import Rover, Soil
from dynamics.rover import WHEEL_POSITIONS
from dynamics.trench import DEFAULT_TRENCH_MODEL, TRENCH_MODELS, check_trench_model

LOAD_MODELS: tuple[str, ...] = ("static", "free-pivot")

INF = math.inf


@dataclass(frozen=True)
class Interval:
    """Closed interval [lo, hi] in SI units (radians for angles)."""

    lo: float
    hi: float

    def contains(self, x: float, tol: float = 0.0) -> bool:
        return self.lo - tol <= x <= self.hi + tol


#: Default ``target.tolerance`` as a fraction of the target's depth [-]: a third, 4 mm RMS for a 12 mm
#: trench. Measured: the shipped problems (6-14 mm deep, K10 mini wheel) are reached within 0.4-1.23 mm
#: at their worst station (README), the test suite's library problems within 3 mm (a 10 mm cable
#: trench: 2.84 mm); a target the wheel cannot dig is missed by far more (a 45 mm target under 10 N:
#: 28 mm; the issue's 0.5 m target: 371 mm).
DEFAULT_TOLERANCE_FRACTION = 1 / 3


@dataclass(frozen=True)
class Target:
    """Target cross-section per station, sampled on a lateral grid.

    Attributes
    ----------
    y : tuple of float
        Lateral grid [m], positive to the right of travel, 0 at the wheel's
        footprint centre on the undisturbed surface (as the trench model).
    z : tuple of tuple of float
        Target height z[station][j] at y[j] [m], 0 = undisturbed surface, up.
    weight : tuple of float
        Per-grid-point weight of the profile mismatch [-] (e.g. 0 where the
        target does not care).
    kind : str
        The spec's target kind, for reports ("depth-width", "polyline",
        "one-side", "depth-ramp", "pile").
    tolerance : float or None
        Largest RMS profile error (achieved - target, weighted over the
        lateral grid) at any station for the target to count as reached [m];
        a verified schedule beyond it ends ``target-not-reached``. None:
        :data:`DEFAULT_TOLERANCE_FRACTION` of the target's depth, or of its
        height for a pile target (:attr:`rms_tolerance`).
    """

    y: tuple[float, ...]
    z: tuple[tuple[float, ...], ...]
    weight: tuple[float, ...]
    kind: str = "polyline"
    tolerance: float | None = None

    def z_array(self) -> np.ndarray:
        return np.asarray(self.z, dtype=float)

    @property
    def depth(self) -> float:
        """Depth of the target's deepest point below the surface, over all stations [m] (0 if none)."""
        z = self.z_array()
        return max(float(-z.min()), 0.0) if z.size else 0.0

    @property
    def height(self) -> float:
        """Height of the target's highest point above the surface, over all stations [m] (0 if none)."""
        z = self.z_array()
        return max(float(z.max()), 0.0) if z.size else 0.0

    @property
    def relief(self) -> tuple[float, str]:
        """The target's larger extent from the surface [m] and its name: its ``depth`` (a trench) or
        its ``height`` (a pile, as the multi-pass backfill and ramp passes ask for)."""
        return (self.depth, "depth") if self.depth >= self.height else (self.height, "height")

    @property
    def rms_tolerance(self) -> float:
        """``tolerance``, or by default :data:`DEFAULT_TOLERANCE_FRACTION` of the :attr:`relief` [m]."""
        return self.tolerance if self.tolerance is not None else DEFAULT_TOLERANCE_FRACTION * self.relief[0]


@dataclass(frozen=True)
class Constraints:
    """Constraints of the schedule NLP (SI; ``INF`` for none).

    Attributes
    ----------
    traction_margin : float
        Minimum net traction in the direction of travel [N]; a spec's fraction
        of weight is converted to newtons. Ignored when ``enforce_traction`` is
        False (the testbed, where a carriage drives the wheel).
    slip_ratio_t, slip_angle_t, slip_ratio_d : Interval
        Bounds of the trenching wheel's slip ratio [-] and slip angle [rad] and
        of the driving wheels' slip ratio [-].
    rate_slip_ratio_t, rate_slip_angle_t, rate_slip_ratio_d : float
        Rate limits [1/s], [rad/s], [1/s] between consecutive stations.
    max_sinkage : float
        Maximum sinkage of any wheel [m].
    max_torque : float
        Maximum driving torque magnitude per wheel [N m].
    """

    traction_margin: float = 0.0
    enforce_traction: bool = True
    slip_ratio_t: Interval = Interval(-1.0, 0.95)
    slip_angle_t: Interval = Interval(-math.pi / 2, math.pi / 2)
    slip_ratio_d: Interval = Interval(0.0, 0.9)
    rate_slip_ratio_t: float = INF
    rate_slip_angle_t: float = INF
    rate_slip_ratio_d: float = INF
    max_sinkage: float = INF
    max_torque: float = INF


@dataclass(frozen=True)
class Weights:
    """Objective weights: profile mismatch [1/m^2], rate smoothness, wheel energy [1/J]."""

    profile: float = 1.0
    smoothness: float = 1e-3
    energy: float = 0.0


@dataclass(frozen=True)
class SolverOptions:
    """Numerical options of the schedule NLP.

    Attributes
    ----------
    model : str
        Wheel evaluation model used in the NLP ("closed-form" or "reference").
    sharpness : float
        Sharpness of the smooth variant used by the NLP (see dynamics.branching).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT tolerance.
    multistart : int
        Starts from the exact coarse (s_t, beta_t, s_d) grid: grid points per anchor
        station (half that from the second anchor on) and fallback schedules
        (:mod:`planner.schedule.starts`); at least 1. A matching ``warm_start`` replaces them.
    verify_tol : float
        Tolerance of the exact-model verification [N for traction, m for sinkage,
        N m for torque, relative for bounds].
    print_level : int
        IPOPT print level.
    compile : bool
        Evaluate the NLP's per-station derivative Functions as C compiled with the
        system compiler (:mod:`planner.schedule.compiled`, cached on disk; ~4-7 s per structure
        the first time) instead of by casadi's SX virtual machine: same numbers, the
        100-station depth ramp ~3.4x faster. Without a compiler: a warning, uncompiled.
    """

    model: str = "closed-form"
    sharpness: float = 1.0
    max_iter: int = 500
    tol: float = 1e-6
    multistart: int = 4
    verify_tol: float = 1e-3
    print_level: int = 0
    compile: bool = False


#: How a robust schedule weighs its scenarios: the worst scenario's objective (an epigraph variable) or the mean.
ROBUST_OBJECTIVES: tuple[str, ...] = ("worst", "mean")


@dataclass(frozen=True)
class Scenario:
    """One soil a robust schedule must work on.

    ``name``: a preset's or file's name, ``nominal`` for the spec's own soil, ``sample-K`` for a
    Latin-hypercube sample; ``changes``: the spec's soil fields this soil changes, as
    (spec key, value) pairs in the spec's units (``friction_angle_deg`` in degrees), for reports.
    """

    name: str
    soil: Soil
    changes: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Robust:
    """The scenarios of a robust schedule (:mod:`planner.robust`) and how they are weighed.

    One schedule (s_t, beta_t, s_d per station) must keep every constraint on every
    scenario's soil; ``objective`` "worst" minimises the largest scenario objective, "mean"
    their mean (docs/robust.md).
    """

    scenarios: tuple[Scenario, ...]
    objective: Literal["worst", "mean"] = "worst"

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise ValueError("robust: at least one scenario is needed")
        if self.objective not in ROBUST_OBJECTIVES:
            raise ValueError(f"robust.objective = {self.objective!r}: allowed {', '.join(ROBUST_OBJECTIVES)}")


@dataclass(frozen=True)
class Problem:
    """One schedule problem: who digs, where, toward which cross-section, under which limits.

    Attributes
    ----------
    name : str
        Spec name (for reports and output folders).
    soil : Soil
    rover : Rover
        Carries the wheel used at all four corners.
    trenching_wheel : str
        One of ``WHEEL_POSITIONS``.
    stations : tuple of float
        Along-track positions x [m] at which the schedule is defined, increasing.
    speed : float
        Forward speed of travel [m/s]; station times are ``x / speed``.
    target : Target
    constraints : Constraints
    weights : Weights
    sinkage_mode : "load" or "fixed"
        "load": sinkages follow from the wheel loads (an equality Fz(sinkage) =
        load per wheel); "fixed": the trenching wheel is held at
        ``fixed_sinkage`` as on the paper's testbed and carries what it carries.
    fixed_sinkage : float or None
        [m], required for ``sinkage_mode == "fixed"``.
    slip_sinkage : bool
        Apply the dissertation's slip-sinkage relation (eq. 3.29).
    load_model : "static" or "free-pivot"
        "static": the wheels carry the lever-rule loads of
        :func:`dynamics.rover.static_loads`; "free-pivot": each rocker is in
        moment equilibrium about its unactuated pivot, so the rocker moment
        moves +-M / wheelbase between its wheels
        (:func:`dynamics.rover.free_pivot_loads`; needs ``sinkage_mode == "load"``).
    trench_model : "reference" or "paper"
        The reading of the trench model the NLP plans on and the schedule is
        verified on (:mod:`dynamics.trench`; default the authors' implementation).
    solver : SolverOptions
    description : str
        The spec's comment on what it shows.
    robust : Robust or None
        The soils one schedule must work on (:mod:`planner.robust`); None: ``soil`` alone.
    """

    name: str
    soil: Soil
    rover: Rover
    trenching_wheel: str
    stations: tuple[float, ...]
    speed: float
    target: Target
    constraints: Constraints = field(default_factory=Constraints)
    weights: Weights = field(default_factory=Weights)
    sinkage_mode: Literal["load", "fixed"] = "load"
    fixed_sinkage: float | None = None
    slip_sinkage: bool = False
    load_model: Literal["static", "free-pivot"] = "static"
    trench_model: Literal["reference", "paper"] = DEFAULT_TRENCH_MODEL
    solver: SolverOptions = field(default_factory=SolverOptions)
    description: str = ""
    robust: Robust | None = None

    def __post_init__(self) -> None:
        if self.trenching_wheel not in WHEEL_POSITIONS:
            raise ValueError(f"trenching_wheel = {self.trenching_wheel!r}: allowed {', '.join(WHEEL_POSITIONS)}")
        if self.load_model not in LOAD_MODELS:
            raise ValueError(f"load_model = {self.load_model!r}: allowed {', '.join(LOAD_MODELS)}")
        if self.trench_model not in TRENCH_MODELS:
            raise ValueError(f"trench_model = {self.trench_model!r}: allowed {', '.join(TRENCH_MODELS)}")
        if self.load_model == "free-pivot" and self.sinkage_mode != "load":
            raise ValueError("load_model 'free-pivot' needs sinkage_mode 'load' (a held wheel carries what it carries)")
        if self.sinkage_mode == "fixed" and self.fixed_sinkage is None:
            raise ValueError("fixed_sinkage is required when sinkage_mode is 'fixed'")
        if len(self.target.z) != len(self.stations):
            raise ValueError("target.z needs one profile per station")

    @property
    def n_stations(self) -> int:
        return len(self.stations)

    @property
    def x(self) -> np.ndarray:
        """Station positions [m]."""
        return np.asarray(self.stations, dtype=float)

    @property
    def t(self) -> np.ndarray:
        """Station times [s]."""
        return self.x / self.speed

    def to_dict(self) -> dict:
        """Plain-data form (JSON-able apart from infinities); ``robust`` only when there are scenarios."""
        d = asdict(self)
        if self.robust is None:
            del d["robust"]
        return d

    @property
    def nominal(self) -> "Problem":
        """The problem on its own soil alone (``robust`` dropped)."""
        return replace(self, robust=None) if self.robust is not None else self


def with_overrides(planned, *, trench_model: str | None = None, compile: bool | None = None):
    """``planned`` (a :class:`Problem` or a multi-pass :class:`planner.tasks.Task`) with the command line's
    overrides: ``trench_model`` ("reference" or "paper") and ``compile`` (``solver.compile``); None keeps the spec's."""
    if trench_model is not None:
        planned = replace(planned, trench_model=check_trench_model(trench_model))
    if compile is not None:
        planned = replace(planned, solver=replace(planned.solver, compile=bool(compile)))
    return planned
