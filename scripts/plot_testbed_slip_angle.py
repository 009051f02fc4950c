#!/usr/bin/env python
"""The testbed wheel's forces and sinkage against slip angle: model lines between the measured angles.

``testbed-calibrated`` on the k10-testbed wheel, locked (s = -1), rolling (s = 0) and driving
(s = 0.75), slip angle 0-90 deg in 1 deg steps, evaluated as the calibration does
(:func:`planner.calibration.predict`: exact reference model, the lowest sinkage that carries the load;
the force along the heading with the frontal bulldozing included). The load of each line is the mean
measured load of its trials at 0, 30, 60 and 90 deg, interpolated linearly in between (it falls from
about 25 to 15 N driving). The measured trials of data/wheel_testbed_trials.csv at those slip ratios
(within 0.02) are the markers. The lateral panel also shades 47-61 N at 75-90 deg: the range issue 13 reports as measured at
those angles and loads of 14-23 N, for trials that are not in the file. Between 60 and 90 deg the model
is an interpolation that the file cannot check (README, "Wheel model against the testbed trials").

With ``--cross-validate`` the figure also draws, thin, the model of each leave-one-slip-angle-out fit
(:func:`planner.calibration.cross_validate` of :data:`planner.calibration.TESTBED_FIT` from
``testbed-sand``, the README's calibration; about 2 min with 2 starts): how far the fitted parameters,
and with them the model between the measured angles, move when one angle is not seen. It prints
the spread of the lines at 15, 45 and 75 deg.

Writes docs/figures/wheel_testbed_slip_angle.png (the shipped figure is made with ``--cross-validate``).

Usage: python scripts/plot_testbed_slip_angle.py [--out docs/figures] [--cross-validate [--starts N]]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MPLBACKEND", "Agg")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from dynamics.presets import soil, wheel  # noqa: E402
from planner.calibration import TESTBED_FIT, FitSettings, Trials, cross_validate, load_trials, predict  # noqa: E402
from planner.io import atomic_savefig  # noqa: E402

SLIPS = (-1.0, 0.0, 0.75)
COLOURS = ("tab:red", "tab:blue", "tab:green")
BETAS_DEG = np.arange(0.0, 90.5, 1.0)
#: The lateral force issue 13 reports as measured at 75-90 deg, loads 14-23 N [N] (not in the file).
REPORTED_75_90 = (47.0, 61.0)


def line_load(trials: Trials, slip: float) -> np.ndarray:
    """The mean measured load [N] of the trials at ``slip`` per measured slip angle, interpolated on BETAS_DEG."""
    near = np.abs(trials.slip_ratio - slip) < 0.02
    angles = np.unique(trials.slip_angle_deg[near])
    means = [trials.load[near & (trials.slip_angle_deg == a)].mean() for a in angles]
    return np.interp(BETAS_DEG, angles, means)


def model_curves(trials: Trials, s=None) -> dict[float, dict]:
    """slip ratio -> predict() outputs along BETAS_DEG (and the "load" used), for soil ``s`` (default testbed-calibrated)."""
    s, w = s or soil("testbed-calibrated"), wheel("k10-testbed")
    n = BETAS_DEG.size
    out = {}
    for slip in SLIPS:
        load = line_load(trials, slip)
        t = Trials(slip_angle=np.radians(BETAS_DEG), slip_ratio=np.full(n, slip), load=load,
                   Fx=np.zeros(n), Fy=np.zeros(n), sinkage=np.zeros(n))
        out[slip] = {**predict(s, w, t), "load": load}
    return out


def fold_curves(trials: Trials, starts: int) -> dict[str, dict]:
    """Left-out angle label -> :func:`model_curves` of that leave-one-slip-angle-out fit."""
    base = soil("testbed-sand")
    rows = cross_validate(trials, wheel("k10-testbed"), base, TESTBED_FIT, settings=FitSettings(starts=starts))
    return {row["group"]: model_curves(trials, base.replace(**row["values"])) for row in rows}


def spread_lines(curves: dict, folds: dict[str, dict]) -> list[str]:
    """One line per slip ratio and angle: the shipped fit and the range of the folds' lines at 15, 45, 75 deg."""
    lines = []
    for slip in SLIPS:
        for a in (15, 45, 75):
            k = int(np.argmin(np.abs(BETAS_DEG - a)))
            parts = []
            for key, unit, scale in (("Fx", "N", 1.0), ("Fy", "N", 1.0), ("sinkage", "mm", 1e3)):
                v = [scale * f[slip][key][k] for f in folds.values()]
                parts.append(f"{key} {scale * curves[slip][key][k]:.1f} ({min(v):.1f} to {max(v):.1f}) {unit}")
            lines.append(f"s = {slip:g}, {a} deg, {curves[slip]['load'][k]:.1f} N: " + ", ".join(parts))
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--cross-validate", action="store_true",
                    help="also draw the leave-one-slip-angle-out fits (about 2 min)")
    ap.add_argument("--starts", type=int, default=2, help="starts per fold with --cross-validate (default 2)")
    args = ap.parse_args(argv)
    trials = load_trials(ROOT / "data" / "wheel_testbed_trials.csv")
    curves = model_curves(trials)
    folds = fold_curves(trials, args.starts) if args.cross_validate else {}
    for line in spread_lines(curves, folds) if folds else ():
        print(line)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    panels = (("Fx", "force along the heading Fx [N]", 1.0), ("Fy", "lateral force Fy [N]", 1.0),
              ("sinkage", "sinkage (grouser tips) [mm]", 1e3))
    for ax, (key, label, scale) in zip(axes, panels):
        for slip, colour in zip(SLIPS, COLOURS):
            p = curves[slip]
            carried = p["carried"]
            ax.plot(BETAS_DEG[carried], scale * p[key][carried], color=colour, label=f"model, s = {slip:g}")
            for i, f in enumerate(folds.values()):
                q = f[slip]
                ax.plot(BETAS_DEG[q["carried"]], scale * q[key][q["carried"]], color=colour, lw=0.7, ls=":",
                        label="fits with one slip angle left out" if i == 0 and slip == SLIPS[0] else None)
            near = np.abs(trials.slip_ratio - slip) < 0.02
            measured = {"Fx": trials.Fx, "Fy": trials.Fy, "sinkage": trials.sinkage}[key]
            ax.plot(trials.slip_angle_deg[near], scale * measured[near], "o", color=colour, mfc="none",
                    label=f"measured, s = {slip:g}")
        if key == "Fy":
            ax.fill_between([75.0, 90.0], *REPORTED_75_90, color="0.8", zorder=0,
                            label="reported at 75-90 deg (issue 13)")
        ax.axvspan(60.0, 90.0, color="0.95", zorder=-1)
        ax.set_xlabel("slip angle [deg]")
        ax.set_ylabel(label)
        ax.set_xticks([0, 15, 30, 45, 60, 75, 90])
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="upper left")
    fig.suptitle("testbed-calibrated, k10-testbed wheel: model (lines, at the trials' mean load interpolated "
                 "between the measured angles) and trials (markers); light: 60-90 deg, no trials between"
                 + ("; dotted: the fits with one slip angle left out" if folds else ""), fontsize=9)
    fig.tight_layout()
    path = atomic_savefig(fig, Path(args.out) / "wheel_testbed_slip_angle.png")
    plt.close(fig)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
