#!/usr/bin/env python
"""Figures of the screw systems from the seed's own parameters (Nagaoka 2011), for docs/screw.md.

Writes docs/figures/screw_<name>.png and prints the numbers docs/screw.md quotes:

* ``fig3_16``: the effective shearing distance d_s against eta (eq. 3.31, Fig. 3.16(b));
* ``fig3_18``: the front's bulldozing F_Bx against h_B, dry sand and the lunar soil (Fig. 3.18);
* ``fig3_19``: the angle components cos xi, -sin xi against cos theta, -sin theta (Fig. 3.19);
* ``fig3_20``: the rover's drawbar pull against slip, varying eta, c3, c4 (Fig. 3.20(a)-(c));
* ``fig3_21``: the rover against equal-area wheeled and tracked vehicles at h = 0.03 m (Fig. 3.21);
* ``fig3_23``: the synthetic model, one unit and the rover against the wheeled vehicle (Fig. 3.23);
* ``fig5_6``: the propulsive depth limit of Table 5.5 (Fig. 5.6);
* ``drill``: the SSD drill's torque and thrust against depth, nominal quartz sand (5.5);
* ``drill_parametric``: the parametric analysis of 5.5.3 (torque against depth, one parameter at a time).

All from :mod:`dynamics.screw` (exact variant). Usage:
python scripts/plot_screw.py [--out docs/figures] [--only NAME ...]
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

from dynamics.branching import EXACT  # noqa: E402
from dynamics.params import DEG  # noqa: E402
from dynamics.presets import soil  # noqa: E402
from dynamics.screw.comparison import vehicle_drawbar_pulls, vehicle_loads  # noqa: E402
from dynamics.screw.depth_limit import required_mass  # noqa: E402
from dynamics.screw.drill import evaluate_drill  # noqa: E402
from dynamics.screw.geometry import profile_angle, shearing_distance  # noqa: E402
from dynamics.screw.presets import borer, cavity_soil, drill_screw, screw_unit  # noqa: E402
from dynamics.screw.rover import evaluate_screw, front_bulldozing  # noqa: E402
from planner.io import atomic_savefig  # noqa: E402

SLIP = np.linspace(0.0, 1.0, 41)
UNIT = screw_unit("nagaoka-eta16")
LUNAR = soil("lunar")
SAND, SSD = cavity_soil("quartz-sand"), drill_screw("ssd")
#: The drill's kinematics: the seed's text ends before them (docs/screw.md): 1 rev/s, 5 mm/s.
ROTATION, PENETRATION = 1.0, 0.005
DEPTH = np.linspace(0.01, 1.0, 100)


def fig3_16():
    eta = np.linspace(1, 89, 177)
    scale = np.pi * (UNIT.flight_radius + UNIT.cylinder_radius)
    ds = np.array([shearing_distance(UNIT.replace(slope_angle=e * DEG)) for e in eta]) / scale
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(eta, ds)
    ax.axvline(45, color="0.6", ls=":", lw=0.8)
    ax.text(20, 3, "$f_s < 0$", ha="center")
    ax.text(67, 3, "$f_s \\geq 0$", ha="center")
    ax.set(xlim=(0, 90), ylim=(0, 4), xlabel="screw slope angle $\\eta$ [deg]",
           ylabel="$d_s / \\pi (R_0 + r_0)$ [-]", title="Effective shearing distance (eq. 3.31)")
    ax.grid(alpha=0.3)
    i45 = int(np.argmin(np.abs(eta - 45)))
    return fig, [f"fig3_16: d_s / pi (R0 + r0) = {ds[i45]:.3f} at 45 deg; "
                 + ", ".join(f"{e:g} deg {shearing_distance(UNIT.replace(slope_angle=e * DEG)) * 1e3:.1f} mm"
                             for e in (5, 16, 30))]


def fig3_18():
    hb = np.linspace(0.0005, 0.06, 120)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    lines = []
    offset = UNIT.flight_radius - UNIT.cylinder_radius
    for name, label in (("dry-sand", "dry sand (Wong)"), ("lunar", "lunar soil (Table 3.4)")):
        fx = np.array([float(front_bulldozing(soil(name), UNIT, offset + h, 0.0, EXACT)[0]) for h in hb])
        ax.plot(hb, fx, label=label)
        lines.append(f"{name} {fx[np.argmin(np.abs(hb - 0.03))]:.2f} N at h_B = 30 mm, {fx[-1]:.2f} N at 60 mm, "
                     f"largest {fx.max():.2f} N at {hb[np.argmax(fx)] * 1e3:.0f} mm")
    ax.set(xlim=(0, 0.06), ylim=(0, None), xlabel="bulldozing sinkage $h_B$ [m]",
           ylabel="motion resistance $F_{Bx}$ [N]", title="Front bulldozing, $\\alpha$ = 0 (eqs. 3.32-3.33)")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig, ["fig3_18: " + "; ".join(lines)]


def fig3_19():
    theta = np.linspace(0, 89.5, 180) * DEG
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4), sharey=True)
    for ax, eta in zip(axes, (15, 30, 45, 60)):
        xi = np.array([float(profile_angle(UNIT.replace(slope_angle=eta * DEG), t)) for t in theta])
        deg = theta / DEG
        ax.plot(deg, np.cos(xi), label="$\\cos\\xi$")
        ax.plot(deg, np.cos(theta), "--", label="$\\cos\\theta$")
        ax.plot(deg, -np.sin(xi), label="$-\\sin\\xi$")
        ax.plot(deg, -np.sin(theta), "--", label="$-\\sin\\theta$")
        ax.set(title=f"$\\eta$ = {eta} deg", xlabel="screw angle $\\theta$ [deg]", xlim=(0, 90), ylim=(-1, 1))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("angle components for drawbar pull")
    axes[0].legend(fontsize=8)
    return fig, []


def fig3_20():
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    out = []
    cases = (
        ("(a) c3 = 0.2, c4 = 0.03", [(f"$\\eta$ = {e} deg", screw_unit(f"nagaoka-eta{e}"), 0.03) for e in (5, 16, 30)]),
        ("(b) c4 = 0.03, $\\eta$ = 16 deg", [(f"c3 = {c}", UNIT.replace(rear_angle_ratio=c), 0.03)
                                            for c in (0.2, 0.5, 0.8)]),
        ("(c) c3 = 0.2, $\\eta$ = 16 deg", [(f"c4 = {c}", UNIT, c) for c in (0.03, 0.02, 0.01)]),
    )
    for ax, (title, curves) in zip(axes, cases):
        ends = []
        for label, unit, c4 in curves:
            fx = evaluate_screw(LUNAR.replace(slip_sinkage=c4), unit, sinkage=0.01, slip=SLIP)["Fx"]
            ax.plot(SLIP, fx, label=label)
            ends.append(f"{label.replace('$', '').replace(chr(92) + 'eta', 'eta')} {fx[-1]:.1f} N")
        ax.set(title=title, xlabel="slip $s_x$ [-]", ylabel="drawbar pull $F_x$ [N]", xlim=(0, 1))
        ax.axhline(0, color="0.6", lw=0.7)
        ax.legend()
        ax.grid(alpha=0.3)
        out.append(f"{title.split(')')[0]}) at s = 1: " + ", ".join(ends))
    fig.suptitle("Screw Drive Rover, conventional model, lunar soil, h0 = 0.01 m (Fig. 3.20)", fontsize=10.5)
    fig.tight_layout()
    return fig, ["fig3_20: " + "; ".join(out)]


def _comparison(ax, unit, model, title, keys=("screw", "wheeled", "tracked")):
    """The rover against the equal-area vehicles ``keys`` at h = 0.03 m; the summary line."""
    both = vehicle_drawbar_pulls(LUNAR, unit, 0.03, SLIP, model=model)
    out = {k: both[k] for k in keys}
    loads = {k: v for k, v in vehicle_loads(LUNAR, unit, 0.03).items() if k in keys}
    labels = {"screw": "Screw Drive Rover", "wheeled": "wheeled vehicle (4 wheels)",
              "tracked": "tracked vehicle (2 tracks)"}
    for key, values in out.items():
        ax.plot(SLIP, values, label=f"{labels[key]}, carries {loads[key]:.0f} N")
    # the tracks' flat plates carry far more at the same sinkage: their curve leaves the axis (said in the text)
    if "tracked" in out:
        top = max(3.0 * float(out["screw"].max()), 20.0)
        ax.set_ylim(1.15 * min(float(out["wheeled"].min()), float(out["screw"].min())), top)
        ax.annotate(f"tracked: {out['tracked'].max():.0f} N at s = 1", xy=(0.98, 0.97), xycoords="axes fraction",
                    ha="right", va="top", fontsize=8, color="tab:green")
    ax.axhline(0, color="0.6", lw=0.7)
    ax.set(title=title, xlabel="slip [-]", ylabel="drawbar pull $F_x$ [N]", xlim=(0, 1))
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return (", ".join(f"{k} {v.min():.1f} to {v.max():.1f} N" for k, v in out.items()) + "; loads carried "
            + ", ".join(f"{k} {v:.0f} N" for k, v in loads.items()))


def fig3_21():
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    text = _comparison(ax, UNIT.replace(rear_angle_ratio=0.8), "conventional",
                       "Equal contact area, h = 0.03 m, c3 = 0.8, c4 = 0 (Fig. 3.21)")
    return fig, ["fig3_21: " + text]


def fig3_23():
    unit = UNIT.replace(rear_angle_ratio=1.0, transport_factor=0.1)
    fixed = LUNAR.replace(slip_sinkage=0.0)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    single = evaluate_screw(fixed, unit, sinkage=0.03, slip=SLIP, model="synthetic", single=True)["Fx"]
    axes[0].plot(SLIP, single, label="single screw unit")
    axes[0].set(title="(a) synthetic model, c3 = 1, c4 = 0, c5 = 0.1, h0 = 0.03 m", xlabel="slip [-]",
                ylabel="drawbar pull $F_x$ [N]", xlim=(0, 1))
    axes[0].axhline(0, color="0.6", lw=0.7)
    axes[0].legend()
    axes[0].grid(alpha=0.3)
    text = _comparison(axes[1], unit, "synthetic", "(b) comparative simulation, equal contact area",
                       keys=("screw", "wheeled"))
    fig.tight_layout()
    return fig, [f"fig3_23: single unit {single[0]:.2f} N at s = 0, {single[len(SLIP) // 2]:.2f} N at 0.5, "
                 f"{single[-1]:.2f} N at 1; {text}"]


def fig5_6():
    h = np.linspace(0, 1.0, 101)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    out = []
    for ax, name, title in ((axes[0], "boring-drill", "(a) boring drill, $H_r = h$"),
                            (axes[1], "subsurface-explorer", "(b) subsurface explorer, $H_r$ = 0.3 m")):
        b = borer(name)
        for mk in (0.2, 0.4, 0.6, 0.8):
            mass = np.array([float(required_mass(b, x, mk)) for x in h])
            ax.plot(mass, h * 1e3, label=f"$\\mu K_P$ = {mk}")
        ax.invert_yaxis()
        ax.set(title=title, xlabel="required mass ($\\times g = F_r$ [N]) [kg]", ylabel="apex depth [mm]")
        ax.legend()
        ax.grid(alpha=0.3)
        out.append(f"{name} at 1 m: " + ", ".join(f"{float(required_mass(b, 1.0, mk)):.1f} kg" for mk in (0.2, 0.8)))
    fig.suptitle("Propulsive depth limit (eq. 5.2, Table 5.5; Fig. 5.6)", fontsize=10.5)
    fig.tight_layout()
    return fig, ["fig5_6 (mu K_P 0.2, 0.8): " + "; ".join(out)]


def drill():
    out = evaluate_drill(SAND, SSD, depth=DEPTH, rotation_speed=ROTATION, penetration_speed=PENETRATION)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    axes[0].plot(out["torque"], DEPTH)
    axes[0].set(xlabel="torque $M_T$ [N m]", ylabel="apex depth $h$ [m]")
    axes[1].plot(out["thrust"], DEPTH)
    axes[1].axvline(0, color="0.6", lw=0.7)
    axes[1].set(xlabel="thrust (downward > 0) [N]", ylabel="apex depth $h$ [m]")
    for ax in axes:
        ax.invert_yaxis()
        ax.grid(alpha=0.3)
    fig.suptitle(f"SSD drill in nominal quartz sand, {ROTATION * 60:g} rpm, {PENETRATION * 1e3:g} mm/s (5.5)",
                 fontsize=10.5)
    fig.tight_layout()
    at = {d: int(np.argmin(np.abs(DEPTH - d))) for d in (0.1, 0.3, 1.0)}
    positive = out["thrust"] >= 0
    last = DEPTH[np.nonzero(positive)[0].max() + 1] if positive.any() else DEPTH[0]
    return fig, ["drill: torque " + ", ".join(f"{out['torque'][i]:.3f} N m at {d:g} m" for d, i in at.items())
                 + "; thrust " + ", ".join(f"{out['thrust'][i]:.2f} N at {d:g} m" for d, i in at.items())
                 + f"; thrust at most {out['thrust'].max():.3f} N (at {DEPTH[np.argmax(out['thrust'])]:.2f} m), "
                 f"negative from {last:.2f} m"]


#: 5.5.3's parameters, each varied about the nominal quartz sand (field, label, values, scale for the legend).
PARAMETRIC = (
    ("friction_angle", "$\\phi$ [deg]", (28 * DEG, 33 * DEG, 38 * DEG), 1 / DEG),
    ("at_rest_ratio", "$K_0$", (0.4, 0.5, 0.6), 1.0),
    ("plastic_volume_change", "$\\Delta$", (0.01, 0.03, 0.1), 1.0),
    ("poisson_ratio", "$\\nu$", (0.3, 0.4, 0.49), 1.0),
    ("youngs_modulus", "$E$ [MPa]", (0.5e6, 1.0e6, 2.0e6), 1e-6),
    ("wall_friction", "$\\mu$", (0.3, 0.5, 0.7), 1.0),
)


def drill_parametric():
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), sharey=True)
    out = []
    for ax, (field, label, values, scale) in zip(axes.ravel(), PARAMETRIC):
        at1 = []
        for v in values:
            t = evaluate_drill(SAND.replace(**{field: v}), SSD, depth=DEPTH, rotation_speed=ROTATION,
                               penetration_speed=PENETRATION)["torque"]
            ax.plot(t, DEPTH, label=f"{label} = {v * scale:g}")
            at1.append(f"{v * scale:g}: {t[-1]:.2f}")
        ax.set(xlabel="torque $M_T$ [N m]")
        ax.legend(fontsize=8)
        out.append(f"{field} ({', '.join(at1)})")
    # the screw's kinematics and geometry, which the seed's text does not reach
    ax = axes.ravel()[6]
    at1 = []
    for v in (0.002, 0.005, 0.01):
        t = evaluate_drill(SAND, SSD, depth=DEPTH, rotation_speed=ROTATION, penetration_speed=v)["torque"]
        ax.plot(t, DEPTH, label=f"$v_z / f$ = {v * 1e3:g} mm/rev")
        at1.append(f"{v * 1e3:g} mm/rev: {t[-1]:.2f}")
    ax.set(xlabel="torque $M_T$ [N m]")
    ax.legend(fontsize=8)
    out.append("advance (" + ", ".join(at1) + ")")
    ax = axes.ravel()[7]
    at1 = []
    for v in (5 * DEG, 10 * DEG, 20 * DEG):
        t = evaluate_drill(SAND, SSD.replace(slope_angle=v), depth=DEPTH, rotation_speed=ROTATION,
                           penetration_speed=PENETRATION)["torque"]
        ax.plot(t, DEPTH, label=f"$\\eta$ = {v / DEG:g} deg")
        at1.append(f"{v / DEG:g} deg: {t[-1]:.2f}")
    ax.set(xlabel="torque $M_T$ [N m]")
    ax.legend(fontsize=8)
    out.append("slope angle (" + ", ".join(at1) + ")")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("apex depth $h$ [m]")
    axes[0, 0].invert_yaxis()
    fig.suptitle("Parametric analysis of the SSD drill about the nominal quartz sand (5.5.3)", fontsize=10.5)
    fig.tight_layout()
    return fig, ["drill_parametric, torque at 1 m [N m]: " + "; ".join(out)]


FIGURES = {f.__name__: f for f in (fig3_16, fig3_18, fig3_19, fig3_20, fig3_21, fig3_23, fig5_6, drill,
                                    drill_parametric)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="folder of the PNGs")
    p.add_argument("--only", nargs="+", choices=sorted(FIGURES), help="only these figures")
    args = p.parse_args(argv)
    for name in args.only or FIGURES:
        fig, lines = FIGURES[name]()
        path = atomic_savefig(fig, args.out / f"screw_{name}.png")
        plt.close(fig)
        print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
        for line in lines:
            print("  " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
