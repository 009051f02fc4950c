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
from planner.errors import CalibrationInputError
from planner.io import read_input_text

#: Columns of a trials file (see data/wheel_testbed_trials.csv for their meaning).
TRIAL_COLUMNS = ("slip_angle_deg", "slip_ratio", "load_N", "Fx_N", "Fy_N", "sinkage_mm")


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
    "modulus_lateral": FitRange(0.0, 8.0),
    "grouser_thrust_fraction": FitRange(0.0, 1.0),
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
    lines = read_input_text(path, "trials").splitlines()  # a regular file of bounded size, or one line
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

#: Sinkage grid of the root scan, as fractions of the wheel diameter (lowest root first).
SCAN_FRACTIONS = np.linspace(0.004, 0.99, 120)


def lowest_sinkage(soil: Soil, wheel: Wheel, trials: Trials, *, model: str = "reference", ops: Ops = EXACT
                   ) -> np.ndarray:
    """The lowest sinkage z0 [m] at which the model's Fz reaches each trial's load (NaN: never below 2 r).

    The wheel sinks until the soil first carries it. Fz(z0) of a braked wheel
    is negative at shallow sinkage (the front shear pulls it down) and may have
    a ceiling, so the Newton iteration of :func:`dynamics.wheel.sinkage_from_load`
    can miss a root or jump to a deeper one; here Fz is scanned on a grid of
    sinkages (the model's casadi.Function, mapped) and the first crossing is
    refined by bisection (grid bookkeeping in numpy, physics in casadi).
    """
    s = np.minimum(trials.slip_ratio, 0.999)
    z = SCAN_FRACTIONS * wheel.diameter
    fz = evaluate_wheel(soil, wheel, slip_ratio=s[:, None], slip_angle=trials.slip_angle[:, None],
                        sinkage=z[None, :], model=model, ops=ops)["Fz"]
    above = fz >= trials.load[:, None]
    found = above.any(axis=1)
    k = np.where(found, above.argmax(axis=1), 1)
    lo = np.where(k > 0, z[np.maximum(k - 1, 0)], 1e-6)
    hi = z[k]
    for _ in range(40):  # bisection to ~1e-14 m
        mid = 0.5 * (lo + hi)
        f = evaluate_wheel(soil, wheel, slip_ratio=s, slip_angle=trials.slip_angle, sinkage=mid, model=model,
                           ops=ops)["Fz"]
        up = f >= trials.load
        hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
    return np.where(found, hi, np.nan)


