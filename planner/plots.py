"""PNG figures of a solved schedule, drawn from a :class:`planner.result.Result` alone.

Everything comes from the result (so ``trenchplan plot result.json`` redraws
the figures of ``trenchplan solve`` exactly); the problem dict inside it, when
present, adds the bounds and the required traction margin.

Figures (file names in :data:`FIGURES`):

* ``schedule.png`` -- s_t, s_d, beta_t and the sinkages against distance x,
  with the time of travel on the top axis;
* ``sections.png`` -- target versus achieved (exact model) cross-sections at
  chosen stations;
* ``traction.png`` -- net traction margin, rocker moment and wheel torque per
  station;
* ``trench.png`` -- the whole trench z(x, y): a depth map seen from above and
  a 3-D surface;
* ``robust.png`` (a robust schedule only) -- the trench's depth on every soil
  scenario and its spread, their cross-sections, their least traction margins.

Lengths are drawn in mm (the K10 mini trenches are a few cm), angles in deg.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dynamics.errors import check_range  # noqa: E402
from planner.io import atomic_savefig, check_output_dir  # noqa: E402
from planner.result import Result  # noqa: E402

FIGURES = ("schedule.png", "sections.png", "traction.png", "trench.png")
#: The extra figure of a robust schedule (:func:`plot_robust`).
ROBUST_FIGURE = "robust.png"
MM = 1e3

_STATUS_COLOUR = {"success": "tab:green", "infeasible": "tab:red", "not-converged": "tab:orange",
                  "verification-failed": "tab:red", "target-not-reached": "tab:orange"}


def _title(result: Result, what: str) -> str:
    return drawable(f"{result.name}: {what}  [{result.status}, {result.trenching_wheel} wheel digs]")


@functools.lru_cache(maxsize=1)
def _charmap() -> frozenset[int]:
    from matplotlib import font_manager

    path = font_manager.findfont(font_manager.FontProperties())
    return frozenset(font_manager.get_font(path).get_charmap())


def drawable(text: str) -> str:
    """``text`` with each character the plot font lacks replaced by ``?``.

    A spec name is free text; matplotlib would draw an empty box for a missing
    glyph and print a two-line warning for each, per figure.
    """
    have = _charmap()
    return "".join(c if ord(c) in have or c in "\n\t" else "?" for c in text)


def _speed(result: Result) -> float | None:
    """Forward speed [m/s] from the problem, else from the station times (t = x / speed)."""
    if result.problem and result.problem.get("speed"):
        return float(result.problem["speed"])
    x, t = result.column("x"), result.column("t")
    k = int(np.argmax(np.abs(t))) if len(t) else 0
    return float(x[k] / t[k]) if len(t) and t[k] != 0 and x[k] != 0 else None


def _bounds(result: Result, key: str, scale: float = 1.0) -> tuple[float, float] | None:
    """(lo, hi) of a constraint Interval from the problem dict, scaled; None when absent or infinite."""
    c = (result.problem or {}).get("constraints") or {}
    iv = c.get(key)
    if not isinstance(iv, dict) or iv.get("lo") is None or iv.get("hi") is None:
        return None
    return iv["lo"] * scale, iv["hi"] * scale


def _limit_line(ax, result: Result, key: str, label: str, scale: float = 1.0) -> None:
    """A dotted horizontal line at the constraint ``key`` of the result's problem, if it has one."""
    value = _constraint(result, key)
    if value is not None:
        ax.axhline(value * scale, color="k", lw=0.8, ls=":", label=label)


