"""``trenchplan drill``: torque and thrust of a conical screw drilling down, at an apex depth.

The single conical screw unit of Nagaoka (2011), 5.5 (default the SSD
prototype, ``--screw ssd``), turning at ``--rpm`` while it advances at
``--speed`` [m/s], in a cavity-expansion soil (``--soil``: ``quartz-sand``,
the nominal soil of 5.5.3, or any wheel-soil preset, taking its friction
angle, cohesion and density with the nominal elastic constants). ``--json``
prints one JSON object in SI units with the keys of
:data:`dynamics.screw.drill.DRILL_OUTPUTS`. One call of
:func:`dynamics.screw.drill.evaluate_drill`.
"""

from __future__ import annotations

import argparse
import json

from dynamics.errors import check_range
from planner.commands.common import add_smooth_arguments, ops_from_args

#: (label, unit, scale from SI) for the table.
_TABLE = {
    "depth": ("apex depth h", "m", 1.0),
    "torque": ("torque M_T", "N m", 1.0),
    "thrust": ("thrust (down > 0)", "N", 1.0),
    "power": ("power", "W", 1.0),
    "top_wall_stress": ("cone pressure sigma_1", "kPa", 1e-3),
    "top_plastic_ratio": ("(R_e / R_p)^2", "-", 1.0),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--depth", type=float, required=True, metavar="M", help="apex depth h [m] in (0, 10]")
    p.add_argument("--rpm", type=float, default=60.0, metavar="RPM",
                   help="rotation speed [rev/min] in (0, 6000] (default 60)")
    p.add_argument("--speed", type=float, default=0.005, metavar="M/S",
                   help="penetration speed v_z [m/s] in (0, 1] (default 0.005)")
    p.add_argument("--soil", default="quartz-sand",
                   help="quartz-sand (5.5.3) or a wheel-soil preset (default quartz-sand)")
    p.add_argument("--screw", default="ssd", help="drill screw preset (default ssd)")
    add_smooth_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def run(args: argparse.Namespace) -> int:
    from dynamics.screw.drill import evaluate_drill
    from dynamics.screw.presets import cavity_soil, drill_screw

    ops = ops_from_args(args, "drill")
    check_range("--rpm", args.rpm, 0, 6000, lo_open=True, unit="rev/min")
    check_range("--speed", args.speed, 0, 1, lo_open=True, unit="m/s")
    screw, soil = drill_screw(args.screw), cavity_soil(args.soil)
    out = evaluate_drill(soil, screw, depth=args.depth, rotation_speed=args.rpm / 60.0,
                         penetration_speed=args.speed, ops=ops)
    values = {k: float(v) for k, v in out.items()}
    if args.json:
        print(json.dumps(values))
        return 0
    variant = f"smooth, sharpness {ops.sharpness:g}" if ops.is_smooth else "exact"
    print(f"screw {args.screw}, soil {args.soil} ({variant}); {args.rpm:g} rpm, {args.speed * 1e3:g} mm/s "
          f"({args.speed / (args.rpm / 60.0) * 1e3:.3g} mm per revolution)")
    for key, (label, unit, scale) in _TABLE.items():
        print(f"  {label:<22} {values[key] * scale:>10.4g} {unit}")
    return 0
