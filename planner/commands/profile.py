"""``trenchplan profile``: the trench cross-section left by one wheel at (sinkage or load, s, beta).

``--json`` prints the profile in SI (keys of :data:`dynamics.trench.PROFILE_JSON_KEYS`);
otherwise the features are printed, and ``--out FILE.png`` draws the
cross-section (seen from behind the wheel) with the wheel's outline.
"""

from __future__ import annotations

import argparse
import json

from planner.commands.common import add_trench_model_argument, add_wheel_state_arguments, ops_from_args
from planner.io import check_output_file

#: File types ``--out`` may have (matplotlib writes them; the suffix picks the format).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_wheel_state_arguments(p, slip_angle_required=True)
    p.add_argument("--json", action="store_true", help="print the profile as JSON (SI)")
    p.add_argument("--out", metavar="FILE.png", help="draw the cross-section to this PNG (or .pdf, .svg)")
    add_trench_model_argument(p, "reference")


def run(args: argparse.Namespace) -> int:
    from dynamics.params import DEG
    from dynamics.presets import wheel
    from dynamics.trench import DEFAULT_TRENCH_MODEL, sinkage_for_load, trench_profile
    from planner.spec.soil import soil_from_argument

    if args.out is not None:  # before any work
        check_output_file(args.out, "--out", FIGURE_SUFFIXES)
    s, w = soil_from_argument(args.soil), wheel(args.wheel)
    ops = ops_from_args(args, "profile")
    beta = args.slip_angle_deg * DEG
    h0 = args.sinkage
    if h0 is None:
        h0 = sinkage_for_load(s, w, args.load, args.slip, beta, ops=ops)
    prof = trench_profile(s, w, h0, args.slip, beta, ops=ops,
                          trench_model=args.trench_model or DEFAULT_TRENCH_MODEL)
    if args.out is not None:
        from planner.section_plot import save_cross_section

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