def _finish_along_track(fig, axes) -> None:
    """x label and legend on the bottom axes of a stack sharing the along-track axis; grid; layout."""
    axes[-1].set_xlabel("distance along the trench x [m]")
    axes[-1].legend(loc="best", fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()


def _constraint(result: Result, key: str) -> float | None:
    v = ((result.problem or {}).get("constraints") or {}).get(key)
    return None if v is None or not math.isfinite(v) else float(v)


def _time_axis(ax, result: Result) -> None:
    v = _speed(result)
    if v:
        top = ax.secondary_xaxis("top", functions=(lambda x: x / v, lambda t: t * v))
        top.set_xlabel("time of travel t [s]")


def _hlines(ax, pair, colour):
    if pair:
        for b in pair:
            ax.axhline(b, color=colour, lw=0.8, ls=":")


def plot_schedule(result: Result):
    """Figure: the schedule (s_t, s_d; beta_t; sinkages and depth) against distance and time."""
    x = result.column("x")
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax = axes[0]
    ax.plot(x, result.column("s_t"), "o-", ms=3, label="trenching wheel $s_t$")
    ax.plot(x, result.column("s_d"), "s-", ms=3, label="driving wheels $s_d$")
    _hlines(ax, _bounds(result, "slip_ratio_t"), "tab:blue")
    _hlines(ax, _bounds(result, "slip_ratio_d"), "tab:orange")
    ax.set_ylabel("slip ratio [-]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(result, "schedule"), fontsize=10)
    _time_axis(ax, result)

    ax = axes[1]
    ax.plot(x, result.column("beta_t_deg"), "o-", ms=3, color="tab:green")
    _hlines(ax, _bounds(result, "slip_angle_t", 180 / math.pi), "tab:green")
    ax.set_ylabel(r"slip angle $\beta_t$ [deg]")

    ax = axes[2]
    ax.plot(x, result.column("sinkage") * MM, "o-", ms=3, label="sinkage, trenching wheel")
    ax.plot(x, result.column("sinkage_driving") * MM, "s-", ms=3, label="sinkage, deepest driving wheel")
    ax.plot(x, result.column("depth") * MM, "^-", ms=3, label="trench depth (achieved)")
    _limit_line(ax, result, "max_sinkage", "max sinkage", MM)
    ax.set_ylabel("[mm]")
    _finish_along_track(fig, axes)
    return fig


def choose_stations(n: int, count: int = 4) -> list[int]:
    """Indices of up to ``count`` evenly spread stations, always the first and the last."""
    if n <= count:
        return list(range(n))
    return sorted({int(round(i)) for i in np.linspace(0, n - 1, count)})


def plot_sections(result: Result, stations: Sequence[int] | None = None):
    """Figure: target (dashed) vs achieved (solid, exact model) cross-sections at ``stations`` (indices)."""
    n = len(result.stations)
    idx = choose_stations(n) if stations is None else [i for i in stations if -n <= i < n]
    y = np.asarray(result.profiles.y) * MM
    weight = None
    if result.problem and result.problem.get("target", {}).get("weight"):
        weight = np.asarray(result.problem["target"]["weight"], dtype=float)
    cols = min(len(idx), 2) or 1
    rows = max(1, math.ceil(len(idx) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 3.2 * rows), sharey=True, squeeze=False)
    zmin = min(np.min(result.profiles.target), np.min(result.profiles.achieved)) * MM
    zmax = max(np.max(result.profiles.target), np.max(result.profiles.achieved)) * MM
    for k, ax in enumerate(axes.flat):
        if k >= len(idx):
            ax.set_visible(False)
            continue
        i = idx[k]
        st = result.stations[i]
        zt = np.asarray(result.profiles.target[i]) * MM
        za = np.asarray(result.profiles.achieved[i]) * MM
        if weight is not None and len(weight) == len(y):
            ax.fill_between(y, zmin - 1, zmax + 1, where=weight > 0, color="0.92", step="mid",
                            label="weighted region")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.plot(y, zt, "k--", lw=1.4, label="target")
        ax.plot(y, za, "-", color="tab:brown", lw=1.8, label="achieved (exact model)")
        ax.set_ylim(zmin - 1, zmax + 1)
        ax.set_title(f"x = {st.x:.3g} m: s_t = {st.s_t:.2f}, beta_t = {round(st.beta_t_deg)} deg, "
                     f"{st.shape}, rms err {st.profile_error * MM:.2f} mm", fontsize=8)
        ax.set_xlabel("lateral position y [mm] (right of travel +)")
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("height z [mm]")
        if k == 0:
            ax.legend(loc="lower left", fontsize=7)
    fig.suptitle(_title(result, "target vs achieved cross-sections"), fontsize=10)
    fig.tight_layout()
    return fig


def plot_traction(result: Result):
    """Figure: traction margin (net traction minus required), rocker moment and largest wheel torque."""
    x = result.column("x")
    margin = result.column("traction_margin")
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    ax = axes[0]
    ok = np.nan_to_num(margin, nan=-np.inf) >= -result.verification.tolerance
    net = result.column("net_traction")
    enforce = ((result.problem or {}).get("constraints") or {}).get("enforce_traction", True)
    if np.all(np.isfinite(net)):  # net traction against the required margin
        if enforce:
            ax.plot(x, net - margin, "k--", lw=1, label="required margin")
        label = "net traction along travel [N]"
    else:
        net, label = margin, "traction margin [N]"
    ax.axhline(0, color="0.5", lw=0.6)
    ax.plot(x, net, "-", color="tab:blue", lw=1)
    if enforce:
        ax.scatter(x[ok], net[ok], s=14, color="tab:green", label="margin met", zorder=3)
        ax.scatter(x[~ok], net[~ok], s=14, color="tab:red", label="margin violated", zorder=3)
    else:
        ax.scatter(x, net, s=14, color="0.5", label="not enforced", zorder=3)
    ax.set_ylabel(label)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(result, "traction" + ("" if enforce else " (not enforced: a carriage drives the wheel)")),
                 fontsize=10)
    _time_axis(ax, result)

    ax = axes[1]
    ax.plot(x, result.column("rocker_moment"), "o-", ms=3, color="tab:purple")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_ylabel("rocker moment [N m]\n(nose-down +)")

    ax = axes[2]
    ax.plot(x, result.column("torque"), "o-", ms=3, color="tab:olive", label="largest |torque|")
    _limit_line(ax, result, "max_torque", "max torque")
    ax.set_ylabel("torque [N m]")
    _finish_along_track(fig, axes)
    if not result.success:  # say why on the figure itself, below the axes
        import textwrap

        lines = textwrap.wrap(result.message, 120)
        fig.subplots_adjust(bottom=0.08 + 0.02 * len(lines))
        fig.text(0.01, 0.005, "\n".join(lines), fontsize=7, va="bottom", ha="left", color="tab:red")
    return fig


def plot_trench(result: Result, stations: Sequence[int] | None = None):
    """Figure: the achieved trench z(x, y) along its length, as a depth map and a 3-D surface.

    The stations of the cross-section figure (``stations``, default :func:`choose_stations`) are
    marked on the map.
    """
    x = result.column("x")
    y = np.asarray(result.profiles.y)
    z = np.asarray(result.profiles.achieved, dtype=float) * MM
    zt = np.asarray(result.profiles.target, dtype=float) * MM
    fig = plt.figure(figsize=(12, 4.8))
    ax = fig.add_subplot(1, 2, 1)
    lim = max(np.nanmax(np.abs(z)), np.nanmax(np.abs(zt)), 1e-3)
    mesh = ax.pcolormesh(x, y * MM, z.T, cmap="BrBG", vmin=-lim, vmax=lim, shading="nearest")
    if len(x) > 1 and np.nanmax(zt) > np.nanmin(zt):
        ax.contour(x, y * MM, zt.T, levels=5, colors="k", linewidths=0.6, linestyles="--")
    n = len(x)
    for i in (choose_stations(n) if stations is None else [i for i in stations if -n <= i < n]):
        ax.axvline(x[i], color="0.3", lw=0.6, ls=":")
    fig.colorbar(mesh, ax=ax, label="height z [mm] (dashed: target contours)")
    ax.set_xlabel("distance along the trench x [m]")
    ax.set_ylabel("lateral position y [mm]")
    ax.set_title("achieved trench seen from above (dotted: stations of sections.png)", fontsize=9)

    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    X, Y = np.meshgrid(x, y * MM, indexing="ij")
    ax3.plot_surface(X, Y, z, cmap="BrBG", vmin=-lim, vmax=lim, rstride=1, cstride=1, linewidth=0.1,
                     edgecolor="0.4", antialiased=True)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.set_box_aspect((2.5, 1.2, 0.6))  # long trench, exaggerated depth
    ax3.view_init(elev=40, azim=-125)  # from behind and to the left of the start: into the trench
    ax3.set_title("achieved trench, 3-D", fontsize=9)
    fig.suptitle(_title(result, "the whole trench"), fontsize=10)
    fig.tight_layout()
    return fig


def plot_robust(result: Result):
    """Figure of a robust schedule: the trench's depth on every soil scenario along x (and their spread), the
    cross-sections at the middle station, and each scenario's least traction margin, robust against nominal."""
    rob = result.robust
    x = result.column("x")
    target = np.asarray(result.profiles.target, dtype=float)
    depth = np.array([sc.depth for sc in rob.scenarios], dtype=float) * MM          # scenarios x stations
    fig = plt.figure(figsize=(12, 7.5))
    grid = fig.add_gridspec(2, 2, height_ratios=(1.1, 1))
    ax = fig.add_subplot(grid[0, :])
    ax.fill_between(x, np.nanmin(depth, axis=0), np.nanmax(depth, axis=0), color="tab:brown", alpha=0.2,
                    label=f"spread over {len(rob.scenarios)} soils")
    for sc, d in zip(rob.scenarios, depth):
        ax.plot(x, d, "-", lw=0.8, color="tab:red" if sc.status != "success" else "tab:brown", alpha=0.7)
    ax.plot(x, result.column("depth") * MM, "-", color="k", lw=1.6, label="the spec's soil")
    ax.plot(x, np.maximum(-target.min(axis=1), 0) * MM, "k--", lw=1.2, label="target depth")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("trench depth [mm]")
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"objective: {rob.objective}; red: a soil the schedule fails on", fontsize=9)
    k = len(x) // 2
    ax2 = fig.add_subplot(grid[1, 0])
    y = np.asarray(result.profiles.y) * MM
    for sc in rob.scenarios:
        ax2.plot(y, np.asarray(sc.achieved[k], dtype=float) * MM, lw=0.9, label=sc.name)
    ax2.plot(y, target[k] * MM, "k--", lw=1.4, label="target")
    ax2.set_xlabel("lateral position y [mm]")
    ax2.set_ylabel("height z [mm]")
    ax2.set_title(f"cross-sections at x = {x[k]:.3g} m", fontsize=9)
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=6, ncol=2)
    ax3 = fig.add_subplot(grid[1, 1])
    pos = np.arange(len(rob.scenarios))
    ax3.bar(pos - 0.2, [sc.least_traction_margin for sc in rob.scenarios], 0.4, label="robust schedule",
            color="tab:green")
    ax3.bar(pos + 0.2, [sc.nominal_least_traction_margin for sc in rob.scenarios], 0.4,
            label="schedule for the spec's soil alone", color="0.6")
    ax3.axhline(0, color="k", lw=0.8)
    ax3.set_xticks(pos, [sc.name for sc in rob.scenarios], rotation=45, ha="right", fontsize=7)
    ax3.set_ylabel("least traction margin [N]")
    ax3.grid(alpha=0.3, axis="y")
    ax3.legend(fontsize=7)
    fig.suptitle(_title(result, "the trench on every soil scenario"), fontsize=10)
    fig.tight_layout()
    return fig


