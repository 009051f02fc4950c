#!/usr/bin/env python
"""Wheel-model curves for the README: Fx, torque, sinkage and Fy against slip ratio.

For each soil (default icra2019 and the cohesive lunar simulant), the k10-mini wheel under a
10 N load, slip ratio s in [-1, 0.95] and slip angles beta in {0, 30, 60, 90} deg:
closed-form model as lines, reference (quadrature) model as markers, both from
:func:`dynamics.wheel.evaluate_wheel` (exact variant). Writes docs/figures/wheel_curves_<soil>.png
and docs/wheel_figures.md (image links and the numbers read off the same data: zero crossings of
Fx, the largest closed-form vs reference difference).

Usage: python scripts/plot_wheel.py [--out docs] [--soils icra2019 lunar] [--load 10]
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
from matplotlib.lines import Line2D  # noqa: E402

from dynamics.params import DEG  # noqa: E402
from dynamics.presets import soil, wheel  # noqa: E402
from dynamics.wheel import evaluate_wheel  # noqa: E402
from planner.io import atomic_savefig, atomic_write_text  # noqa: E402

WHEEL = "k10-mini"
BETAS_DEG = (0.0, 30.0, 60.0, 90.0)
S_LINE = np.linspace(-1.0, 0.95, 196)  # closed form, dense
S_MARK = np.linspace(-1.0, 0.95, 14)  # reference, sparse enough to see the line under it
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
#: (output key, axis label, scale from SI to the plotted unit)
PANELS = (("Fx", "drawbar pull $F_x$ [N]", 1.0), ("torque", "torque $T$ [N m]", 1.0),
          ("sinkage", "sinkage $z_0$ [mm]", 1e3), ("Fy", "lateral force $F_y$ [N]", 1.0))


def curves(soil_name: str, load: float, slip: np.ndarray, model: str) -> dict:
    """Wheel outputs on the (beta, s) grid: dict of arrays of shape (len(BETAS_DEG), len(slip))."""
    beta = np.asarray(BETAS_DEG)[:, None] * DEG
    return evaluate_wheel(soil(soil_name), wheel(WHEEL), slip_ratio=slip[None, :], slip_angle=beta,
                          load=load, model=model)


def zero_crossings(s: np.ndarray, f: np.ndarray) -> list[float]:
    """Slip ratios where f changes sign (linear interpolation between grid points)."""
    idx = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]
    return [float(s[i] - f[i] * (s[i + 1] - s[i]) / (f[i + 1] - f[i])) for i in idx]


def plot_soil(soil_name: str, load: float, line: dict, mark: dict):
    """One 2 x 2 figure: the four outputs of PANELS against s."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.2), sharex=True)
    for ax, (key, label, scale) in zip(axes.ravel(), PANELS):
        for i, colour in enumerate(COLOURS):
            ax.plot(S_LINE, scale * line[key][i], color=colour, lw=1.6)
            ax.plot(S_MARK, scale * mark[key][i], "o", color=colour, ms=4.5, mfc="none", mew=1.2)
        if key != "sinkage":  # signed quantities: mark the zero
            ax.axhline(0.0, color="0.6", lw=0.7, zorder=0)
        ax.axvline(0.0, color="0.6", lw=0.7, ls=":", zorder=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("slip ratio $s$ [-]  (-1 locked, 0 free rolling, >0 driving)")
    handles = [Line2D([], [], color=c, lw=1.6, label=f"$\\beta$ = {b:g} deg") for c, b in zip(COLOURS, BETAS_DEG)]
    handles += [Line2D([], [], color="k", lw=1.6, label="closed form"),
                Line2D([], [], color="k", ls="none", marker="o", mfc="none", label="reference (quadrature)")]
    fig.legend(handles=handles, loc="lower center", ncol=6, frameon=False, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(f"Wheel model: {WHEEL} wheel, soil {soil_name}, load {load:g} N\n"
                 f"({soil(soil_name).source})", fontsize=10.5)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def _argmax_at(f: np.ndarray) -> tuple[float, float]:
    """(beta [deg], s) of the largest value on the (beta, s) grid."""
    i, j = np.unravel_index(np.argmax(f), f.shape)
    return BETAS_DEG[i], float(S_LINE[j])


def summary(soil_name: str, load: float, line: dict, mark: dict, line_at_mark: dict) -> dict:
    """Numbers for the markdown, all read off the plotted data."""
    fx = line["Fx"]
    diff = {k: float(np.max(np.abs(line_at_mark[k] - mark[k]))) for k, _, _ in PANELS}
    return dict(soil=soil_name, load=load, diff=diff,
                fx_sign={b: _sign_behaviour(S_LINE, fx[i]) for i, b in enumerate(BETAS_DEG)},
                fx_locked=[float(v) for v in fx[:, 0]], fy_beta0=float(np.abs(line["Fy"][0]).max()),
                fy_max=float(line["Fy"].max()), fy_max_at=_argmax_at(line["Fy"]),
                sinkage_mm=(1e3 * float(line["sinkage"].min()), 1e3 * float(line["sinkage"].max())),
                fz_err=float(np.max(np.abs(mark["Fz"] - load))))


def _sign_behaviour(s: np.ndarray, f: np.ndarray) -> str:
    """'crosses zero at s = ...' or 'positive / negative throughout' for one curve."""
    c = zero_crossings(s, f)
    if c:
        return "crosses zero at s = " + ", ".join(f"{v:.2f}" for v in c)
    return f"{'positive' if f[0] > 0 else 'negative'} throughout ({f.min():.2f} to {f.max():.2f} N)"


def describe(info: dict) -> str:
    """Two or three sentences on one soil's figure."""
    fx = ", ".join(f"{b:g} deg {txt}" for b, txt in info["fx_sign"].items())
    locked = ", ".join(f"{v:.2f}" for v in info["fx_locked"])
    d = info["diff"]
    betas = ", ".join(f"{b:g}" for b in BETAS_DEG)
    (fy_beta, fy_s) = info["fy_max_at"]
    return (f"Fx against s, by slip angle: {fx}. Locked (s = -1) Fx is {locked} N for beta = {betas} deg. "
            f"At beta = 0 |Fy| is at most {info['fy_beta0']:.1g} N; Fy peaks at {info['fy_max']:.1f} N "
            f"(beta = {fy_beta:g} deg, s = {fy_s:.2f}); the sinkage that carries the load spans "
            f"{info['sinkage_mm'][0]:.1f}-{info['sinkage_mm'][1]:.1f} mm. Closed form and reference differ "
            f"by at most {d['Fx']:.3f} N in Fx, {d['Fy']:.3f} N in Fy, {d['torque']:.4f} N m in torque and "
            f"{1e3 * d['sinkage']:.3f} mm in sinkage (reference |Fz - load| <= {info['fz_err']:.0e} N).")


def markdown(infos: list[dict], fig_names: list[str]) -> str:
    lines = ["# Wheel model curves (`scripts/plot_wheel.py`)", "",
             f"The {WHEEL} wheel (seed paper Table I: r 48 mm, b 50 mm, grousers 5 mm) under a "
             f"{infos[0]['load']:g} N load: drawbar pull Fx (along the heading, without frontal "
             "bulldozing), driving torque, sinkage z0 and lateral force Fy (along the axle, positive to "
             "the wheel's right) against the slip ratio s in [-1, 0.95], for slip angles "
             f"beta = {', '.join(f'{b:g}' for b in BETAS_DEG)} deg. Lines: closed-form model; markers: "
             "reference (Gauss-Legendre quadrature) model; both `dynamics.wheel.evaluate_wheel`, exact "
             "variant, sinkage from the load. s is measured on the travel speed (`dynamics.kinematics`): at "
             "beta = 90 deg the heading has no velocity component, so the shear displacement along the "
             "heading, j_x = R (theta_1 - theta), does not depend on s; Fx, torque and sinkage change there "
             "only for s > 0, through theta_m = (c1 + c2 s) theta_1, while Fy still falls with s through "
             "the lateral shear j_y ~ 1/rho. Regenerate with `python scripts/plot_wheel.py`.", ""]
    for info, name in zip(infos, fig_names):
        lines += [f"## {info['soil']}", "", f"![wheel curves, {info['soil']}](figures/{name})", "",
                  describe(info), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"), help="docs folder (figures go to <out>/figures)")
    ap.add_argument("--soils", nargs="+", default=["icra2019", "lunar"], help="soil presets")
    ap.add_argument("--load", type=float, default=10.0, help="vertical load [N]")
    args = ap.parse_args(argv)
    out = Path(args.out)
    infos, names = [], []
    for name in args.soils:
        line = curves(name, args.load, S_LINE, "closed-form")
        mark = curves(name, args.load, S_MARK, "reference")
        line_at_mark = curves(name, args.load, S_MARK, "closed-form")
        fig = plot_soil(name, args.load, line, mark)
        fname = f"wheel_curves_{name}.png"
        print(atomic_savefig(fig, out / "figures" / fname))
        plt.close(fig)
        infos.append(summary(name, args.load, line, mark, line_at_mark))
        names.append(fname)
    text = markdown(infos, names)
    print(atomic_write_text(out / "wheel_figures.md", text + "\n"))
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
