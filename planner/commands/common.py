"""What the sub-commands share: the one-wheel arguments (``wheel`` and ``profile``) and the smooth-variant ones."""

from __future__ import annotations

import argparse

from dynamics.branching import SHARPNESS_MAX, SHARPNESS_MIN
from dynamics.errors import check_range
from planner.errors import UsageError


def add_wheel_state_arguments(p: argparse.ArgumentParser, *, slip_angle_required: bool) -> None:
    """--soil, --wheel, exactly one of --load / --sinkage, --slip, --slip-angle-deg, --smooth, --sharpness."""
    p.add_argument("--soil", default="icra2019", help="soil preset or soil YAML file (default icra2019)")
    p.add_argument("--wheel", default="k10-mini", help="wheel preset (default k10-mini)")
    given = p.add_mutually_exclusive_group(required=True)
    given.add_argument("--load", type=float, metavar="N", help="vertical load on the wheel [N]: sinkage from the wheel model")
    given.add_argument("--sinkage", type=float, metavar="M", help="fixed sinkage h0 [m], as on the paper's testbed")
    p.add_argument("--slip", type=float, required=True, metavar="S", help="slip ratio s in [-1, 1)")
    p.add_argument("--slip-angle-deg", type=float, metavar="DEG", required=slip_angle_required,
                   default=None if slip_angle_required else 0.0,
                   help="slip angle beta [deg] in [-90, 90], > 0 wheel turned right of travel"
                   + ("" if slip_angle_required else " (default 0)"))
    add_smooth_arguments(p)


def add_smooth_arguments(p: argparse.ArgumentParser) -> None:
    """--smooth and --sharpness K (read back by :func:`ops_from_args`)."""
    p.add_argument("--smooth", action="store_true", help="smooth (C2) variant instead of the exact one")
    p.add_argument("--sharpness", type=float, metavar="K",
                   help=f"sharpness of the smooth variant in [{SHARPNESS_MIN:g}, {SHARPNESS_MAX:g}] (default 1)")


def add_trench_model_argument(p: argparse.ArgumentParser, default: str) -> None:
    """--trench-model reference|paper (the reading of dynamics.trench); None when not given."""
    from dynamics.trench import TRENCH_MODELS

    p.add_argument("--trench-model", choices=TRENCH_MODELS, default=None,
                   help=f"reading of the trench model: reference (the authors' implementation) or paper "
                   f"(default {default})")


def ops_from_args(args: argparse.Namespace, command: str):
    """The exact or smooth :class:`dynamics.branching.Ops` the arguments ask for."""
    from dynamics.branching import EXACT, Ops

    if args.sharpness is not None and not args.smooth:
        raise UsageError(f"trenchplan {command}: --sharpness needs --smooth")
    if not args.smooth:
        return EXACT
    k = 1.0 if args.sharpness is None else args.sharpness
    check_range("--sharpness", k, SHARPNESS_MIN, SHARPNESS_MAX)  # named as the user typed it
    return Ops.smooth(k)
