"""``trenchplan wheel``: evaluate one wheel (sinkage, contact angles, forces) at a slip ratio and slip angle.

Exactly one of ``--load`` [N] (sinkage found from the load) or ``--sinkage``
[m] (fixed, as on the seed paper's testbed; Fz is then the load it carries).
``--json`` prints one JSON object in SI units with the keys of
:data:`dynamics.wheel.WHEEL_OUTPUTS`; otherwise a table with units.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from planner.commands.common import add_wheel_state_arguments, ops_from_args

#: (label, unit, scale from SI) for the table.
_TABLE = {
    "sinkage": ("sinkage", "mm", 1e3),
    "entry_angle": ("entry angle theta_1", "deg", 180 / math.pi),
    "exit_angle": ("exit angle theta_2", "deg", 180 / math.pi),
    "Fx": ("drawbar pull Fx", "N", 1.0),
    "Fy": ("lateral force Fy", "N", 1.0),
    "Fz": ("vertical load Fz", "N", 1.0),
    "torque": ("driving torque T", "N m", 1.0),
    "bulldozing": ("frontal bulldozing", "N", 1.0),
}

#: Relative load mismatch above which the balance is reported as imprecise (a warning) [-].
_LOAD_TOLERANCE = 0.01
#: ... and above which the load is reported as not carried (exit 1) [-]: well above the ~2.4 % the
#: smooth variant's closed-form sinkage iteration misses by at the lowest sharpness (docs/wheel.md).
_NOT_CARRIED = 0.05


def add_arguments(p: argparse.ArgumentParser) -> None:
    from dynamics.wheel import MODELS

    add_wheel_state_arguments(p, slip_angle_required=False)
    p.add_argument("--model", choices=MODELS, default="closed-form", help="evaluation model (default closed-form)")
    p.add_argument("--slip-sinkage", action="store_true", help="slip-sinkage h = h0 + c4 s (dissertation eq. 3.29)")
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def run(args: argparse.Namespace) -> int:
    from dynamics.params import DEG
    from dynamics.presets import wheel
    from planner.spec.soil import soil_from_argument
    from dynamics.wheel import evaluate_wheel

    ops = ops_from_args(args, "wheel")
    out = evaluate_wheel(
        soil_from_argument(args.soil), wheel(args.wheel), slip_ratio=args.slip, slip_angle=args.slip_angle_deg * DEG,
        sinkage=args.sinkage, load=args.load, ops=ops, model=args.model, slip_sinkage=args.slip_sinkage,
    )
    values = {k: float(v) for k, v in out.items()}
    # A state whose Fz is not the load asked for is printed (it shows how far the wheel got) but is not a
    # success: exit 1, as a solve that ends without success.
    status = 0
    miss = abs(values["Fz"] - args.load) / args.load if args.load is not None and not args.slip_sinkage else 0.0
    if miss > _LOAD_TOLERANCE:
        what = "not carried" if miss > _NOT_CARRIED else "warning"
        print(f"{what}: the sinkage iteration did not balance load = {args.load:g} N (Fz = {values['Fz']:.3g} N "
              f"at sinkage {values['sinkage'] * 1e3:.3g} mm): at this slip the wheel may carry no such load "
              "below its axle (see docs/wheel.md)", file=sys.stderr)
        status = 1 if miss > _NOT_CARRIED else 0
    if args.json:
        print(json.dumps(values))
        return status
    variant = f"smooth, sharpness {ops.sharpness:g}" if ops.is_smooth else "exact"
    given = f"load {args.load:g} N" if args.load is not None else f"sinkage {args.sinkage * 1e3:g} mm"
    print(f"soil {args.soil}, wheel {args.wheel}, model {args.model} ({variant}); {given}, "
          f"slip ratio {args.slip:g}, slip angle {args.slip_angle_deg:g} deg")
    for key, (label, unit, scale) in _TABLE.items():
        print(f"  {label:<22} {values[key] * scale:>10.4g} {unit}")
    return status
