"""Calibration of soil (and wheel-model) parameters against measured single-wheel trials.

A weighted least-squares fit of chosen :class:`dynamics.params.Soil` fields to
measured forces and sinkage, solved by IPOPT through the same CasADi wheel
model the planner uses (:func:`dynamics.wheel_closed_form.closed_form_state`,
smooth variant), then re-evaluated on the exact reference model
(:mod:`dynamics.wheel_reference`, sinkage from load by Newton).

The NLP (one per start)
-----------------------
Decision variables: the fitted parameters, each mapped from [0, 1] onto its
physical range (:data:`FIT_RANGES`, logarithmic for the moduli), and one
sinkage per trial. Objective, summed over the trials:

    ((Fx - B - Fx_m) / sigma_F)^2 + ((Fy - Fy_m) / sigma_F)^2
        + ((z0 + h_g - z_m) / sigma_z)^2 + ((Fz - W) / sigma_W)^2

with Fx - B the force along the heading including frontal bulldozing (what
the rig measures; the rover model adds them the same way), z0 + h_g the depth
of the grouser tips (the measured sinkage; the model's z0 is the rim's) and a
small sigma_W, so that Fz = W wherever the model can carry the load (as in the
planner's NLP, where sinkage is a decision variable with Fz = load). A trial
the model cannot carry keeps a load residual: it is reported, not dropped.

Starts: the base soil, then points of a seeded Latin hypercube over the
ranges; the best start is chosen on the exact reference model, not on the
smooth closed form.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from dynamics.branching import EXACT, Ops
from dynamics.params import DEG, MAX_EXPONENT, Soil, Wheel
from dynamics.wheel import evaluate_wheel
from dynamics.wheel_closed_form import closed_form_state

#: Columns of a trials file (see data/wheel_testbed_trials.csv for their meaning).
TRIAL_COLUMNS = ("slip_angle_deg", "slip_ratio", "load_N", "Fx_N", "Fy_N", "sinkage_mm")


class CalibrationInputError(ValueError):
    """Bad calibration input (file, column, parameter name): one line, exit status 2."""

    is_input_error = True


@dataclass(frozen=True)
class FitRange:
    """Physical range of a fitted parameter, in SI; ``log`` maps [0, 1] logarithmically."""

    lo: float
    hi: float
    log: bool = False
    unit: str = ""
    scale: float = 1.0  # SI -> printed unit

    def from_unit(self, u):
        """Parameter value [SI] at u in [0, 1] (float or casadi expression)."""
        if self.log:
            return self.lo * (self.hi / self.lo) ** u
        return self.lo + (self.hi - self.lo) * u

    def to_unit(self, value: float) -> float:
        if self.log:
            return math.log(value / self.lo) / math.log(self.hi / self.lo)
        return (value - self.lo) / (self.hi - self.lo)


#: Physical ranges of the parameters that may be fitted (sand and similar soils; SI).
FIT_RANGES: dict[str, FitRange] = {
    "friction_angle": FitRange(20 * DEG, 45 * DEG, unit="deg", scale=1 / DEG),
    "cohesion": FitRange(0.0, 5e3, unit="Pa"),
    "sinkage_exponent": FitRange(0.5, 2.0),
    "k_phi": FitRange(1e5, 1e8, log=True, unit="N/m^(n+2)"),
    "shear_modulus_x": FitRange(1e-3, 0.06, log=True, unit="m"),
    "shear_modulus_y": FitRange(1e-3, 0.06, log=True, unit="m"),
    "weight_density": FitRange(1100 * 9.81, 1900 * 9.81, unit="N/m^3"),
    "c1": FitRange(0.05, 0.6),
    "c2": FitRange(-0.3, 0.6),
    "rebound_ratio": FitRange(0.0, 1.0),
    "exponent_driving": FitRange(-0.5, 1.0),
    "exponent_braking": FitRange(0.0, 1.2),
    "exponent_lateral": FitRange(0.0, 1.2),
}


@dataclass(frozen=True)
class Trials:
    """Measured steady-state single-wheel trials, SI (angles rad, sinkage m of the grouser tips)."""

    slip_angle: np.ndarray
    slip_ratio: np.ndarray
    load: np.ndarray
    Fx: np.ndarray
    Fy: np.ndarray
    sinkage: np.ndarray
    header: str = ""
    source: str = ""

    def __len__(self) -> int:
        return int(self.load.size)

    def subset(self, mask: np.ndarray) -> "Trials":
        keys = ("slip_angle", "slip_ratio", "load", "Fx", "Fy", "sinkage")
        return Trials(**{k: getattr(self, k)[mask] for k in keys}, header=self.header, source=self.source)

    @property
    def slip_angle_deg(self) -> np.ndarray:
        return np.round(self.slip_angle / DEG, 6)


def load_trials(path: str) -> Trials:
    """Read a trials CSV (``#`` header lines, then the columns :data:`TRIAL_COLUMNS`)."""
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise CalibrationInputError(f"trials = '{path}' cannot be read: {exc.strerror}") from None
    header = "\n".join(ln for ln in lines if ln.startswith("#"))
    body = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    rows = list(csv.reader(body))
    if not rows or tuple(c.strip() for c in rows[0]) != TRIAL_COLUMNS:
        raise CalibrationInputError(f"trials = '{path}': first data line must be the columns "
                                    f"{','.join(TRIAL_COLUMNS)}")
    values = []
    for i, row in enumerate(rows[1:], start=2):
        try:
            v = [float(x) for x in row]
        except ValueError:
            raise CalibrationInputError(f"trials = '{path}': data row {i - 1} is not numeric") from None
        if len(v) != len(TRIAL_COLUMNS) or not all(map(math.isfinite, v)):
            raise CalibrationInputError(f"trials = '{path}': data row {i - 1} needs {len(TRIAL_COLUMNS)} "
                                        "finite numbers")
        values.append(v)
    if not values:
        raise CalibrationInputError(f"trials = '{path}' holds no trials")
    a = np.array(values)
    checks = (("slip_angle_deg", 0, -90, 90), ("slip_ratio", 1, -1, 0.999), ("load_N", 2, 1e-6, 1e5),
              ("sinkage_mm", 5, 0, 1e3))
    for name, j, lo, hi in checks:
        bad = (a[:, j] < lo) | (a[:, j] > hi)
        if bad.any():
            raise CalibrationInputError(f"trials.{name} = {a[bad, j][0]:g} is out of range: allowed [{lo:g}, {hi:g}]")
    return Trials(slip_angle=a[:, 0] * DEG, slip_ratio=a[:, 1], load=a[:, 2], Fx=a[:, 3], Fy=a[:, 4],
                  sinkage=a[:, 5] * 1e-3, header=header, source=path)


# -- prediction on the exact model --------------------------------------------------------------

#: Relative load residual above which a trial counts as not carried by the model [-].
CARRY_TOLERANCE = 1e-3


def predict(soil: Soil, wheel: Wheel, trials: Trials, *, model: str = "reference", ops: Ops = EXACT) -> dict:
    """Model outputs at the trials' loads, in the measured quantities.

    Returns arrays ``Fx`` (force along the heading, frontal bulldozing included),
    ``Fy``, ``sinkage`` (grouser tips, m), ``Fz`` and ``carried`` (the model's
    sinkage balances the load to :data:`CARRY_TOLERANCE`).
    """
    out = evaluate_wheel(soil, wheel, slip_ratio=np.minimum(trials.slip_ratio, 0.999),
                         slip_angle=trials.slip_angle, load=trials.load, model=model, ops=ops)
    return {
        "Fx": out["Fx"] - out["bulldozing"],
        "Fy": out["Fy"],
        "sinkage": out["sinkage"] + wheel.grouser_height,
        "Fz": out["Fz"],
        "carried": np.abs(out["Fz"] - trials.load) <= CARRY_TOLERANCE * trials.load,
    }


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def rms_rows(trials: Trials, pred: dict) -> list[dict]:
    """RMS errors per slip angle, per driving (s >= 0) / braking, and overall (forces N, sinkage mm)."""
    groups = [(f"{a:g} deg", trials.slip_angle_deg == a) for a in np.unique(trials.slip_angle_deg)]
    groups += [("driving", trials.slip_ratio >= 0), ("braking", trials.slip_ratio < 0),
               ("all", np.ones(len(trials), bool))]
    rows = []
    for name, m in groups:
        rows.append({
            "group": name, "trials": int(m.sum()), "not_carried": int((~pred["carried"][m]).sum()),
            "Fx": _rms(pred["Fx"][m] - trials.Fx[m]), "Fy": _rms(pred["Fy"][m] - trials.Fy[m]),
            "sinkage_mm": 1e3 * _rms(pred["sinkage"][m] - trials.sinkage[m]),
        })
    return rows


# -- the fit ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FitSettings:
    """Weights and solver settings of :func:`fit`."""

    sigma_force: float = 1.0  # N
    sigma_sinkage: float = 0.003  # m ("uncertain by a few mm")
    sigma_load: float = 0.02  # N: Fz = W where the model can carry it
    starts: int = 4
    sharpness: float = 3.0
    seed: int = 0
    max_iter: int = 600


@dataclass
class FitResult:
    """Outcome of :func:`fit`: the fitted soil and its exact-model evaluation."""

    soil: Soil
    names: tuple[str, ...]
    objective: float  # exact reference model, same weights
    starts: list[dict] = field(default_factory=list)
    prediction: dict = field(default_factory=dict)


def _check_names(base: Soil, names) -> tuple[str, ...]:
    names = tuple(names)
    if not names:
        raise CalibrationInputError("fit = '' is empty: allowed a comma-separated list of "
                                    + ", ".join(FIT_RANGES))
    for n in names:
        if n not in FIT_RANGES:
            raise CalibrationInputError(f"fit = '{n}' is unknown: allowed {', '.join(FIT_RANGES)}")
    if len(set(names)) != len(names):
        raise CalibrationInputError("fit lists a parameter twice")
    return names


def objective_exact(soil: Soil, wheel: Wheel, trials: Trials, settings: FitSettings) -> tuple[float, dict]:
    """The fit's objective on the exact reference model from load (not-carried trials included)."""
    p = predict(soil, wheel, trials)
    sf, sz, sw = settings.sigma_force, settings.sigma_sinkage, settings.sigma_load
    j = (np.sum(((p["Fx"] - trials.Fx) / sf) ** 2) + np.sum(((p["Fy"] - trials.Fy) / sf) ** 2)
         + np.sum(((p["sinkage"] - trials.sinkage) / sz) ** 2) + np.sum(((p["Fz"] - trials.load) / sw) ** 2))
    return float(j), p


def soil_from_values(base: Soil, values: dict, name: str, source: str) -> Soil:
    """A validated Soil with the fitted values (SI) in place of the base's."""
    return base.replace(**{k: float(v) for k, v in values.items()}, name=name, source=source)


def _nlp(base: Soil, wheel: Wheel, trials: Trials, names, settings: FitSettings):
    """The NLP of one fit: returns (solver, lbx, ubx, unpack) with x = [u_params; log z0 per trial]."""
    u = ca.SX.sym("u", len(names))
    values = {n: FIT_RANGES[n].from_unit(u[i]) for i, n in enumerate(names)}
    soil = base.with_symbols(**values)
    n = len(trials)
    logz = ca.SX.sym("logz", n)
    z, s, b = ca.SX.sym("z"), ca.SX.sym("s"), ca.SX.sym("b")
    st = closed_form_state(soil, wheel, z, s, b, Ops.smooth(settings.sharpness))
    one = ca.Function("trial", [z, s, b, u], [st["Fx"] - st["bulldozing"], st["Fy"], st["Fz"]])
    fx, fy, fz = one.map(n)(ca.exp(logz).T, ca.DM(np.minimum(trials.slip_ratio, 0.999)).T,
                            ca.DM(trials.slip_angle).T, ca.repmat(u, 1, n))
    tips = ca.exp(logz).T + wheel.grouser_height
    sf, sz, sw = settings.sigma_force, settings.sigma_sinkage, settings.sigma_load
    r = ca.vertcat(((fx - ca.DM(trials.Fx).T) / sf).T, ((fy - ca.DM(trials.Fy).T) / sf).T,
                   ((tips - ca.DM(trials.sinkage).T) / sz).T, ((fz - ca.DM(trials.load).T) / sw).T)
    x = ca.vertcat(u, logz)
    # the largest exponent over all slips stays in Soil's range (n0 + max(n1, n2) + n3 <= MAX_EXPONENT)
    ex = {k: values.get(k, getattr(base, k)) for k in
         ("sinkage_exponent", "exponent_driving", "exponent_braking", "exponent_lateral")}
    tops = [ex["sinkage_exponent"] + ca.fmax(ex[k], 0) + ca.fmax(ex["exponent_lateral"], 0)
            for k in ("exponent_driving", "exponent_braking")]
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": settings.max_iter,
            "ipopt.tol": 1e-8, "ipopt.sb": "yes"}
    solver = ca.nlpsol("calibrate", "ipopt", {"x": x, "f": ca.sumsqr(r), "g": ca.vertcat(*tops)}, opts)
    lbx = np.concatenate([np.zeros(len(names)), np.full(n, math.log(1e-4))])
    ubx = np.concatenate([np.ones(len(names)), np.full(n, math.log(0.98 * wheel.diameter))])
    return solver, lbx, ubx


