"""The fit: weighted least squares of chosen soil fields to the trials, by IPOPT on the smooth CasADi model.

One NLP per start (the base soil, then a seeded Latin hypercube over :data:`FIT_RANGES`);
the best start is chosen, and the result judged, on the exact reference model. The
objective and its weights: docs/calibration.md, "The fit".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from dynamics.branching import Ops
from dynamics.params import DEG, MAX_EXPONENT, Soil, Wheel
from dynamics.trench import DEFAULT_TRENCH_MODEL, trench_section
from dynamics.wheel import evaluate_wheel
from dynamics.wheel_closed_form import closed_form_state
from planner.calibration.model import predict, rms_rows
from planner.calibration.trials import Trials
from planner.errors import CalibrationInputError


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

#: The parameters ``testbed-calibrated`` fits (its source, and the README's calibrate command); the
#: soil's strength and weight and n0 stay the authors' calibration (README, "Wheel model against the
#: testbed trials").
TESTBED_FIT = ("k_phi", "shear_modulus_x", "shear_modulus_y", "c1", "c2", "rebound_ratio", "exponent_driving",
               "exponent_braking", "modulus_lateral", "grouser_thrust_fraction")



@dataclass(frozen=True)
class FitSettings:
    """Weights and solver settings of :func:`fit`.

    ``sigma_depth`` weighs the trials' measured trench depths (:attr:`Trials.depth`, if any).
    ``prior``: (field, sigma [SI]) pairs, a Gaussian prior on fitted fields around the base soil's
    values, added to the objective as ((value - base) / sigma)^2: a regularised update from the base
    soil. ``model``: the wheel model the fit is judged on (the NLP is on the smooth closed form);
    ``trench_model``: the reading of the trench model the depths are predicted with.
    """

    sigma_force: float = 1.0  # N
    sigma_sinkage: float = 0.003  # m ("uncertain by a few mm")
    sigma_load: float = 0.02  # N: Fz = W where the model can carry it
    starts: int = 4
    sharpness: float = 3.0
    seed: int = 0
    max_iter: int = 600
    sigma_depth: float = 0.002  # m
    prior: tuple[tuple[str, float], ...] = ()
    model: str = "reference"
    trench_model: str = DEFAULT_TRENCH_MODEL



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



def check_names(base: Soil, names) -> tuple[str, ...]:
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



def objective_exact(soil: Soil, wheel: Wheel, trials: Trials, settings: FitSettings,
                    base: Soil | None = None) -> tuple[float, dict]:
    """The fit's objective on the exact model (``settings.model``) from load (not-carried trials included),
    with the measured depths and the prior (:class:`FitSettings`) if there are any."""
    p = predict(soil, wheel, trials, model=settings.model, trench_model=settings.trench_model)
    sf, sz, sw = settings.sigma_force, settings.sigma_sinkage, settings.sigma_load
    j = (np.sum(((p["Fx"] - trials.Fx) / sf) ** 2) + np.sum(((p["Fy"] - trials.Fy) / sf) ** 2)
         + np.sum(((p["sinkage"] - trials.sinkage) / sz) ** 2) + np.sum(((p["Fz"] - trials.load) / sw) ** 2))
    if trials.depth is not None:
        measured = np.isfinite(trials.depth)
        j += np.sum(((p["depth"][measured] - trials.depth[measured]) / settings.sigma_depth) ** 2)
    j += sum(((getattr(soil, n) - getattr(base, n)) / sigma) ** 2 for n, sigma in settings.prior) if base else 0.0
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
    if trials.depth is not None and np.isfinite(trials.depth).any():
        m = np.flatnonzero(np.isfinite(trials.depth))
        sec = trench_section(soil, wheel, z, s, b, ops=Ops.smooth(settings.sharpness),
                             trench_model=settings.trench_model)
        depth = ca.Function("trial_depth", [z, s, b, u], [sec["depth"]]).map(len(m))(
            ca.exp(logz[m.tolist()]).T, ca.DM(np.minimum(trials.slip_ratio[m], 0.999)).T,
            ca.DM(trials.slip_angle[m]).T, ca.repmat(u, 1, len(m)))
        r = ca.vertcat(r, ((depth - ca.DM(trials.depth[m]).T) / settings.sigma_depth).T)
    prior = [(values[n] - getattr(base, n)) / sigma for n, sigma in settings.prior if n in values]
    if prior:
        r = ca.vertcat(r, *prior)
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
    names = check_names(base, names)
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
        j, pred = objective_exact(soil, wheel, trials, settings, base)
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
    base_objective, base_prediction = objective_exact(base, wheel, trials, settings, base)
    return FitResult(soil=best[1], names=names, objective=best[0], starts=records, prediction=best[2],
                     base_objective=base_objective, base_prediction=base_prediction)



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


__all__ = ["FitRange", "FIT_RANGES", "TESTBED_FIT", "FitSettings", "FitResult", "objective_exact",
           "soil_from_values", "within_exponent_limit", "fit", "cross_validate", "check_names"]
