"""``trenchplan profile``: the trench cross-section left by one wheel at (sinkage or load, s, beta).

``--json`` prints the profile in SI (keys of :data:`dynamics.trench.PROFILE_JSON_KEYS`);
otherwise the features are printed, and ``--out FILE.png`` draws the
cross-section (seen from behind the wheel) with the wheel's outline.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--soil", default="icra2019", help="soil preset (default icra2019)")
    p.add_argument("--wheel", default="k10-mini", help="wheel preset (default k10-mini)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--sinkage", type=float, metavar="M", help="wheel sinkage h0 [m]")
    g.add_argument("--load", type=float, metavar="N", help="vertical load [N]: sinkage from the wheel model")
    p.add_argument("--slip", type=float, required=True, metavar="S", help="slip ratio s in [-1, 1)")
    p.add_argument("--slip-angle-deg", type=float, required=True, metavar="DEG",
                   help="slip angle beta [deg] in [-90, 90], > 0 wheel turned right of travel")
    p.add_argument("--smooth", action="store_true", help="smooth (C2) variant instead of the exact one")
    p.add_argument("--sharpness", type=float, default=1.0, help="sharpness of the smooth variant (default 1)")
    p.add_argument("--json", action="store_true", help="print the profile as JSON (SI)")
    p.add_argument("--out", metavar="FILE.png", help="draw the cross-section to this PNG")


def run(args: argparse.Namespace) -> int:
    from dynamics.branching import EXACT, Ops
    from dynamics.errors import check_range
    from dynamics.params import DEG
    from dynamics.presets import soil, wheel
    from dynamics.trench import sinkage_for_load, trench_profile

    s, w = soil(args.soil), wheel(args.wheel)
    check_range("sharpness", args.sharpness, 0, None, lo_open=True)
    ops = Ops.smooth(args.sharpness) if args.smooth else EXACT
    beta = args.slip_angle_deg * DEG
    h0 = args.sinkage
    if h0 is None:
        h0 = sinkage_for_load(s, w, args.load, args.slip, beta, ops=ops)
    prof = trench_profile(s, w, h0, args.slip, beta, ops=ops)
    if args.out:
        save_cross_section(args.out, prof, w, h0, beta)
    if args.json:
        print(json.dumps(prof.to_dict()))
    else:
        print(format_features(prof, h0))
        if args.out:
            print(f"wrote {args.out}")
    return 0


def format_features(prof, sinkage: float) -> str:
    """Features one per line, in millimetres and square millimetres."""
    mm, mm2 = 1e3, 1e6
    rows = [
        ("sinkage", sinkage * mm, "mm"), ("shape", prof.shape, ""), ("depth", prof.depth * mm, "mm"),
        ("bottom_width", prof.bottom_width * mm, "mm"), ("step_width", prof.step_width * mm, "mm"),
        ("step_height", prof.step_height * mm, "mm"), ("pile_left", prof.pile_left * mm, "mm"),
        ("pile_right", prof.pile_right * mm, "mm"), ("width", prof.width * mm, "mm"),
        ("total_area", prof.total_area * mm2, "mm^2"), ("rotated_area", prof.rotated_area * mm2, "mm^2"),
        ("net_area", prof.net_area * mm2, "mm^2"),
    ]
    return "\n".join(f"{k:13s} {v:10.3f} {u}" if not isinstance(v, str) else f"{k:13s} {v:>10s}"
                     for k, v, u in rows)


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
