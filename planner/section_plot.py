"""Drawing one trench cross-section with the wheel's outline (``trenchplan profile --out``, paper figures)."""

from __future__ import annotations

import math

import numpy as np


def wheel_outline(wheel, sinkage: float, slip_angle: float, n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Outline (y, z) [m] of the wheel seen along the direction of travel.

    The rim circle (radius r, centre r - h0 above the surface... below it by
    h0 - r) squeezed by sin(beta) horizontally, swept across the axle's
    projection b cos(beta): the silhouette whose part below z = 0 is A_tot (eq. 1).
    """
    r, b, a = wheel.radius, wheel.width, abs(slip_angle)
    t = np.linspace(-math.pi / 2, math.pi / 2, n)
    half = b * math.cos(a) / 2
    yr, zr = half + r * math.sin(a) * np.cos(t), (r - sinkage) + r * np.sin(t)
    y = np.concatenate([yr, -yr[::-1]])
    z = np.concatenate([zr, zr[::-1]])
    return np.append(y, y[0]), np.append(z, z[0])


def draw_cross_section(ax, prof, wheel, sinkage: float, slip_angle: float, *, label: str | None = None,
                       color: str = "tab:brown", outline: bool = True) -> None:
    """Draw the trench polyline in mm on ``ax`` (and the wheel's outline, dashed)."""
    pad = 0.01
    y = np.concatenate([[prof.y[0] - pad], prof.y, [prof.y[-1] + pad]])
    z = np.concatenate([[0.0], prof.z, [0.0]])
    ax.plot(y * 1e3, z * 1e3, color=color, lw=1.8, label=label)
    if outline:
        wy, wz = wheel_outline(wheel, sinkage, slip_angle)
        ax.plot(wy * 1e3, wz * 1e3, "k--", lw=0.8, label="wheel outline")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("y [mm] (right of travel +)")
    ax.set_ylabel("z [mm]")
    ax.set_aspect("equal", adjustable="datalim")


def save_cross_section(path: str, prof, wheel, sinkage: float, slip_angle: float) -> None:
    """PNG of one cross-section with its features in the title (written atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from planner.io import atomic_savefig

    fig, ax = plt.subplots(figsize=(7, 3.6))
    draw_cross_section(ax, prof, wheel, sinkage, slip_angle, label="trench")
    ax.set_title(f"h0 = {sinkage * 1e3:.1f} mm, beta = {math.degrees(slip_angle):.1f} deg: {prof.shape}, "
                 f"depth {prof.depth * 1e3:.1f} mm", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    atomic_savefig(fig, path)
    plt.close(fig)