def predict(soil: Soil, wheel: Wheel, trials: Trials, *, model: str = "reference", ops: Ops = EXACT) -> dict:
    """Model outputs at the trials' loads, in the measured quantities (exact reference model by default).

    The sinkage is :func:`lowest_sinkage`. Returns arrays ``Fx`` (force along
    the heading, frontal bulldozing included), ``Fy``, ``sinkage`` (grouser
    tips, m), ``Fz`` and ``carried``. A trial the model cannot carry below 2 r
    is evaluated at the sinkage of its largest Fz and flagged ``carried=False``.
    """
    s = np.minimum(trials.slip_ratio, 0.999)
    z = lowest_sinkage(soil, wheel, trials, model=model, ops=ops)
    carried = np.isfinite(z)
    if not carried.all():
        grid = SCAN_FRACTIONS * wheel.diameter
        fz = evaluate_wheel(soil, wheel, slip_ratio=s[:, None], slip_angle=trials.slip_angle[:, None],
                            sinkage=grid[None, :], model=model, ops=ops)["Fz"]
        z = np.where(carried, z, grid[np.argmax(fz, axis=1)])
    out = evaluate_wheel(soil, wheel, slip_ratio=s, slip_angle=trials.slip_angle, sinkage=z, model=model, ops=ops)
    return {
        "Fx": out["Fx"] - out["bulldozing"],
        "Fy": out["Fy"],
        "sinkage": out["sinkage"] + wheel.grouser_height,
        "Fz": out["Fz"],
        "carried": carried,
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

#: The parameters ``testbed-calibrated`` fits (its source, and the README's calibrate command); the
#: soil's strength and weight and n0 stay the authors' calibration (README, "Wheel model against the
#: testbed trials").
TESTBED_FIT = ("k_phi", "shear_modulus_x", "shear_modulus_y", "c1", "c2", "rebound_ratio", "exponent_driving",
               "exponent_braking", "modulus_lateral", "grouser_thrust_fraction")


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
    base_objective: float = math.nan  # the base soil's, the same way
    base_prediction: dict = field(default_factory=dict)  # the base soil's prediction (:func:`predict`)

    @property
    def improved(self) -> bool:
        """True unless the fitted soil scores worse than the base soil on the exact model."""
        return not self.objective > self.base_objective


def _check_names(base: Soil, names) -> tuple[str, ...]:
    names = tuple(names)
    if not names:
        raise CalibrationInputError("fit = '' is empty: allowed a comma-separated list of "
                                    + ", ".join(FIT_RANGES))
    for n in names:
        if n not in FIT_RANGES:
            raise CalibrationInputError(f"fit = '{n}' is unknown: allowed {', '.join(FIT_RANGES)}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise CalibrationInputError(f"fit lists {', '.join(twice)} twice: allowed each parameter once")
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


#: Exponent terms that :func:`within_exponent_limit` lowers, in this order: the package's slip-angle
#: term, the slip terms, then n0.
_EXPONENT_TERMS = ("exponent_lateral", "exponent_driving", "exponent_braking", "sinkage_exponent")


def within_exponent_limit(base: Soil, values: dict) -> tuple[dict, float]:
    """(values, excess): fitted exponent coefficients pulled back onto n0 + max(n1, n2) + n3 <= MAX_EXPONENT.

    IPOPT meets the NLP's constraint only to its tolerance, and a solution a
    hair past it (2.803-2.811 seen against 2.8) would be refused by
    :class:`Soil` and abort the whole fit. The excess (returned, 0 if none) is
    taken off the fitted terms that carry the largest exponent, in the order of
    :data:`_EXPONENT_TERMS`, each kept within its range.
    """
    v = dict(values)
    get = lambda k: v.get(k, getattr(base, k))  # noqa: E731
    top = lambda: (get("sinkage_exponent") + max(get("exponent_driving"), get("exponent_braking"), 0.0)  # noqa: E731
                   + max(get("exponent_lateral"), 0.0))
    excess = top() - MAX_EXPONENT
    if excess <= -1e-9:
        return v, 0.0
    for k in _EXPONENT_TERMS:
        if k not in v:
            continue
        if k in ("exponent_driving", "exponent_braking"):
            other = "exponent_braking" if k == "exponent_driving" else "exponent_driving"
            if get(k) < get(other):
                continue  # the other slip term carries the largest exponent
        over = top() - (MAX_EXPONENT - 1e-9)
        if over <= 0:
            break
        v[k] = max(get(k) - over, FIT_RANGES[k].lo)
    return v, max(excess, 0.0)


def fit(trials: Trials, wheel: Wheel, base: Soil, names, *, settings: FitSettings = FitSettings(),
        name: str = "calibrated", source: str = "", on_step=None) -> FitResult:
    """Weighted least-squares fit of ``names`` (Soil fields) to ``trials``; best start on the exact model.

    ``on_step(line, advance)``, if given, is called once per start with a one-line
    summary (IPOPT status, exact objective) and ``advance`` 1 (a progress counter).
    """
    names = _check_names(base, names)
    solver, lbx, ubx = _nlp(base, wheel, trials, names, settings)
    best, records = None, []
    starts = _starts(base, names, settings)
    for k, u0 in enumerate(starts):
        start_soil, u0 = _valid_start(base, names, u0, name, source)
        z0 = evaluate_wheel(start_soil, wheel, slip_ratio=np.minimum(trials.slip_ratio, 0.999),
                            slip_angle=trials.slip_angle, load=trials.load)["sinkage"]
        x0 = np.concatenate([u0, np.log(np.clip(z0, 2e-4, 0.95 * wheel.diameter))])
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=MAX_EXPONENT - 1e-6)
        uf = np.clip(np.asarray(sol["x"]).ravel()[: len(names)], 0, 1)
        values, excess = within_exponent_limit(
            base, {n: FIT_RANGES[n].from_unit(float(uf[i])) for i, n in enumerate(names)})
        soil = soil_from_values(base, values, name, source)
        j, pred = objective_exact(soil, wheel, trials, settings)
        rec = {"start": {n: float(v) for n, v in zip(names, u0)}, "values": values,
               "nlp_objective": float(sol["f"]), "exact_objective": j,
               "status": solver.stats()["return_status"], "exponent_excess": excess}
        records.append(rec)
        if best is None or j < best[0]:
            best = (j, soil, pred)
        if on_step is not None:
            on_step(f"start {k + 1}/{len(starts)}: {rec['status']}, exact objective {j:.6g}", 1)
    assert best is not None
    # the NLP is solved on the smooth closed form with the sinkages free: its optimum can score worse
    # on the exact reference model than the soil it started from, which is then said, not hidden
    base_objective, base_prediction = objective_exact(base, wheel, trials, settings)
    return FitResult(soil=best[1], names=names, objective=best[0], starts=records, prediction=best[2],
                     base_objective=base_objective, base_prediction=base_prediction)


# -- cross-validation, report, plots --------------------------------------------------------------

def cross_validate(trials: Trials, wheel: Wheel, base: Soil, names, *, settings: FitSettings = FitSettings(),
                   on_step=None) -> list[dict]:
    """Leave one slip angle out: fit on the others, predict the left-out angle on the exact model.

    Returns one row per slip angle: the left-out RMS (:func:`rms_rows` of the
    left-out trials, group "all") and the fitted values. ``on_step`` as in
    :func:`fit` (its lines prefixed with the left-out angle), and once per
    angle with the left-out RMS (``advance`` 0).
    """
    rows = []
    for a in np.unique(trials.slip_angle_deg):
        out = trials.slip_angle_deg == a
        step = None if on_step is None else (lambda line, n, a=a: on_step(f"{a:g} deg left out, {line}", n))
        res = fit(trials.subset(~out), wheel, base, names, settings=settings, on_step=step)
        left = trials.subset(out)
        row = rms_rows(left, predict(res.soil, wheel, left))[-1]
        if on_step is not None:
            on_step(f"{a:g} deg left out: RMS Fx {row['Fx']:.2f} N, Fy {row['Fy']:.2f} N, "
                    f"sinkage {row['sinkage_mm']:.1f} mm", 0)
        rows.append({**row, "group": f"{a:g} deg left out",
                     "values": {n: float(getattr(res.soil, n)) for n in names}})
    return rows


def _fmt_value(name: str, v: float) -> str:
    r = FIT_RANGES.get(name)
    return f"{v * r.scale:.5g} {r.unit}".strip() if r else f"{v:.5g}"


def rms_table(rows_before: list[dict], rows_after: list[dict] | None = None,
              labels: tuple[str, str] = ("before", "after")) -> str:
    """Markdown table of RMS errors (Fx, Fy [N], sinkage [mm]) per group, before and after."""
    if rows_after is None:
        head = "| group | trials | not carried | Fx [N] | Fy [N] | sinkage [mm] |\n|---|---:|---:|---:|---:|---:|\n"
        return head + "".join(f"| {r['group']} | {r['trials']} | {r['not_carried']} | {r['Fx']:.2f} | {r['Fy']:.2f} "
                              f"| {r['sinkage_mm']:.1f} |\n" for r in rows_before)
    b, a = labels
    head = (f"| group | trials | Fx {b} | Fx {a} | Fy {b} | Fy {a} | sinkage {b} | sinkage {a} "
            f"| not carried {b} | not carried {a} |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    return head + "".join(
        f"| {p['group']} | {p['trials']} | {p['Fx']:.2f} | {q['Fx']:.2f} | {p['Fy']:.2f} | {q['Fy']:.2f} "
        f"| {p['sinkage_mm']:.1f} | {q['sinkage_mm']:.1f} | {p['not_carried']} | {q['not_carried']} |\n"
        for p, q in zip(rows_before, rows_after))


def not_carried_lines(trials: Trials, pred: dict) -> list[str]:
    """One line per trial the model cannot carry (its sinkage from load does not balance the load)."""
    out = []
    for i in np.flatnonzero(~pred["carried"]):
        out.append(f"slip angle {trials.slip_angle_deg[i]:g} deg, s = {trials.slip_ratio[i]:.3f}, "
                   f"load {trials.load[i]:.1f} N: model carries {pred['Fz'][i]:.2f} N at "
                   f"{1e3 * pred['sinkage'][i]:.1f} mm")
    return out


def not_improved_text(result: FitResult) -> str:
    """One line: the fitted soil scores worse than the base soil on the exact model, and what to try."""
    return (f"on the exact reference model the fitted soil scores {result.objective:.6g} against the base "
            f"soil's {result.base_objective:.6g} (the same weights): the optimum IPOPT found on the smooth "
            "closed form is not better on the exact model; try more --starts or other --fit parameters")


def report_text(trials: Trials, wheel: Wheel, base: Soil, result: FitResult, settings: FitSettings,
                cv_rows: list[dict] | None = None, base_label: str | None = None) -> str:
    """The calibration report (markdown): parameters, RMS before/after, not-carried trials, starts, CV.

    ``base_label``: what the base soil is called (default its name; the CLI gives its ``--soil``).
    """
    base_label = base_label or base.name
    before = result.base_prediction or predict(base, wheel, trials)
    after = result.prediction
    lines = [f"# Calibration of soil '{result.soil.name}' against {trials.source}", "",
             f"Wheel {wheel.name} (r {wheel.radius * 1e3:g} mm, b {wheel.width * 1e3:g} mm, h_g "
             f"{wheel.grouser_height * 1e3:g} mm); base soil {base_label}; {len(trials)} trials. Weighted least "
             f"squares: sigma_F {settings.sigma_force:g} N, sigma_z {settings.sigma_sinkage * 1e3:g} mm, load "
             f"sigma {settings.sigma_load:g} N; IPOPT on the smooth closed form (sharpness {settings.sharpness:g}), "
             f"{len(result.starts)} starts, best start chosen and everything below evaluated on the exact "
             "reference model from the measured load.", "",
             "| parameter | base | fitted | range |", "|---|---:|---:|---|"]
    if not result.improved:
        lines[-2:-2] = [f"**Not an improvement: {not_improved_text(result)}**", ""]
    for n in result.names:
        r = FIT_RANGES[n]
        lines.append(f"| {n} | {_fmt_value(n, getattr(base, n))} | {_fmt_value(n, getattr(result.soil, n))} "
                     f"| [{_fmt_value(n, r.lo)}, {_fmt_value(n, r.hi)}]{' log' if r.log else ''} |")
    lines += ["", "RMS error (model - measured) per slip angle and per driving (s >= 0) / braking:", "",
              rms_table(rms_rows(trials, before), rms_rows(trials, after), (base_label, "fitted"))]
    for label, pred in (("base", before), ("fitted", after)):
        nc = not_carried_lines(trials, pred)
        lines.append(f"Trials the {label} model cannot carry: {len(nc)}" + (":" if nc else "."))
        lines += [f"- {x}" for x in nc]
        lines.append("")
    lines += ["| start | IPOPT status | NLP objective | exact objective |", "|---:|---|---:|---:|"]
    for i, s in enumerate(result.starts):
        lines.append(f"| {i} | {s['status']} | {s['nlp_objective']:.5g} | {s['exact_objective']:.5g} |")
    if cv_rows:
        lines += ["", "Leave-one-slip-angle-out cross-validation (fit on the other slip angles, RMS on the "
                  "left-out one, exact model):", "", rms_table(cv_rows)]
    return "\n".join(lines) + "\n"


def plot_parity(trials: Trials, before: dict, after: dict, labels: tuple[str, str] = ("base", "fitted")):
    """Measured against predicted Fx, Fy [N] and sinkage [mm], base (grey) and fitted (by slip angle)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.3))
    angles = np.unique(trials.slip_angle_deg)
    for ax, key, unit, k in zip(axes, ("Fx", "Fy", "sinkage"), ("N", "N", "mm"), (1, 1, 1e3)):
        meas = getattr(trials, key) * k
        ax.scatter(meas, before[key] * k, s=10, c="0.7", label=labels[0])
        for a in angles:
            m = trials.slip_angle_deg == a
            ax.scatter(meas[m], after[key][m] * k, s=14, label=f"{labels[1]}, {a:g} deg")
        nc = ~after["carried"]
        if nc.any():
            ax.scatter(meas[nc], after[key][nc] * k, s=60, facecolors="none", edgecolors="r", label="not carried")
        lo, hi = min(meas.min(), (after[key] * k).min()), max(meas.max(), (after[key] * k).max())
        ax.plot([lo, hi], [lo, hi], "k:", lw=1)
        name = {"Fx": "force along the heading Fx", "Fy": "lateral force Fy", "sinkage": "sinkage (grouser tips)"}[key]
        ax.set_xlabel(f"measured {name} [{unit}]")
        ax.set_ylabel(f"model [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_force_slip(trials: Trials, wheel: Wheel, soils: dict[str, Soil]):
    """Per slip angle: measured Fx, Fy, sinkage against slip ratio, model lines at the angle's mean load."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    angles = np.unique(trials.slip_angle_deg)
    fig, axes = plt.subplots(3, len(angles), figsize=(3.6 * len(angles), 8.5), sharex=True, squeeze=False)
    s = np.linspace(-1, 0.95, 60)
    for j, a in enumerate(angles):
        m = trials.slip_angle_deg == a
        load = float(trials.load[m].mean())
        for name, soil in soils.items():
            out = evaluate_wheel(soil, wheel, slip_ratio=s, slip_angle=a * DEG, load=load, model="reference")
            carried = np.abs(out["Fz"] - load) <= 1e-3 * load
            curves = (out["Fx"] - out["bulldozing"], out["Fy"], 1e3 * (out["sinkage"] + wheel.grouser_height))
            for i, y in enumerate(curves):
                axes[i, j].plot(s, np.where(carried, y, np.nan), label=name)
        for i, (key, k) in enumerate((("Fx", 1), ("Fy", 1), ("sinkage", 1e3))):
            axes[i, j].plot(trials.slip_ratio[m], getattr(trials, key)[m] * k, "k.", label="measured")
            axes[i, j].grid(alpha=0.3)
        axes[0, j].set_title(f"slip angle {a:g} deg (model at {load:.1f} N)")
        axes[2, j].set_xlabel("slip ratio s")
    for i, lab in enumerate(("Fx (with bulldozing) [N]", "Fy [N]", "sinkage [mm]")):
        axes[i, 0].set_ylabel(lab)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def calibrate_file(trials_path: str, wheel: Wheel, base: Soil, names, out: str, *,
                   settings: FitSettings = FitSettings(), cross_validation: bool = False,
                   name: str | None = None, progress: bool | None = None, base_label: str | None = None) -> dict:
    """The ``trenchplan calibrate`` job: fit, write the soil file, the report and the plots.

    ``base_label``: what the report, the plots and the fitted soil's source call the base soil
    (default its name). The CLI gives its ``--soil`` argument: a soil file named after the
    preset it modifies would otherwise be called by the preset's name, and the recorded command
    would not reproduce the fit.

    ``progress``: a progress bar over the fits (starts, and per left-out angle) on
    stderr with a line per start and per left-out angle; None: when stderr is a
    terminal.

    Files (atomically): ``out`` (the fitted soil, :mod:`planner.spec.soil`),
    ``<out stem>_report.md``, ``<out stem>_parity.png``,
    ``<out stem>_force_slip.png``. Every place is checked before the fit, and
    the soil file is written last (an interrupted run leaves no fitted soil
    without its report). Returns {"result", "report", "paths"}.
    """
    from pathlib import Path

    from planner.io import atomic_savefig, atomic_write_text, check_output_file
    from planner.spec.soil import write_soil_file

    outp = Path(out)
    stem = outp.with_suffix("")
    places = {"report": Path(f"{stem}_report.md"), "parity": Path(f"{stem}_parity.png"),
              "force_slip": Path(f"{stem}_force_slip.png")}
    check_output_file(outp, "--out", (".yaml", ".yml"))
    for key, place in places.items():  # before: a folder named like the report failed after the whole fit
        check_output_file(place, f"--out's {key}", (place.suffix,))
    trials = load_trials(trials_path)
    names = _check_names(base, names)
    name = name or outp.stem
    base_label = base_label or base.name
    source = (f"trenchplan calibrate {trials_path} --wheel {wheel.name} --soil {base_label} "
              f"--fit {','.join(names)}")
    import sys

    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    folds = len(np.unique(trials.slip_angle_deg)) if cross_validation else 0
    with tqdm(total=settings.starts * (1 + folds), disable=not show, unit="fit", file=sys.stderr,
              dynamic_ncols=True) as bar:
        def on_step(line: str, advance: int) -> None:
            bar.update(advance)
            if show:
                bar.write(line, file=sys.stderr)

        result = fit(trials, wheel, base, names, settings=settings, name=name, source=source, on_step=on_step)
        cv = (cross_validate(trials, wheel, base, names, settings=settings, on_step=on_step)
              if cross_validation else None)
    report = report_text(trials, wheel, base, result, settings, cv, base_label)
    paths = {"report": atomic_write_text(places["report"], report)}
    import matplotlib.pyplot as plt

    fig = plot_parity(trials, result.base_prediction, result.prediction, (base_label, name))
    paths["parity"] = atomic_savefig(fig, places["parity"])
    plt.close(fig)
    fig = plot_force_slip(trials, wheel, {base_label: base, name: result.soil})
    paths["force_slip"] = atomic_savefig(fig, places["force_slip"])
    plt.close(fig)
    paths["soil"] = write_soil_file(outp, result.soil, f"Soil fitted by {source}\n"
                                                       f"(exact-model objective {result.objective:.6g}; report "
                                                       f"{stem.name}_report.md)")
    return {"result": result, "report": report, "paths": paths, "cross_validation": cv}
