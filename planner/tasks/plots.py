"""PNG figures of a multi-pass task, drawn from a :class:`planner.tasks.result.TaskResult`.

* ``task_top.png`` -- the final height map minus the initial one seen from above, with every
  working pass and transit, the obstacles, the cable route or the ramp footprint;
* ``task_sections.png`` -- cross-sections before (initial surface) and after, at three stations
  along the cable route or the ramp axis (the laid cable drawn in);
* ``task_cover.png`` -- cover over the cable against the required cover, and the trench floor
  depth against the required depth (cable burial), or the ramp's height along its axis against
  the target (ramp);
* ``task_strip.png`` -- one small top view after each working pass (no animation).

Heights in mm, positions in m.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402

from dynamics.terrain import HeightMap, evaluate_height  # noqa: E402
from planner.io import atomic_savefig  # noqa: E402
from planner.plots import drawable  # noqa: E402
from planner.tasks.result import TaskResult  # noqa: E402

TASK_FIGURES = ("task_top.png", "task_sections.png", "task_cover.png", "task_strip.png")
MM = 1e3
_KIND_COLOUR = {"dig": "tab:red", "backfill": "tab:blue", "pile": "tab:purple", "lay": "k", "transit": "0.45"}


def _title(result: TaskResult, what: str) -> str:
    return drawable(f"{result.name}: {what}  [{result.status}]")


def _site(ax, result: TaskResult) -> None:
    for x, y, r in result.site.get("circles", []):
        ax.add_patch(Circle((x, y), r, fc="0.3", ec="k", alpha=0.8, zorder=3))
    for poly in result.site.get("polygons", []):
        ax.add_patch(Polygon(poly, closed=True, fc="0.3", ec="k", alpha=0.8, zorder=3))
    (xl, xh), (yl, yh) = result.site["x_range"], result.site["y_range"]
    ax.plot([xl, xh, xh, xl, xl], [yl, yl, yh, yh, yl], "k-", lw=0.8)
    block = result.task_block
    if result.kind == "cable_burial" and block.get("route"):
        r = np.asarray(block["route"])
        ax.plot(r[:, 0], r[:, 1], "k-", lw=1.5, label="cable route", zorder=4)
    if result.kind == "ramp" and block.get("footprint"):
        ax.add_patch(Polygon(block["footprint"], closed=True, fill=False, ec="k", lw=1.5, zorder=4))


def _height_image(ax, result: TaskResult, z, vmax: float):
    extent = (result.x[0], result.x[-1], result.y[0], result.y[-1])
    return ax.imshow(MM * (z - result.z0).T, origin="lower", extent=extent, cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                     interpolation="nearest", aspect="equal")


def _vmax(result: TaskResult) -> float:
    return max(1.0, float(np.abs(MM * (result.z - result.z0)).max()))


def plot_top(result: TaskResult):
    fig, ax = plt.subplots(figsize=(10, 5.2))
    im = _height_image(ax, result, result.z, _vmax(result))
    _site(ax, result)
    seen = set()
    for p in result.passes:
        path = np.asarray(p.path)
        if len(path) < 2:
            continue
        label = p.kind if p.kind not in seen else None
        seen.add(p.kind)
        ax.plot(path[:, 0], path[:, 1], "--" if p.kind == "transit" else "-", color=_KIND_COLOUR.get(p.kind, "k"),
                lw=0.9 if p.kind == "transit" else 1.2, label=label, alpha=0.8, zorder=5)
    fig.colorbar(im, ax=ax, label="z - z0 [mm]", shrink=0.8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(_title(result, "top view (rover centre paths)"), fontsize=9)
    fig.tight_layout()
    return fig


def _reference_line(result: TaskResult) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 2) along the cable route or the ramp axis and their right normals."""
    b = result.task_block
    if result.kind == "cable_burial":
        line = np.asarray(b.get("route") or result.problem["cable"]["route"], float)
    else:
        line = np.asarray(b.get("axis") or result.problem["ramp"]["axis"], float)
        line = np.linspace(line[0], line[1], 21)
    d = np.gradient(line, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return line, np.column_stack([d[:, 1], -d[:, 0]])


def _map(result: TaskResult, z) -> HeightMap:
    return HeightMap(float(result.x[0]), float(result.y[0]), float(result.x[1] - result.x[0]), z)


def plot_sections(result: TaskResult):
    line, normal = _reference_line(result)
    idx = [int(round(f * (len(line) - 1))) for f in (0.25, 0.5, 0.75)]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    d = np.linspace(-0.2, 0.2, 201)
    before, after = _map(result, result.z0), _map(result, result.z)
    digs = [label for label, _ in result.snapshots if label.split(": ")[-1].startswith("dig")]
    last_dig = digs[-1] if digs and len(digs) < len(result.snapshots) else None
    (xl, xh), (yl, yh) = (result.x[0], result.x[-1]), (result.y[0], result.y[-1])
    for ax, i in zip(axes, idx):
        pts = line[i] + d[:, None] * normal[i]
        ok = (pts[:, 0] >= xl) & (pts[:, 0] <= xh) & (pts[:, 1] >= yl) & (pts[:, 1] <= yh)
        ax.plot(MM * d[ok], MM * evaluate_height(before, pts[ok, 0], pts[ok, 1]), "k--", lw=1, label="before")
        for label, z in result.snapshots:
            if label.split(": ")[-1].startswith("dig") and label == last_dig:
                mid = _map(result, z)
                ax.plot(MM * d[ok], MM * evaluate_height(mid, pts[ok, 0], pts[ok, 1]), "0.5", lw=1,
                        label="after the last dig pass")
        ax.plot(MM * d[ok], MM * evaluate_height(after, pts[ok, 0], pts[ok, 1]), "tab:red", lw=1.5, label="after")
        top = result.task_block.get("top_z")
        if result.kind == "cable_burial" and top:
            dia = result.problem["cable"]["diameter"]
            ax.add_patch(Circle((0.0, MM * (top[i] - dia / 2)), MM * dia / 2, fc="tab:orange", ec="k", zorder=4))
        ax.set_title(drawable(f"station {i} at ({line[i, 0]:.2f}, {line[i, 1]:.2f}) m"), fontsize=9)
        ax.set_xlabel("offset right of the line [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("z [mm]")
    axes[0].legend(fontsize=7)
    fig.suptitle(_title(result, "cross-sections before and after"), fontsize=9)
    fig.tight_layout()
    return fig


def plot_cover(result: TaskResult):
    b = result.task_block
    if result.kind == "cable_burial":
        fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
        route = np.asarray(b.get("route") or result.problem["cable"]["route"], float)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))])
        req = result.problem["cable"]
        if b.get("cover"):
            axes[0].plot(s, MM * np.asarray(b["cover"]), "tab:blue", label="cover over the cable")
        axes[0].axhline(MM * req["cover"], color="k", ls="--", label="required cover")
        axes[0].set_ylabel("cover [mm]")
        for p in result.passes:
            if p.kind == "dig" and "achieved_depth" in p.achieved:
                axes[1].plot(s, MM * np.asarray(p.achieved["achieved_depth"]), color="tab:red",
                             alpha=0.3 + 0.7 * (p is [q for q in result.passes if q.kind == "dig"][-1]))
        need = req["diameter"] + req["cover"] + req["depth_margin"]
        axes[1].axhline(MM * need, color="k", ls="--", label="required floor depth")
        axes[1].set_ylabel("floor depth after each dig pass [mm]")
        axes[1].set_xlabel("distance along the route [m]")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        axes[0].set_title(_title(result, "cover along the cable"), fontsize=9)
    else:
        fig, ax = plt.subplots(figsize=(9, 3.8))
        r = result.problem["ramp"]
        a0, a1 = np.asarray(r["axis"][0], float), np.asarray(r["axis"][1], float)
        u = (a1 - a0) / np.linalg.norm(a1 - a0)
        X, Y = np.meshgrid(result.x, result.y, indexing="ij")
        inside = MplPath(np.asarray(r["footprint"])).contains_points(
            np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
        s_nodes = ((X - a0[0]) * u[0] + (Y - a0[1]) * u[1])[inside]
        dz = (result.z - result.z0)[inside]
        ax.plot(s_nodes, MM * dz, ".", color="tab:purple", ms=3, alpha=0.5, label="footprint nodes")
        s = np.linspace(s_nodes.min(), s_nodes.max(), 200)
        tgt = np.full_like(s, r["target_height"]) if r["slope"] is None else \
            np.minimum(r["slope"] * (s - s_nodes.min()), r["target_height"])
        ax.plot(s, MM * tgt, "k-", label="target")
        ax.fill_between(s, MM * (tgt - r["tolerance"]), MM * (tgt + r["tolerance"]), color="k", alpha=0.1,
                        label="+- tolerance")
        ax.set_xlabel("distance along the ramp axis [m]")
        ax.set_ylabel("height above the initial surface [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title(_title(result, "ramp height against its target"), fontsize=9)
    fig.tight_layout()
    return fig


def plot_strip(result: TaskResult):
    snaps = result.snapshots
    n = max(1, len(snaps))
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.2 * rows + 0.5), squeeze=False)
    vmax = _vmax(result)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, (label, z) in zip(axes.ravel(), snaps):
        ax.set_axis_on()
        _height_image(ax, result, z, vmax)
        _site(ax, result)
        ax.set_title(drawable(label), fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle(_title(result, f"after each working pass (z - z0, +-{vmax:.0f} mm)"), fontsize=9)
    fig.tight_layout()
    return fig


def write_task_plots(result: TaskResult, out_dir: str | Path) -> dict[str, Path]:
    """Draw :data:`TASK_FIGURES` into ``out_dir`` (atomically); return their paths by name."""
    out = Path(out_dir)
    paths = {}
    for name, draw in zip(TASK_FIGURES, (plot_top, plot_sections, plot_cover, plot_strip)):
        fig = draw(result)
        try:
            paths[name] = atomic_savefig(fig, out / name, dpi=110)
        finally:
            plt.close(fig)
    return paths


__all__ = ["TASK_FIGURES", "plot_top", "plot_sections", "plot_cover", "plot_strip", "write_task_plots"]
