"""What a calibration says: the RMS tables and report text, the parity and force-slip figures.
"""

from __future__ import annotations

import numpy as np

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt  # noqa: E402

from dynamics.params import DEG, Soil, Wheel
from dynamics.wheel import evaluate_wheel
from planner.calibration.fit import FIT_RANGES, FitResult, FitSettings
from planner.calibration.model import predict, rms_rows
from planner.calibration.trials import Trials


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


__all__ = ["rms_table", "not_carried_lines", "not_improved_text", "report_text", "plot_parity",
           "plot_force_slip"]
