"""``trenchplan screw``: a Screw Drive Rover's drawbar pull, lateral force and torque at a slip and slope angle.

The dual-unit rover of Nagaoka (2011) (``--single``: one right-handed unit),
conventional (section 3.4) or synthetic (section 3.5) model, at the static
sinkage ``--sinkage`` h0 [m]; the unit runs at h = h0 + c4 s, c4 the soil's
``slip_sinkage`` (eq. 3.29). ``--json`` prints one JSON object in SI units
with the keys of :data:`dynamics.screw.rover.SCREW_OUTPUTS`; otherwise a
table with units. One call of :func:`dynamics.screw.rover.evaluate_screw`.
"""

from __future__ import annotations

import argparse
import json
import math

from dynamics.errors import check_range
from planner.commands.common import add_smooth_arguments, ops_from_args

#: (label, unit, scale from SI) for the table.
_TABLE = {
    "sinkage": ("running sinkage h", "mm", 1e3),
    "entry_angle": ("entry angle theta_sf", "deg", 180 / math.pi),
    "exit_angle": ("rear angle theta'_sr", "deg", 180 / math.pi),
    "Fx": ("drawbar pull Fx", "N", 1.0),
    "Fy": ("lateral force Fy", "N", 1.0),
    "Fz": ("vertical load Fz", "N", 1.0),
    "torque": ("driving torque T", "N m", 1.0),
    "bulldozing": ("front bulldozing", "N", 1.0),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    from dynamics.screw.rover import MODELS

    p.add_argument("--eta-deg", type=float, metavar="DEG",
                   help="screw slope angle eta [deg] in [1, 89] (default: the unit's, 16 for nagaoka-eta16)")
    p.add_argument("--slip", type=float, required=True, metavar="S", help="slip s in [0, 1] (eq. 3.7)")
    p.add_argument("--sinkage", type=float, default=0.01, metavar="M",
                   help="static sinkage h0 [m] at the flight edge (default 0.01, Table 3.4)")
    p.add_argument("--slip-angle-deg", type=float, default=0.0, metavar="DEG",
                   help="slip angle alpha [deg] in [-45, 45], > 0 travel turned left of the axis (default 0)")
    p.add_argument("--model", choices=MODELS, default="conventional",
                   help="conventional (section 3.4) or synthetic (section 3.5) model (default conventional)")
    p.add_argument("--soil", default="lunar", help="soil preset or soil YAML file (default lunar, Table 3.4)")
    p.add_argument("--unit", default="nagaoka-eta16", help="screw unit preset (default nagaoka-eta16)")
    p.add_argument("--c3", type=float, metavar="C3", help="rear contact angle ratio c3 in [0, 1] (default the unit's, 0.2)")
    p.add_argument("--single", action="store_true", help="one right-handed unit instead of the dual-unit rover")
    add_smooth_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def run(args: argparse.Namespace) -> int:
    from dynamics.params import DEG
    from dynamics.screw.presets import screw_unit
    from dynamics.screw.rover import evaluate_screw
    from planner.spec.soil import soil_from_argument

    ops = ops_from_args(args, "screw")
    unit = screw_unit(args.unit)
    if args.eta_deg is not None:
        check_range("--eta-deg", args.eta_deg, 1, 89, unit="deg")
        unit = unit.replace(slope_angle=args.eta_deg * DEG)
    if args.c3 is not None:
        check_range("--c3", args.c3, 0, 1)
        unit = unit.replace(rear_angle_ratio=args.c3)
    soil = soil_from_argument(args.soil)
    out = evaluate_screw(soil, unit, sinkage=args.sinkage, slip=args.slip, slip_angle=args.slip_angle_deg * DEG,
                         model=args.model, ops=ops, single=args.single)
    values = {k: float(v) for k, v in out.items()}
    if args.json:
        print(json.dumps(values))
        return 0
    variant = f"smooth, sharpness {ops.sharpness:g}" if ops.is_smooth else "exact"
    what = "one right-handed unit" if args.single else "dual-unit rover"
    print(f"{what}, unit {args.unit} (eta {unit.slope_angle / DEG:g} deg, c3 {unit.rear_angle_ratio:g}), "
          f"soil {args.soil}, {args.model} model ({variant}); static sinkage {args.sinkage * 1e3:g} mm, "
          f"slip {args.slip:g}, slip angle {args.slip_angle_deg:g} deg")
    for key, (label, unit_text, scale) in _TABLE.items():
        print(f"  {label:<22} {values[key] * scale:>10.4g} {unit_text}")
    return 0