def _starts(base: Soil, names, settings: FitSettings) -> list[np.ndarray]:
    """The base soil (clipped into the ranges), then a seeded Latin hypercube."""
    first = np.array([min(max(FIT_RANGES[n].to_unit(getattr(base, n)), 0.02), 0.98) for n in names])
    rng = np.random.default_rng(settings.seed)
    k = max(settings.starts - 1, 0)
    lhs = np.stack([(rng.permutation(k) + rng.uniform(0.1, 0.9, k)) / max(k, 1) for _ in names], axis=1)
    return [first] + [row for row in lhs]


def _valid_start(base: Soil, names, u0: np.ndarray, name: str, source: str) -> tuple[Soil, np.ndarray]:
    """The start's soil; exponent coefficients are shrunk toward 0 until the largest exponent is valid."""
    u0 = u0.copy()
    for _ in range(40):
        values = {n: FIT_RANGES[n].from_unit(float(u0[i])) for i, n in enumerate(names)}
        try:
            return soil_from_values(base, values, name, source), u0
        except ValueError:
            for i, n in enumerate(names):
                if n.startswith("exponent_") or n == "sinkage_exponent":
                    u0[i] = FIT_RANGES[n].to_unit(0.8 * values[n]) if n != "sinkage_exponent" else 0.8 * u0[i]
    raise CalibrationInputError("base soil: no valid start found for the exponent coefficients")


