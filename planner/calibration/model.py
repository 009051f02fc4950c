"""The wheel model at the trials: forces and sinkage where it carries the measured load, RMS errors.

The exact reference model (:mod:`dynamics.wheel_reference`) at each trial's measured load,
on the lowest sinkage that carries it; a trial it cannot carry is reported, not dropped.
"""

from __future__ import annotations

import numpy as np

from dynamics.branching import EXACT, Ops
from dynamics.params import Soil, Wheel
from dynamics.trench import DEFAULT_TRENCH_MODEL, trench_function
from dynamics.wheel import evaluate_wheel
from planner.calibration.trials import Trials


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



def predict(soil: Soil, wheel: Wheel, trials: Trials, *, model: str = "reference", ops: Ops = EXACT,
            trench_model: str = DEFAULT_TRENCH_MODEL) -> dict:
    """Model outputs at the trials' loads, in the measured quantities (exact reference model by default).

    The sinkage is :func:`lowest_sinkage`. Returns arrays ``Fx`` (force along
    the heading, frontal bulldozing included), ``Fy``, ``sinkage`` (grouser
    tips, m), ``Fz`` and ``carried``. A trial the model cannot carry below 2 r
    is evaluated at the sinkage of its largest Fz and flagged ``carried=False``.
    Trials with depths also get ``depth``: the trench the wheel digs there
    (``trench_model``'s reading, :mod:`dynamics.trench`) [m].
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
    pred = {
        "Fx": out["Fx"] - out["bulldozing"],
        "Fy": out["Fy"],
        "sinkage": out["sinkage"] + wheel.grouser_height,
        "Fz": out["Fz"],
        "carried": carried,
    }
    if trials.depth is not None:
        f = trench_function(soil, wheel, (), ops=ops, trench_model=trench_model)
        depth = f.map(len(trials))(out["sinkage"][None, :], s[None, :], trials.slip_angle[None, :])
        pred["depth"] = np.asarray(depth[f.name_out().index("depth")]).ravel()
    return pred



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


__all__ = ["SCAN_FRACTIONS", "lowest_sinkage", "predict", "rms_rows"]
