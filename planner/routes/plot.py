"""Top view of routes: the height map (relative to the initial surface), obstacles, no-go areas, footprints.

:func:`draw_top_view` draws on a matplotlib Axes (the task planners can reuse it for
their multi-route figures); :func:`plot_top_view` makes a whole figure.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # no display needed; figures are written to files

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from dynamics.params import Rover  # noqa: E402

from .keepout import KeepOut  # noqa: E402
from .result import RoutePlan  # noqa: E402
from .site import Footprint, Site  # noqa: E402


def draw_top_view(ax, site: Site, keepout: KeepOut, rover: Rover, plans: dict[str, RoutePlan], *,
                  footprint_every: float = 0.25) -> None:
    """Height change z - z0 [mm] as an image, obstacles, the cable and its corridor (dashed), each route
    with rover footprints and heading arrows.

    ``plans``: label -> RoutePlan (infeasible ones are skipped); a footprint outline
    is drawn every ``footprint_every`` metres of route and at both ends.
    """
    hm = keepout.height_map
    (x0, x1), (y0, y1) = hm.bounds
    dz = 1e3 * (hm.z - keepout.initial_z)
    lim = max(float(np.abs(dz).max()), 1.0)
    im = ax.imshow(dz.T, origin="lower", extent=(x0, x1, y0, y1), cmap="BrBG_r", vmin=-lim, vmax=lim,
                   interpolation="nearest")
    plt.colorbar(im, ax=ax, shrink=0.8, label="z - z0 [mm]")
    ax.add_patch(plt.Rectangle((site.x_range[0], site.y_range[0]), site.x_range[1] - site.x_range[0],
                               site.y_range[1] - site.y_range[0], fill=False, lw=1.5, ec="k"))
    for x, y, r in site.circles:
        ax.add_patch(Circle((x, y), r, fc="0.35", ec="k"))
    for poly in site.polygons:
        ax.add_patch(Polygon(poly, closed=True, fc="0.35", ec="k"))
    if keepout.cable_route is not None:
        c = keepout.cable_route
        ax.plot(c[:, 0], c[:, 1], color="tab:red", lw=1.2, label="cable")
        for (ax_, ay), (bx, by) in zip(c[:-1], c[1:]):
            ang = math.atan2(by - ay, bx - ax_)
            nx, ny = -math.sin(ang) * keepout.cable_half_width, math.cos(ang) * keepout.cable_half_width
            ax.add_patch(Polygon([(ax_ + nx, ay + ny), (bx + nx, by + ny), (bx - nx, by - ny), (ax_ - nx, ay - ny)],
                                 closed=True, fill=False, ec="tab:red", ls="--", lw=0.8))
    fp = Footprint.of(rover)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, plan) in enumerate(plans.items()):
        if not plan.ok:
            continue
        col = colours[k % len(colours)]
        p = plan.path
        ax.plot(p[:, 0], p[:, 1], color=col, lw=1.5, label=f"{label}: {plan.length:.2f} m, {plan.duration:.0f} s")
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p[:, :2], axis=0).T))])
        marks = sorted(set(np.searchsorted(arc, np.arange(0.0, arc[-1], footprint_every))) | {len(p) - 1})
        for i in marks:
            corners = fp.corners(*p[i])
            ax.add_patch(Polygon(corners, closed=True, fill=False, ec=col, lw=0.6, alpha=0.7))
            x, y, yaw = p[i]
            ax.annotate("", (x + 0.08 * math.cos(yaw), y + 0.08 * math.sin(yaw)), (x, y),
                        arrowprops=dict(arrowstyle="->", color=col, lw=0.8))
        ax.plot(*p[0, :2], "o", color=col, ms=4)
        ax.plot(*p[-1, :2], "s", color=col, ms=4)
    ax.set_aspect("equal")
    ax.set_xlim(*site.x_range)
    ax.set_ylim(*site.y_range)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_top_view(site: Site, keepout: KeepOut, rover: Rover, plans: dict[str, RoutePlan], title: str = ""):
    """A figure with :func:`draw_top_view`; returns it (save with planner.io.atomic_savefig)."""
    (xl, xh), (yl, yh) = site.x_range, site.y_range
    fig, ax = plt.subplots(figsize=(1.5 + 4.5 * (xh - xl) / (yh - yl), 4.5))
    draw_top_view(ax, site, keepout, rover, plans)
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7)
    return fig


__all__ = ["draw_top_view", "plot_top_view"]