def fit(trials: Trials, wheel: Wheel, base: Soil, names, *, settings: FitSettings = FitSettings(),
        name: str = "calibrated", source: str = "") -> FitResult:
    """Weighted least-squares fit of ``names`` (Soil fields) to ``trials``; best start on the exact model."""
    names = _check_names(base, names)
    solver, lbx, ubx = _nlp(base, wheel, trials, names, settings)
    best, records = None, []
    for u0 in _starts(base, names, settings):
        start_soil, u0 = _valid_start(base, names, u0, name, source)
        z0 = evaluate_wheel(start_soil, wheel, slip_ratio=np.minimum(trials.slip_ratio, 0.999),
                            slip_angle=trials.slip_angle, load=trials.load)["sinkage"]
        x0 = np.concatenate([u0, np.log(np.clip(z0, 2e-4, 0.95 * wheel.diameter))])
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=MAX_EXPONENT - 1e-6)
        uf = np.clip(np.asarray(sol["x"]).ravel()[: len(names)], 0, 1)
        values = {n: FIT_RANGES[n].from_unit(float(uf[i])) for i, n in enumerate(names)}
        soil = soil_from_values(base, values, name, source)
        j, pred = objective_exact(soil, wheel, trials, settings)
        rec = {"start": {n: float(v) for n, v in zip(names, u0)}, "values": values,
               "nlp_objective": float(sol["f"]), "exact_objective": j,
               "status": solver.stats()["return_status"]}
        records.append(rec)
        if best is None or j < best[0]:
            best = (j, soil, pred)
    assert best is not None
    return FitResult(soil=best[1], names=names, objective=best[0], starts=records, prediction=best[2])
