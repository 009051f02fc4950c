"""The planner's input errors, in one module low in the house (it imports only :mod:`dynamics.errors`).

Each is a :class:`dynamics.errors.InputError`: one line naming the field (a YAML path, a
file, an option) and the allowed range, printed by the CLI as is with exit status 2. The
modules that raise them re-export them under their old names (``planner.spec.SpecError``...).
"""

from __future__ import annotations

from dynamics.errors import InputError


class SpecError(InputError):
    """An invalid spec file: one line naming the file, the YAML path and the allowed values."""

    def __init__(self, message: str, path: str = ""):
        super().__init__(message)
        self.path = path


class SoilFileError(InputError):
    """An unreadable or invalid soil file: one line naming the file and the key."""


class WheelFileError(InputError):
    """An unreadable or invalid wheel file: one line naming the file and the key."""


class ResultFileError(InputError):
    """A result.json that is missing or not a result: one line, exit status 2."""


class ResultDataError(InputError):
    """A result dict (e.g. a read result.json) that is not a :class:`planner.result.Result`."""


class OutputPathError(InputError):
    """An output place that cannot be written: one line, exit status 2."""


class BatchError(InputError):
    """Bad batch input (no spec found, a missing path, Dask not installed): one line, exit status 2."""


class CalibrationInputError(InputError):
    """Bad calibration input (file, column, parameter name): one line, exit status 2."""


class UsageError(InputError):
    """An option that does not apply (a command line, or a library call's argument): one line, exit status 2."""


__all__ = ["InputError", "SpecError", "SoilFileError", "WheelFileError", "ResultFileError", "ResultDataError", "OutputPathError",
           "BatchError", "CalibrationInputError", "UsageError"]
