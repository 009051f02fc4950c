#!/usr/bin/env python
"""Reproduce Figs. 2, 6, 7, 8 and 9 of Pavlov & Johnson (ICRA 2019) with dynamics.trench and dynamics.wheel.

Writes docs/figures/trench_shapes.png, trench_fig6.png ... trench_fig9b.png with the default
(``reference``) reading of the trench model, prints the numbers behind the paper's insights
(Sec. IV) under both readings (``reference``, ``paper``), where the two readings differ on the
authors' 75-case grid (tests/data/trench_reference_paper_grid.json), and the smooth-vs-exact
deviation tables, and writes them into docs/trench.md between the markers
``<!-- reproduce_paper:begin -->`` and ``<!-- reproduce_paper:end -->``.

Usage: python scripts/reproduce_paper.py [--out docs] [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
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
from matplotlib.colors import ListedColormap  # noqa: E402

from dynamics.branching import Ops  # noqa: E402
from dynamics.params import DEG  # noqa: E402
from dynamics.presets import soil, wheel  # noqa: E402
from dynamics.trench import (TRENCH_MODELS, classify_shape, evaluate_trench, pointed_flat_margin,  # noqa: E402
                             slip_angle_switches, trench_profile)
from dynamics.wheel import evaluate_wheel  # noqa: E402
from planner.section_plot import draw_cross_section  # noqa: E402
from planner.io import atomic_savefig, atomic_write_text  # noqa: E402

SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")
LOAD = 10.0  # N, Fig. 9
SHAPES = ("pointed", "flat", "stepped")
MODEL = "reference"  # the reading the figures show (the default)
GRID_DATA = ROOT / "tests" / "data" / "trench_reference_paper_grid.json"
BEGIN, END = "<!-- reproduce_paper:begin -->", "<!-- reproduce_paper:end -->"


def tractive_effort(w: dict, beta: np.ndarray) -> np.ndarray:
    """Force [N] the trenching wheel needs along its direction of travel (its resistance, Fig. 9b).

    The soil force on the wheel resolved on the travel direction is
    Fx cos(beta) - Fy sin(beta) - bulldozing cos(beta) (Fx along the heading,
    Fy along the axle positive to the wheel's right, bulldozing against the
    heading); the effort is its negative.
    """
    return -(w["Fx"] * np.cos(beta) - w["Fy"] * np.sin(beta) - w["bulldozing"] * np.cos(beta))


# -- Fig. 7 -----------------------------------------------------------------------------


def fig7(out: Path) -> list[str]:
    nominal = dict(h0=0.012, s=0.0, beta=45.0)
    variations = [
        ("sinkage h0", "h0", [0.006, 0.012, 0.018, 0.024], lambda v: f"h0 = {v * 1e3:.0f} mm"),
        ("slip angle", "beta", [0.0, 22.5, 45.0, 67.5, 90.0], lambda v: f"beta = {v:g} deg"),
        ("slip ratio", "s", [-0.5, 0.0, 0.5, 0.9], lambda v: f"s = {v:g}"),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5))
    lines = []
    p = trench_profile(SOIL, WHEEL, nominal["h0"], nominal["s"], nominal["beta"] * DEG)
    draw_cross_section(axes[0, 0], p, WHEEL, nominal["h0"], nominal["beta"] * DEG, label="nominal")
    axes[0, 0].set_title("nominal: h0 = 12 mm, beta = 45 deg, s = 0", fontsize=9)
    axes[0, 0].legend(fontsize=7)
    lines.append(f"nominal: {p.shape}, depth {p.depth * 1e3:.2f} mm, width {p.width * 1e3:.1f} mm")
    colors = plt.cm.viridis(np.linspace(0, 0.9, 5))
    for ax, (title, key, values, fmt) in zip(axes.ravel()[1:], variations):
        for c, v in zip(colors, values):
            x = dict(nominal, **{key: v})
            q = trench_profile(SOIL, WHEEL, x["h0"], x["s"], x["beta"] * DEG)
            draw_cross_section(ax, q, WHEEL, x["h0"], x["beta"] * DEG, label=fmt(v), color=c, outline=False)
            lines.append(f"{fmt(v)}: {q.shape}, depth {q.depth * 1e3:.2f} mm, piles L/R "
                         f"{q.pile_left * 1e3:.1f}/{q.pile_right * 1e3:.1f} mm, width {q.width * 1e3:.1f} mm")
        ax.set_title(f"varying {title}", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 7: trench cross-sections (seen from behind; wheel turned right)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, out / "trench_fig7.png")
    plt.close(fig)
    return lines


# -- Figs. 2 and 6 ------------------------------------------------------------------------------


def fig6(out: Path) -> list[str]:
    """Model side of Fig. 6: h0 = 15 mm over the experiment grid of Sec. III."""
    h0 = 0.015
    slips = [-1.0, -0.5, 0.0, 0.8, 0.9]
    angles = [0.0, 22.5, 45.0, 67.5, 90.0]
    fig, axes = plt.subplots(len(slips), len(angles), figsize=(15, 9))
    lines = []
    for i, s in enumerate(slips):
        row = []
        for j, b in enumerate(angles):
            p = trench_profile(SOIL, WHEEL, h0, s, b * DEG)
            ax = axes[i, j]
            draw_cross_section(ax, p, WHEEL, h0, b * DEG, outline=False)
            ax.set_title(f"s = {s:g}, beta = {b:g}: {p.shape}", fontsize=8)
            ax.set_xlabel("")
            ax.set_ylabel("")
            row.append(f"{p.shape[0]}{p.depth * 1e3:.1f}")
        lines.append(f"s = {s:+.1f}: " + ", ".join(f"beta {b:g}: {r}" for b, r in zip(angles, row)))
    for ax in axes[:, 0]:
        ax.set_ylabel("z [mm]")
    for ax in axes[-1]:
        ax.set_xlabel("y [mm]")
    fig.suptitle("Fig. 6 (model): h0 = 15 mm over the experiment grid; p/f/s = pointed/flat/stepped, "
                 "number = depth [mm]", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, out / "trench_fig6.png")
    plt.close(fig)
    return ["shape letter and depth [mm] per trench: " + "; ".join(lines)]


def fig2(out: Path) -> list[str]:
    """Every shape of Figs. 2, 4 and 6 by the parameters that produce it (those of the tests)."""
    cases = [  # each shape of the reference reading, at states of the authors' grid where possible
        ("pointed", 0.025, 0.0, 75.0), ("flat at h0", 0.015, 0.0, 45.0), ("step on the bottom", 0.005, 0.8, 45.0),
        ("step into the far wall (pointed trench)", 0.025, 0.9, 22.5), ("filled in (beta 0, high slip)", 0.015, 0.9, 0.0),
        ("soil on one side", 0.015, 0.95, 85.0),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(13, 5.5))
    lines = []
    for ax, (name, h0, s, b) in zip(axes.ravel(), cases):
        p = trench_profile(SOIL, WHEEL, h0, s, b * DEG)
        draw_cross_section(ax, p, WHEEL, h0, b * DEG)
        ax.set_title(f"{name}: h0 {h0 * 1e3:g} mm, s {s:g}, beta {b:g} deg -> {p.shape}", fontsize=8)
        lines.append(f"{name} (h0 {h0 * 1e3:g} mm, s {s:g}, beta {b:g} deg): {p.shape}, depth "
                     f"{p.depth * 1e3:.1f} mm, p3 {p.bottom_width * 1e3:.1f}, q {p.step_width * 1e3:.1f}, "
                     f"m {p.step_height * 1e3:.1f}, piles L/R {p.pile_left * 1e3:.1f}/{p.pile_right * 1e3:.1f} mm")
    fig.suptitle("Trench shapes of Figs. 2, 4 and 6 (dashed: the wheel seen along its travel)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, out / "trench_shapes.png")
    plt.close(fig)
    return lines


# -- Fig. 8 -----------------------------------------------------------------------------


def fig8(out: Path, n: int) -> list[str]:
    h0 = 0.010
    s = np.linspace(-1.0, 0.95, n)
    beta = np.linspace(0.0, 90.0, n + 11)
    S, B = np.meshgrid(s, beta, indexing="ij")
    r = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=S.ravel(), slip_angle=B.ravel() * DEG, y_grid=())
    shape = np.array([SHAPES.index(classify_shape(p, q)) for p, q in zip(r["bottom_width"], r["step_width"])])
    shape = shape.reshape(S.shape)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    cmap = ListedColormap(["#4c72b0", "#dd8452", "#55a868"])
    ax.pcolormesh(B, S, shape, cmap=cmap, vmin=-0.5, vmax=2.5, shading="nearest")
    for i, name in enumerate(SHAPES):
        ax.plot([], [], "s", color=cmap(i), label=name)
    switches = slip_angle_switches(WHEEL, h0, MODEL).ravel() / DEG  # 10, 80, corners aligned, even split
    high = float(switches[2])
    for b in switches:
        ax.axvline(b, color="k", lw=0.6, ls=":")
    ax.set_xlabel("slip angle beta [deg]")
    ax.set_ylabel("slip ratio s")
    ax.set_title("Fig. 8: trench shape at h0 = 10 mm (flat: p3 > 0, stepped: q > 0)", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    atomic_savefig(fig, out / "trench_fig8.png")
    plt.close(fig)
    frac = {name: float(np.mean(shape == i)) for i, name in enumerate(SHAPES)}
    stepped_b = B[shape == 2]
    return ["shares of the (s, beta) grid: " + ", ".join(f"{k} {v:.0%}" for k, v in frac.items()),
            (f"stepped trenches for beta in [{stepped_b.min():.1f}, {stepped_b.max():.1f}] deg " if stepped_b.size
             else "no stepped trench ")
            + f"(regime boundaries: 10 deg, corners aligned at {high:.1f} deg, 80 deg"
            + (f", even split by area up to {switches[3]:.1f} deg)" if len(switches) > 3 else ")")]


# -- Fig. 9 -----------------------------------------------------------------------------


def fig9(out: Path, n: int, model: str = MODEL) -> tuple[list[str], dict]:
    """Fig. 9 under the ``model`` reading; the figures are drawn for :data:`MODEL` only."""
    s = np.linspace(-0.9, 0.9, n)
    beta = np.linspace(0.0, 90.0, 2 * n - 1)
    S, B = np.meshgrid(s, beta, indexing="ij")
    w = evaluate_wheel(SOIL, WHEEL, slip_ratio=S, slip_angle=B * DEG, load=LOAD)
    h0 = w["sinkage"]
    r = evaluate_trench(SOIL, WHEEL, sinkage=h0.ravel(), slip_ratio=S.ravel(), slip_angle=B.ravel() * DEG,
                        y_grid=(), trench_model=model)
    depth = r["depth"].reshape(S.shape)
    effort = tractive_effort(w, B * DEG)
    if model == MODEL:
        draw_fig9(out, s, beta, S, B, h0, depth, effort)
    return fig9_numbers(s, beta, S, B, h0, depth, effort, model)


def draw_fig9(out: Path, s, beta, S, B, h0, depth, effort) -> None:

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, data, title, lo in ((axes[0], h0, f"sinkage h0 under {LOAD:g} N [mm]", float(h0.min())),
                                (axes[1], depth, "maximum trench depth [mm]", 0.0)):
        im = ax.pcolormesh(B, S, data * 1e3, shading="nearest", cmap="copper_r", vmin=lo * 1e3,
                           vmax=float(h0.max()) * 1e3)
        fig.colorbar(im, ax=ax)
        ax.set_xlabel("slip angle beta [deg]")
        ax.set_ylabel("slip ratio s")
        ax.set_title(title, fontsize=9)
    axes[1].contour(B, S, (h0 - depth) * 1e3, levels=[0.01], colors="w", linewidths=0.8)
    colors = plt.cm.viridis(np.linspace(0, 0.9, 4))
    for c, sv in zip(colors, (-0.5, 0.0, 0.5, 0.9)):
        i = int(np.argmin(np.abs(s - sv)))
        axes[2].plot(beta, -depth[i] * 1e3, color=c, label=f"depth, s = {s[i]:+.2f}")
        axes[2].plot(beta, -h0[i] * 1e3, color=c, ls="--", lw=0.8)
    axes[2].set_xlabel("slip angle beta [deg]")
    axes[2].set_ylabel("-depth (solid), -sinkage (dashed) [mm]")
    axes[2].legend(fontsize=7)
    axes[2].set_title("deeper is lower, as in the paper", fontsize=9)
    fig.suptitle("Fig. 9a: sinkage and trench depth over (s, beta); white line: flat bottom at h0 "
                 "(the surfaces meet)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, out / "trench_fig9a.png")
    plt.close(fig)

    fig = plt.figure(figsize=(7.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(B, S, effort, cmap="viridis")
    ax.set_xlabel("slip angle [deg]")
    ax.set_ylabel("slip ratio")
    ax.set_zlabel("tractive effort [N]")
    ax.set_title("Fig. 9b: force the trenching wheel needs along its travel", fontsize=9)
    atomic_savefig(fig, out / "trench_fig9b.png")
    plt.close(fig)


def fig9_numbers(s, beta, S, B, h0, depth, effort, model: str) -> tuple[list[str], dict]:
    best_beta = beta[np.argmax(depth, axis=1)]
    in_5060 = float(np.mean((best_beta >= 50) & (best_beta <= 60)))
    in_4070 = float(np.mean((best_beta >= 40) & (best_beta <= 70)))
    i, j = np.unravel_index(np.argmax(h0), h0.shape)
    k, m = np.unravel_index(np.argmax(depth), depth.shape)
    corr = float(np.corrcoef(depth.ravel(), effort.ravel())[0, 1])
    deep = depth >= 0.95 * depth.max()
    lines = [
        "argmax-beta of trench depth per slip ratio: "
        + ", ".join(f"s={sv:+.2f}: {bv:.0f}" for sv, bv in zip(s, best_beta)),
        f"share of slip ratios whose deepest trench is at beta in [50, 60] deg: {in_5060:.0%}; "
        f"in [40, 70] deg: {in_4070:.0%}",
        f"deepest sinkage {h0[i, j] * 1e3:.2f} mm at beta = {beta[j]:.0f} deg, s = {s[i]:+.2f}; "
        f"at beta = 0 the sinkage is the largest for {np.mean(np.argmax(h0, axis=1) == 0):.0%} of slip ratios",
        f"deepest trench {depth[k, m] * 1e3:.2f} mm at beta = {beta[m]:.0f} deg, s = {s[k]:+.2f} "
        f"(sinkage there {h0[k, m] * 1e3:.2f} mm); tractive effort there {effort[k, m]:.2f} N",
        f"tractive effort over the grid: {effort.min():.2f} .. {effort.max():.2f} N; over the trenches within "
        f"5% of the deepest: {effort[deep].min():.2f} .. {effort[deep].max():.2f} N",
        f"Pearson correlation of trench depth with tractive effort: {corr:+.2f}",
    ]
    centres = {}
    for h in (0.010, 0.015, 0.020, 0.025):
        rh = evaluate_trench(SOIL, WHEEL, sinkage=h, slip_ratio=S.ravel(), slip_angle=B.ravel() * DEG, y_grid=(),
                             trench_model=model)
        dh = rh["depth"].reshape(S.shape)
        full = B[dh >= h * (1 - 1e-9)]
        if full.size:
            centres[h] = 0.5 * (full.min() + full.max())
            lines.append(f"fixed sinkage h0 = {h * 1e3:.0f} mm (soil-flow model alone): depth reaches h0 "
                         f"for beta in [{full.min():.0f}, {full.max():.0f}] deg (centre {centres[h]:.0f} deg) "
                         f"somewhere in s; argmax-beta of depth per s: median "
                         f"{np.median(beta[np.argmax(dh, axis=1)]):.0f} deg")
        else:
            lines.append(f"fixed sinkage h0 = {h * 1e3:.0f} mm (soil-flow model alone): depth never reaches h0 "
                         f"(deepest {dh.max() * 1e3:.2f} mm at beta = {B.ravel()[np.argmax(dh)]:.0f} deg)")
    i0 = int(np.argmin(np.abs(s)))
    plateau_drop = float(np.interp(45.0, beta, depth[i0]) - np.interp(60.0, beta, depth[i0]))
    corner = float(np.median(slip_angle_switches(WHEEL, h0.ravel(), model)[2]) / DEG)
    stats = dict(plateau_drop=plateau_drop, in_5060=in_5060, in_4070=in_4070, corr=corr, best_beta=best_beta, s=s,
                 sink_beta=beta[j], effort_deep_min=effort[deep].min(), effort_range=(effort.min(), effort.max()),
                 deepest=depth[k, m], deepest_beta=beta[m], corner=corner, centres=centres,
                 sink_share=float(np.mean(np.argmax(h0, axis=1) == 0)), sink_max=h0[i, j])
    return lines, stats


# -- smooth vs exact ---------------------------------------------------------------------------


def deviation_table(n: int, model: str = MODEL) -> list[str]:
    """Mean |z_smooth - z_exact| over the disturbed width, Table I wheel, h0 in [5, 25] mm.

    Binned by the distance of |beta| to the nearest slip-angle switch and, in the reference
    reading, by the distance to its pointed/flat switch (a jump of the exact model too).
    """
    rng = np.random.default_rng(0)
    h0 = rng.uniform(0.005, 0.025, n)
    s = rng.uniform(-1.0, 0.95, n)
    beta = rng.uniform(-90.0, 90.0, n) * DEG
    grid = np.linspace(-0.2, 0.2, 801)
    dist = np.min(np.abs(np.abs(beta) - slip_angle_switches(WHEEL, h0, model)), axis=0) / DEG
    margin = (pointed_flat_margin(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=beta) if model == "reference"
              else np.full(n, np.inf))
    ex = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=beta, y_grid=grid, trench_model=model)
    inside = (grid >= ex["y_vertices"][:, :1]) & (grid <= ex["y_vertices"][:, -1:])
    rows = ["| sharpness | distance to a switch | points | mean [mm] | 95th pct [mm] | max [mm] | "
            "max depth error [mm] |", "|---|---|---|---|---|---|---|"]
    bins = [(">= 3 deg", (dist >= 3) & (margin >= 1e-3)), ("1-3 deg", (dist >= 1) & (dist < 3) & (margin >= 1e-3)),
            ("< 1 deg", (dist < 1) & (margin >= 1e-3))]
    if model == "reference":
        bins.append(("< 1 mm from pointed/flat", margin < 1e-3))
    for k in (1.0, 2.0, 4.0):
        sm = evaluate_trench(SOIL, WHEEL, sinkage=h0, slip_ratio=s, slip_angle=beta, y_grid=grid,
                             ops=Ops.smooth(k), trench_model=model)
        dev = (np.abs(sm["z"] - ex["z"]) * inside).sum(axis=1) / inside.sum(axis=1) * 1e3
        ddepth = np.abs(sm["depth"] - ex["depth"]) * 1e3
        for label, sel in bins:
            rows.append(f"| {k:g} | {label} | {sel.sum()} | {dev[sel].mean():.3f} | "
                        f"{np.percentile(dev[sel], 95):.3f} | {dev[sel].max():.3f} | {ddepth[sel].max():.3f} |")
    return rows


# -- the two readings on the authors' grid -------------------------------------------------------


def grid_differences() -> list[str]:
    """Where the paper reading differs from the authors' implementation (= the reference reading) on
    the 75-case grid: per slip angle, profile agreement, shape class and the largest differences."""
    cases = json.loads(GRID_DATA.read_text())["cases"]
    y = np.linspace(-0.13, 0.13, 2601)
    kw = dict(sinkage=[c["sinkage"] for c in cases], slip_ratio=[c["slip_ratio"] for c in cases],
              slip_angle=[c["slip_angle_deg"] * DEG for c in cases], y_grid=y)
    ref, pap = (evaluate_trench(SOIL, WHEEL, trench_model=m, **kw) for m in ("reference", "paper"))
    beta = np.array([c["slip_angle_deg"] for c in cases])
    shape = {m: np.array([classify_shape(w, q) for w, q in zip(r["bottom_width"], r["step_width"])])
             for m, r in (("reference", ref), ("paper", pap))}
    data_shape = np.array([c["shape"] for c in cases])
    inside = (y >= np.minimum(ref["y_vertices"][:, :1], pap["y_vertices"][:, :1])) & (
        y <= np.maximum(ref["y_vertices"][:, -1:], pap["y_vertices"][:, -1:]))
    mean_dz = (np.abs(ref["z"] - pap["z"]) * inside).sum(axis=1) / inside.sum(axis=1) * 1e3
    max_dz = np.abs(ref["z"] - pap["z"]).max(axis=1) * 1e3
    dd = np.abs(ref["depth"] - pap["depth"]) * 1e3
    dpile = np.maximum(np.abs(ref["pile_left"] - pap["pile_left"]), np.abs(ref["pile_right"] - pap["pile_right"])) * 1e3
    rows = ["| beta [deg] | cases | profiles agree (mean dz <= 0.05 mm) | same shape class | mean dz median / max [mm] "
            "| max dz max [mm] | depth diff max [mm] | pile diff max [mm] |", "|---|---|---|---|---|---|---|---|"]
    for b in (*sorted(set(beta)), None):
        sel = beta == b if b is not None else np.ones(len(beta), bool)
        rows.append(f"| {'all' if b is None else f'{b:g}'} | {sel.sum()} | {np.sum(mean_dz[sel] <= 0.05)} | "
                    f"{np.sum(shape['paper'][sel] == shape['reference'][sel])} | {np.median(mean_dz[sel]):.2f} / "
                    f"{mean_dz[sel].max():.2f} | {max_dz[sel].max():.2f} | {dd[sel].max():.2f} | {dpile[sel].max():.2f} |")
    agree = int(np.sum(shape["reference"] == data_shape))
    return rows + ["", f"The reference reading's shape class equals the data's in {agree} of {len(cases)} cases."]


def write_doc(doc: Path, text: str) -> None:
    old = doc.read_text() if doc.exists() else f"# Trench model\n\n{BEGIN}\n{END}\n"
    if BEGIN not in old:
        old = old.rstrip() + f"\n\n{BEGIN}\n{END}\n"
    head, rest = old.split(BEGIN, 1)
    tail = rest.split(END, 1)[1] if END in rest else ""
    atomic_write_text(doc, head + BEGIN + "\n" + text + "\n" + END + tail)


def verdicts(st: dict) -> dict[str, str]:
    """The paper's three insights (Sec. IV) judged on one reading's Fig. 9 numbers."""
    c25 = st["centres"].get(0.025)
    return {
        "Deepest trenches near beta = 50-60 deg for almost all slip ratios": (
            f"**{'holds' if st['in_5060'] >= 0.8 else 'does not hold'}**: {st['in_5060']:.0%} of slip ratios have "
            f"their deepest trench in [50, 60] deg ({st['in_4070']:.0%} in [40, 70]; median "
            f"{np.median(st['best_beta']):.0f} deg); deepest {st['deepest'] * 1e3:.2f} mm at {st['deepest_beta']:.0f} deg"
            + (f"; at 25 mm fixed sinkage the full-depth band is centred at {c25:.0f} deg" if c25 is not None else "")),
        "Deepest sinkage near beta = 0": (
            f"**{'holds' if st['sink_beta'] <= 10 else 'does not hold'}**: largest sinkage {st['sink_max'] * 1e3:.2f} mm "
            f"at beta = {st['sink_beta']:.0f} deg, the largest for {st['sink_share']:.0%} of slip ratios "
            "(the wheel model's, the same in both readings)"),
        "A deep trench does not need a large tractive effort (correlation of depth with effort)": (
            f"**{'holds' if st['effort_deep_min'] < 0.5 * st['effort_range'][1] else 'does not hold'}**: trenches "
            f"within 5% of the deepest need from {st['effort_deep_min']:.2f} N (effort spans "
            f"{st['effort_range'][0]:.2f} .. {st['effort_range'][1]:.2f} N); correlation {st['corr']:+.2f}"),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"), help="docs folder (figures go to OUT/figures)")
    ap.add_argument("--quick", action="store_true", help="coarser grids (for a smoke run)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    figs = out / "figures"
    n = 13 if args.quick else 37

    sections = [("Shapes of Figs. 2, 4, 6", fig2(figs)), ("Fig. 6 (model, h0 = 15 mm)", fig6(figs)),
                ("Fig. 7 (effect of each parameter)", fig7(figs)), ("Fig. 8 (shape phase plot)", fig8(figs, n))]
    stats = {}
    for model in TRENCH_MODELS:
        lines9, stats[model] = fig9(figs, n, model)
        sections.append((f"Fig. 9 ({LOAD:g} N load, wheel model closed-form, {model} reading)", lines9))
    judged = {m: verdicts(st) for m, st in stats.items()}
    insight = ["| insight (Sec. IV) | reference reading (default) | paper reading |", "|---|---|---|"]
    insight += [f"| *{k}* | {judged['reference'][k]} | {judged['paper'][k]} |" for k in judged["reference"]]
    tables = [(m, deviation_table(600 if args.quick else 4000, m)) for m in TRENCH_MODELS]

    text = ["## Paper figures reproduced (generated by `scripts/reproduce_paper.py`, reference reading)", "",
            "![shapes](figures/trench_shapes.png)", "![Fig. 6](figures/trench_fig6.png)",
            "![Fig. 7](figures/trench_fig7.png)", "![Fig. 8](figures/trench_fig8.png)",
            "![Fig. 9a](figures/trench_fig9a.png)", "![Fig. 9b](figures/trench_fig9b.png)", "",
            f"### The paper's insights under both readings ({LOAD:g} N load, Table I soil and wheel)", "",
            *insight, "",
            "### Where the readings differ: the paper reading against the authors' implementation (75-case grid)", "",
            *grid_differences(), ""]
    for title, lines in sections:
        text += [f"### {title}", "", *[f"- {ln}" for ln in lines], ""]
    for model, table in tables:
        text += [f"### Smooth vs exact, {model} reading: mean |dz| over the disturbed width (Table I wheel, "
                 "h0 in [5, 25] mm, s in [-1, 0.95], beta in [-90, 90] deg, random sample)", "", *table, ""]
    body = "\n".join(text).rstrip()
    print(body)
    write_doc(out / "trench.md", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
