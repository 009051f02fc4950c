"""Command-line entry point ``trenchplan``.

Thin by design: every sub-command parses its arguments and calls one library
function a notebook user could call. Bad input (a value out of range, an
unknown preset, an invalid spec) prints one line naming the field and the
allowed range on stderr and exits with status 2, never a traceback. Exit
statuses (:data:`EXIT_STATUSES`): 0 done, 1 done but not a success
(infeasible, not verified, target not reached), 2 bad input, 130 / 143
stopped by SIGINT / SIGTERM (:mod:`planner.interrupts`), 141 the output pipe
closed (``trenchplan ... | head``).

The library's diagnostics are :mod:`logging` records (:mod:`planner.log`): shown on
stderr from warnings up by default, with INFO (progress) after ``-v`` or a command's
``--progress``, DEBUG after ``-vv``, errors only after ``-q`` (given before the command).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys

from dynamics.errors import InputError
from planner import __version__
from planner.commands.common import UsageError
from planner.interrupts import Interrupted, handle_interrupts, pending as pending_interrupt
from planner.log import to_stderr

#: Exit status -> meaning (README, "contract").
EXIT_STATUSES = {
    0: "done (solve: the schedule is verified on the exact models and reaches its target)",
    1: "done, not a success: infeasible, not converged, not verified, target not reached, or a calibration "
       "worse than its base soil on the exact model (files written)",
    2: "bad input: one line naming the field and the allowed range; nothing written",
    130: "stopped by SIGINT (Ctrl-C); no partial output mistakable for a complete one",
    141: "the output pipe was closed (e.g. `| head`)",
    143: "stopped by SIGTERM; as for SIGINT",
}

#: A value starting with '-' that is a number, not an option: -1, -.5, -5e-1, -inf, -nan, and the
#: comma lists of ``plot --stations``. argparse's own test (-1, -.5) misses the exponent and -inf
#: forms, so values the program itself writes (result.json, schedule.csv) could not be given back.
_NEGATIVE_NUMBER = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

#: sub-command name -> module in planner.commands exposing add_arguments(p) and run(args) -> int
COMMANDS = {
    "wheel": "Evaluate one wheel: sinkage, contact angles and forces.",
    "profile": "Trench cross-section left by one wheel at (sinkage, s, beta).",
    "solve": "Solve a YAML schedule problem and write result.json, schedule.csv and plots.",
    "plot": "Redraw the plots of a result.json.",
    "batch": "Solve many specs, folders and sweeps on a local process pool or on Dask.",
    "calibrate": "Fit soil parameters to measured single-wheel trials; write the soil file, report, plots.",
    "replan": "Drive a spec's plan on a truth soil, re-estimating the soil and re-planning as it digs.",
    "screw": "Evaluate a Screw Drive Rover (or one screw unit): drawbar pull, lateral force, torque.",
    "drill": "Evaluate a conical screw drill at a depth: torque, thrust, power.",
}


def one_line(text: str) -> str:
    """``text`` with line breaks and other unprintable characters escaped (``\\n``, ``\\x1e``): an error
    message quoting what the user typed (a file name, a preset) stays one line on the terminal."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        # No abbreviated options: `wheel --slip-angle 0.52` (radians, as in the Python API) would
        # otherwise be taken for --slip-angle-deg and run silently at 0.52 deg.
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER  # no option of ours looks like a number

    def error(self, message: str):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


#: The top-level ``--help``'s epilog: two examples and the exit statuses.
EPILOG = """examples:
  trenchplan solve problems/depth-ramp.yaml --out out/depth-ramp     # one trench, result.json + plots
  trenchplan solve problems/cable-burial.yaml --out out/cable-burial # a multi-pass cable burial

exit statuses:
""" + "\n".join(f"  {code:>3}  {meaning}" for code, meaning in EXIT_STATUSES.items()) + """

`trenchplan COMMAND --help` for each command's options."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trenchplan", formatter_class=argparse.RawDescriptionHelpFormatter,
                     description="Plan wheel-based trenching with a planetary rover: optimal (slip ratio, slip angle)\n"
                     "schedules verified on the exact terramechanics, multi-pass cable burial and ramps,\n"
                     "batches and soil calibration.",
                     epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"trenchplan {__version__}")
    loud = parser.add_mutually_exclusive_group()
    loud.add_argument("-v", "--verbose", action="count", default=0,
                      help="show progress (INFO) records on stderr; -vv also DEBUG (give before the command)")
    loud.add_argument("-q", "--quiet", action="store_true", help="show errors only, no warnings (before the command)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod = importlib.import_module(f"planner.commands.{name}")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _log_level(args: argparse.Namespace) -> int:
    """The level of the library's records shown on stderr: warnings, INFO with -v or --progress, DEBUG with -vv."""
    if args.quiet:
        level = logging.ERROR
    elif args.verbose:
        level = logging.INFO if args.verbose == 1 else logging.DEBUG
    else:
        level = logging.WARNING
    return min(level, logging.INFO) if getattr(args, "progress", None) else level


def _stopped(exc: Interrupted) -> int:
    print(f"trenchplan: {exc}; stopped", file=sys.stderr)
    return exc.exit_status


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns an exit status of :data:`EXIT_STATUSES`."""
    with handle_interrupts():
        try:
            try:
                args = build_parser().parse_args(argv)
                with to_stderr(_log_level(args)):
                    return int(args._run(args) or 0)
            finally:
                sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
        except InputError as exc:  # parameters, presets, specs, result files, the command line
            print(f"error: {one_line(str(exc))}", file=sys.stderr)
            return 2
        except Interrupted as exc:
            return _stopped(exc)
        except BrokenPipeError:
            # Python would complain again when it flushes stdout at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 141
        except Exception:
            # A signal that arrived inside a CasADi call can surface as that call's own error (SWIG
            # reports "wrong number or type of arguments"): then report the interrupt, not the error.
            if pending_interrupt() is None:
                raise
            return _stopped(Interrupted(pending_interrupt()))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
