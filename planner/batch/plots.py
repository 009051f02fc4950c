"""Summary PNGs of a batch, drawn from its records alone (:mod:`planner.batch`).

* ``summary_depth.png`` -- the achieved (exact-model) mean depth against the
  target's, one point per problem with y = x for reference; for a sweep, a
  second panel with the depth error across the grid: against the first grid
  path, one line per combination of the other paths.
* ``summary_times.png`` -- a histogram of the problems' wall times.

Depths in mm, times in s.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from planner.io import atomic_savefig  # noqa: E402
from planner.plots import _STATUS_COLOUR  # noqa: E402

SUMMARY_FIGURES = ("summary_depth.png", "summary_times.png")


def _num(v) -> float:
    return float(v) if isinstance(v, (int, float)) and v is not None and math.isfinite(v) else math.nan


def plot_depths(records: list[dict]):
    """Achieved against target depth; for sweeps the depth error across the grid (see module doc)."""
    grid: list[str] = []
    for r in records:
        grid += [k for k in r.get("values", {}) if k not in grid]
    fig, axes = plt.subplots(1, 2 if grid else 1, figsize=(11 if grid else 5.5, 4.5), squeeze=False)
    ax = axes[0, 0]
    t = np.array([_num(r.get("target_depth_mm")) for r in records])
    a = np.array([_num(r.get("achieved_depth_mm")) for r in records])
    for status in dict.fromkeys(r["status"] for r in records):
        sel = np.array([r["status"] == status for r in records]) & np.isfinite(t) & np.isfinite(a)
        if sel.any():
            ax.scatter(t[sel], a[sel], s=22, color=_STATUS_COLOUR.get(status, "tab:gray"), label=status, zorder=3)
    ok = np.isfinite(t) & np.isfinite(a)
    if ok.any():
        lo, hi = float(min(t[ok].min(), a[ok].min())), float(max(t[ok].max(), a[ok].max()))
        pad = 0.05 * (hi - lo) + 0.1
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=0.8, label="achieved = target")
        ax.legend(fontsize=8)
    ax.set(xlabel="target depth, mean over stations [mm]", ylabel="achieved depth (exact model) [mm]",
           title="achieved vs target depth")
    ax.grid(alpha=0.3)
    if grid:
        ax = axes[0, 1]
        first, rest = grid[0], grid[1:]
        lines: dict[tuple, list[tuple[float, float]]] = {}
        for r in records:
            v = r.get("values", {})
            if first not in v:
                continue
            lines.setdefault(tuple(v.get(k) for k in rest), []).append((v[first], _num(r.get("depth_error_mm"))))
        for combo, pts in lines.items():
            x = [p[0] for p in pts]
            label = ", ".join(f"{k} = {c}" for k, c in zip(rest, combo)) or None
            numeric = all(isinstance(xx, (int, float)) for xx in x)
            xs = x if numeric else list(range(len(x)))
            ax.plot(xs, [p[1] for p in pts], "o-", ms=4, label=label)
            if not numeric:
                ax.set_xticks(xs, [str(xx) for xx in x])
        if len(lines) > 1:
            ax.legend(fontsize=7)
        ax.set(xlabel=first, ylabel="depth error, worst station [mm]", title="depth error across the sweep grid")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_times(records: list[dict]):
    """Histogram of the wall time per problem [s]."""
    w = np.array([_num(r.get("wall_time_s")) for r in records])
    w = w[np.isfinite(w)]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    if w.size:
        ax.hist(w, bins=min(30, max(5, int(np.sqrt(w.size)) + 1)), color="tab:blue", edgecolor="white")
        ax.axvline(float(np.median(w)), color="k", ls="--", lw=0.8, label=f"median {np.median(w):.2f} s")
        ax.legend(fontsize=8)
    ax.set(xlabel="wall time per problem [s]", ylabel="problems", title=f"solve times ({w.size} problems)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def write_summary_plots(records: list[dict], out_dir: str | Path) -> dict[str, Path]:
    """Write :data:`SUMMARY_FIGURES` into ``out_dir``; their paths by name."""
    out = Path(out_dir)
    paths = {}
    for name, draw in zip(SUMMARY_FIGURES, (plot_depths, plot_times)):
        fig = draw(records)
        try:
            paths[name] = atomic_savefig(fig, out / name)
        finally:
            plt.close(fig)
    return paths


__all__ = ["SUMMARY_FIGURES", "plot_depths", "plot_times", "write_summary_plots"]
