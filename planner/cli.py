"""Command-line entry point ``trenchplan``.

Thin by design: every sub-command parses its arguments and calls one library
function a notebook user could call. Bad input (a value out of range, an
unknown preset, an invalid spec) prints one line naming the field and the
allowed range on stderr and exits with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from dynamics.errors import InputError
from planner.commands.common import UsageError

#: sub-command name -> module in planner.commands exposing add_arguments(p) and run(args) -> int
COMMANDS = {
    "wheel": "Evaluate one wheel: sinkage, contact angles and forces.",
    "profile": "Trench cross-section left by one wheel at (sinkage, s, beta).",
    "solve": "Solve a YAML schedule problem and write result.json, schedule.csv and plots.",
    "plot": "Redraw the plots of a result.json.",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trenchplan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod = importlib.import_module(f"planner.commands.{name}")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args._run(args) or 0)
    except InputError as exc:  # parameters, presets, specs, result files, the command line
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