def write_plots(result: Result, out_dir: str | Path, stations: Sequence[int] | None = None) -> dict[str, Path]:
    """Draw every figure of :data:`FIGURES` into ``out_dir``; return the paths by file name.

    ``stations`` are indices in [-n, n - 1] of the result's n stations (negative: from the end), else
    :class:`dynamics.errors.ParameterError`; the output folder is checked
    (:func:`planner.io.check_output_dir`) before anything is drawn.
    """
    out = check_output_dir(out_dir)
    n = len(result.stations)
    for i in (stations or ()) if n else ():
        check_range("stations", i, -n, n - 1)
    makers = {"schedule.png": plot_schedule, "sections.png": lambda r: plot_sections(r, stations),
              "traction.png": plot_traction, "trench.png": lambda r: plot_trench(r, stations)}
    if result.robust is not None:
        makers[ROBUST_FIGURE] = plot_robust
    paths = {}
    for name in makers:
        if not result.stations:
            break
        fig = makers[name](result)
        try:
            paths[name] = atomic_savefig(fig, out / name)
        finally:
            plt.close(fig)
    return paths


__all__ = ["FIGURES", "ROBUST_FIGURE", "plot_robust", "plot_schedule", "plot_sections", "plot_traction", "plot_trench", "choose_stations",
           "write_plots"]
