"""The result of a schedule solve: status, solver statistics, exact-model verification, stations.

:class:`Result` is plain data. ``to_dict()`` gives the JSON-able form written
to ``result.json`` (infinities and NaNs become ``null``); ``from_dict()`` reads
it back (round trip). Every per-station number is the EXACT-model value from
:mod:`planner.schedule.verify`, not the smooth model the NLP optimised.

Units: SI (m, N, N m, s); slip angles in the station rows are degrees
(``beta_t_deg``), as the key says.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Literal

from typing_extensions import TypedDict  # pydantic needs it on Python < 3.12

import numpy as np

from planner.errors import ResultDataError

#: ``target-not-reached``: verified on the exact models, but the trench is further from the target than
#: ``target.tolerance`` (RMS profile error) at some station.
STATUSES = ("success", "infeasible", "not-converged", "verification-failed", "target-not-reached")

#: Constraint groups checked by the verifier (and named in messages).
CONSTRAINT_GROUPS = ("traction", "bounds", "rates", "sinkage", "torque", "load-balance", "lateral")


@dataclass
class WarmStart:
    """Primal and dual starting point for the next solve of the same problem structure.

    Attributes
    ----------
    x, lam_x, lam_g : list of float
        IPOPT's primal solution and bound / constraint multipliers.
    structure : str
        Key of the NLP structure they belong to; a warm start from another
        structure is ignored by :class:`planner.schedule.ScheduleSolver`.
    sharpness : float or None
        Sharpness of the NLP they solve when it is a level of the sharpness
        continuation above ``solver.sharpness`` (None: ``solver.sharpness``).
    """

    x: list[float]
    lam_x: list[float] | None = None
    lam_g: list[float] | None = None
    structure: str = ""
    sharpness: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "WarmStart":
        return cls(**d)


@dataclass
class SolverStats:
    """IPOPT statistics of the best run (``wall_time`` [s] covers all multistart runs).

    ``objective`` is the NLP's (smooth) objective J of the returned run, at
    ``sharpness``, the sharpness of the continuation level that produced it
    (NaN if the schedule is not an NLP's). ``exact_objective`` is J of the
    returned schedule on the exact models; ``grid_exact_objective`` the least J
    the exact grid search (:mod:`planner.schedule.grid_search`) reaches under the same
    constraints (inf: no grid schedule meets them). ``schedule_source`` says
    where the schedule comes from: "nlp", "grid-search" (the grid's schedule was
    better on the exact models) or "diagnosis" (the least violating constant of
    an infeasibility certificate).

    ``iterations`` counts the IPOPT iterations of every run; it splits into
    ``iterations_one_station`` (the anchor stations solved alone, cheap:
    :mod:`planner.schedule.starts`), ``iterations_full`` (the full NLP from the starts,
    or from a warm start) and ``iterations_refinement`` (the warm full-size
    runs after it: exact back-off, sharpness continuation levels, the
    refinement of the exact grid search's schedule). docs/solver.md.
    """

    iterations: int = 0
    return_status: str = ""
    wall_time: float = 0.0
    objective: float = math.nan
    multistart_runs: int = 0
    exact_objective: float = math.nan
    grid_exact_objective: float = math.nan
    sharpness: float = math.nan
    schedule_source: str = "nlp"
    iterations_one_station: int = 0
    iterations_full: int = 0
    iterations_refinement: int = 0


@dataclass
class Verification:
    """Exact-model check: worst violation per constraint group (0 = satisfied).

    Units per group: traction, lateral, load-balance [N]; sinkage [m]; torque
    [N m]; bounds and rates [relative to the bound's span / the rate limit].
    """

    tolerance: float = 0.0
    worst_violation: float = 0.0
    worst_group: str = ""
    groups: dict[str, float] = field(default_factory=dict)


@dataclass
class Station:
    """One station of the schedule with its exact-model outcome.

    x [m], t [s], s_t [-], beta_t_deg [deg], s_d [-], sinkage (trenching wheel)
    [m], depth (trench, positive down) [m], shape, traction_margin (net traction
    minus the required margin) [N], torque (largest |torque| of the four
    wheels) [N m], profile_error (weighted RMS of achieved - target) [m],
    rocker_moment (nose-down, trenching rocker) [N m], sinkage_driving
    (deepest driving wheel) [m], net_traction [N], lateral_margin [N],
    load_shift (load a free rocker pivot would move onto the trenching wheel,
    +-rocker_moment / wheelbase; with ``load_model == "free-pivot"`` the shift
    it carries at the equilibrium) [N], sinkage_free_pivot (the trenching
    wheel's sinkage under that load; free-pivot: = sinkage) [m].
    """

    x: float
    t: float
    s_t: float
    beta_t_deg: float
    s_d: float
    sinkage: float
    depth: float
    shape: str
    traction_margin: float
    torque: float
    profile_error: float
    rocker_moment: float
    sinkage_driving: float
    net_traction: float = math.nan
    lateral_margin: float = math.nan
    load_shift: float = math.nan
    sinkage_free_pivot: float = math.nan


@dataclass
class Profiles:
    """Lateral grid y [m] and target / achieved heights z[station][j] [m] (exact model)."""

    y: list[float]
    target: list[list[float]]
    achieved: list[list[float]]


@dataclass
class ScenarioOutcome:
    """One soil scenario of a robust schedule, on the exact models.

    ``changes``: the spec's soil fields this soil changes (spec keys and units, e.g.
    ``friction_angle_deg``); ``status``: "success", "verification-failed" (a constraint group
    fails on this soil) or "target-not-reached"; ``rms_error``: the worst station's RMS profile
    error [m]; ``least_traction_margin``: min over stations of net traction - required margin [N];
    ``depth`` [m] and ``achieved`` (heights z[station][j] [m]) the trench it digs. The
    ``nominal_*`` fields: the same for the schedule optimised on the spec's soil alone (NaN if
    there is none).
    """

    name: str
    changes: dict[str, float]
    status: str
    message: str
    rms_error: float
    least_traction_margin: float
    exact_objective: float
    depth: list[float]
    achieved: list[list[float]]
    nominal_status: str = ""
    nominal_rms_error: float = math.nan
    nominal_least_traction_margin: float = math.nan


@dataclass
class RobustSummary:
    """What a robust schedule does on each of its soils (:mod:`planner.robust`).

    ``objective``: "worst" or "mean"; ``soil_inputs``: the soil fields the scenarios differ in
    (NLP parameters); ``nominal_schedule``: the schedule optimised on the spec's soil alone,
    rows ``s_t``, ``beta_t_deg``, ``s_d`` (empty if that solve found none).
    """

    objective: str
    scenarios: list[ScenarioOutcome]
    soil_inputs: list[str] = field(default_factory=list)
    nominal_schedule: dict[str, list[float]] = field(default_factory=dict)

    @property
    def all_success(self) -> bool:
        return all(s.status == "success" for s in self.scenarios)


class _IntervalView(TypedDict, total=False):
    lo: float | None
    hi: float | None


class _ConstraintsView(TypedDict, total=False):
    traction_margin: float | None
    enforce_traction: bool
    slip_ratio_t: _IntervalView
    slip_angle_t: _IntervalView
    slip_ratio_d: _IntervalView
    rate_slip_ratio_t: float | None
    rate_slip_angle_t: float | None
    rate_slip_ratio_d: float | None
    max_sinkage: float | None
    max_torque: float | None


class _TargetView(TypedDict, total=False):
    weight: list[float | None]


class ProblemView(TypedDict, total=False):
    """The keys of :meth:`planner.problem.Problem.to_dict` a result's readers use, with their types.

    ``Result.problem`` is the whole dict; when read back (:meth:`Result.from_dict`)
    these keys are type-checked and the others kept as they are.
    """

    speed: float | None
    target: _TargetView
    constraints: _ConstraintsView


@dataclass
class Result:
    """Outcome of :func:`planner.schedule.solve` (see module doc)."""

    name: str
    status: str
    message: str
    solver: SolverStats
    verification: Verification
    soil: dict
    wheel: dict
    rover: dict
    trenching_wheel: str
    stations: list[Station]
    profiles: Profiles
    problem: ProblemView | None = None
    warm_start: WarmStart | None = None
    #: The reading of the trench model planned on and verified on (dynamics.trench). A result.json
    #: without the key was written before readings existed: the paper reading was the only one then.
    trench_model: Literal["reference", "paper"] = "paper"
    #: A robust schedule's scenarios (None: a single-soil schedule; result.json then has no ``robust``).
    robust: RobustSummary | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status = {self.status!r}: allowed {', '.join(STATUSES)}")

    @property
    def success(self) -> bool:
        return self.status == "success"

    def summary_line(self) -> str:
        """One line for the terminal: name, status, why, and the solver statistics."""
        st = self.solver
        return (f"{self.name}: {self.status} -- {self.message} [{st.return_status}, {st.iterations} "
                f"iterations, {st.multistart_runs} start(s), {st.wall_time:.2f} s]")

    def column(self, key: str) -> np.ndarray:
        """One station field as an array (e.g. ``result.column("s_t")``)."""
        return np.array([getattr(s, key) for s in self.stations])

    def to_dict(self, *, include_warm_start: bool = False) -> dict:
        """JSON-able dict (infinities and NaNs as None)."""
        d: dict[str, Any] = {
            "name": self.name,
            "status": self.status,
            "success": self.success,
            "message": self.message,
            "solver": asdict(self.solver),
            "verification": asdict(self.verification),
            "soil": dict(self.soil),
            "wheel": dict(self.wheel),
            "rover": dict(self.rover),
            "trenching_wheel": self.trenching_wheel,
            "trench_model": self.trench_model,
            "stations": [asdict(s) for s in self.stations],
            "profiles": asdict(self.profiles),
        }
        if self.problem is not None:
            d["problem"] = self.problem
        if self.robust is not None:
            d["robust"] = asdict(self.robust)
        if include_warm_start and self.warm_start is not None:
            d["warm_start"] = self.warm_start.to_dict()
        return _jsonable(d)

    @classmethod
    def from_dict(cls, d: dict) -> "Result":
        """Inverse of :meth:`to_dict` (None in numeric fields reads back as NaN).

        Validated against the dataclasses' own field types (pydantic), and the
        profiles against the stations: a malformed dict raises
        :class:`ResultDataError` naming the first bad field, before anything
        would be drawn from it.
        """
        from pydantic import ValidationError

        try:
            r = _adapter().validate_python(_nan_for_null(d))
            if isinstance(d, dict) and isinstance(d.get("problem"), dict):
                r.problem = d["problem"]  # checked above; all of it kept
        except ValidationError as exc:
            err = exc.errors()[0]
            where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err["loc"]).lstrip(".")
            msg = re.sub(r" or an instance of \w+|^value error, ", "", err["msg"].lower())
            raise ResultDataError(f"{where or '<top level>'}: {msg}") from None
        except ValueError as exc:  # __post_init__ (status)
            raise ResultDataError(str(exc)) from None
        r._check_profiles()
        return r

    def _check_profiles(self) -> None:
        n, ny = len(self.stations), len(self.profiles.y)
        for key in ("target", "achieved"):
            rows = getattr(self.profiles, key)
            if n and len(rows) != n:
                raise ResultDataError(f"profiles.{key}: {len(rows)} rows for {n} stations")
            for i, row in enumerate(rows):
                if len(row) != ny:
                    raise ResultDataError(f"profiles.{key}[{i}]: {len(row)} heights for {ny} lateral points y")


@functools.lru_cache(maxsize=1)
def _adapter():
    from pydantic import TypeAdapter

    return TypeAdapter(Result)


def _nan_for_null(obj):
    """None -> NaN in the float fields, lists of floats and the problem dict's (to_dict wrote inf / NaN as None).

    Only where the structure is as written; anything else is left for the
    validator to reject.
    """
    if not isinstance(obj, dict):
        return obj
    d = dict(obj)
    for key, cls in (("solver", SolverStats), ("verification", Verification)):
        if isinstance(d.get(key), dict):
            d[key] = _numbers(d[key], cls)
    if isinstance(d.get("verification"), dict) and isinstance(d["verification"].get("groups"), dict):
        d["verification"]["groups"] = {k: math.nan if v is None else v for k, v in d["verification"]["groups"].items()}
    if isinstance(d.get("stations"), list):
        d["stations"] = [_numbers(s, Station) if isinstance(s, dict) else s for s in d["stations"]]
    if isinstance(d.get("robust"), dict) and isinstance(d["robust"].get("scenarios"), list):
        r = dict(d["robust"])
        r["scenarios"] = [_scenario_numbers(s) if isinstance(s, dict) else s for s in r["scenarios"]]
        d["robust"] = r
    if isinstance(d.get("profiles"), dict):
        p = dict(d["profiles"])
        for key in ("target", "achieved"):
            if isinstance(p.get(key), list):
                p[key] = [[math.nan if v is None else v for v in row] if isinstance(row, list) else row
                          for row in p[key]]
        d["profiles"] = p
    return d


def _nan_list(v):
    return [math.nan if x is None else _nan_list(x) if isinstance(x, list) else x for x in v] if isinstance(v, list) else v


def _scenario_numbers(d: dict) -> dict:
    out = _numbers(d, ScenarioOutcome)
    for key in ("depth", "achieved"):
        out[key] = _nan_list(out.get(key))
    if isinstance(out.get("changes"), dict):
        out["changes"] = {k: math.nan if v is None else v for k, v in out["changes"].items()}
    return out


def _numbers(d: dict, cls) -> dict:
    floats = {f.name for f in fields(cls) if f.type in ("float", float)}
    return {k: (math.nan if v is None and k in floats else v) for k, v in d.items()}


def _jsonable(obj):
    """Recursively convert numpy scalars / arrays and tuples; inf and NaN become None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


#: The JSON form of plain data (numpy scalars and arrays, tuples; inf and NaN as None), for other result files.
jsonable = _jsonable


__all__ = ["STATUSES", "CONSTRAINT_GROUPS", "ResultDataError", "WarmStart", "SolverStats", "Verification", "Station",
           "Profiles", "ScenarioOutcome", "RobustSummary", "Result", "jsonable"]
