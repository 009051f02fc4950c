"""Errors raised by the physics core.

Every error names the offending field and the allowed range in one line, so
that the CLI can print it verbatim and exit with status 2.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input (a parameter, a preset name, a spec, a result file, a command line).

    The base of every error the CLI prints as one line and answers with exit
    status 2; anything else that escapes is a bug and keeps its traceback.
    """


class ParameterError(InputError):
    """A physical parameter or state is outside the range the model accepts.

    Parameters
    ----------
    field : str
        Dotted name of the field, e.g. ``"wheel.radius"`` or ``"sinkage"``.
    value : float
        The offending value, in the units given by ``unit``.
    allowed : str
        Human-readable allowed range, e.g. ``"(0, 90) deg"``.
    unit : str
        Unit used when printing ``value``.
    """

    def __init__(self, field: str, value: float, allowed: str, unit: str = ""):
        self.field = field
        self.value = value
        self.allowed = allowed
        u = f" {unit}" if unit else ""
        super().__init__(f"{field} = {value:g}{u} is out of range: allowed {allowed}")


def check_range(
    field: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
    scale: float = 1.0,
    bounds: str = "",
) -> None:
    """Raise :class:`ParameterError` unless ``lo <= value <= hi``.

    ``scale`` converts the SI value to the printed unit (e.g. ``180/pi`` for
    degrees); the bounds are given in SI like ``value``. Non-finite values are
    always rejected. ``bounds``: where a bound that depends on another field
    comes from (printed after the range, e.g. "the lower bound is the wheel
    diameter"), so the message says which field to change.
    """
    v = float(value)

    def fmt(x: float | None, inf: str) -> str:
        return inf if x is None else f"{x * scale:g}"

    allowed = (
        ("(" if lo_open or lo is None else "[")
        + fmt(lo, "-inf")
        + ", "
        + fmt(hi, "inf")
        + (")" if hi_open or hi is None else "]")
    )
    if unit:
        allowed += f" {unit}"
    if bounds:
        allowed += f" ({bounds})"
    bad = v != v or v in (float("inf"), float("-inf"))
    if lo is not None:
        bad |= v < lo or (lo_open and v == lo)
    if hi is not None:
        bad |= v > hi or (hi_open and v == hi)
    if bad:
        raise ParameterError(field, v * scale, allowed, unit)
