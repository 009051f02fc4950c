"""Exact and smooth branch primitives: one physics code, two variants.

Every equation in :mod:`dynamics` is written once against an :class:`Ops`
object. ``Ops.exact()`` keeps the branches as the papers write them
(``fmax``, ``fmin``, ``if_else``); ``Ops.smooth(sharpness)`` replaces each
branch by a C-infinity blend (log-sum-exp softplus, tanh steps, hyperbolic
absolute value), so IPOPT sees across every switch.

Each primitive takes a ``width``: the length, in the units of its argument,
over which the smooth blend changes. It is divided by the sharpness, so a
larger sharpness is closer to the exact variant. ``width`` is ignored by the
exact variant. The physics code picks widths that make sense for the quantity
(e.g. 1e-3 m for lengths of a few centimetres, 0.02 rad for angles).

Notes
-----
``if_else`` is never used by the smooth variant: its derivative ignores the
condition (it is the derivative of the branch taken), so a gradient-based
solver would never see the switch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from .errors import check_range

#: Allowed sharpness of the smooth variant [-]. Measured on 200 random states of the Table I soil and
#: wheel (s in [-1, 1), |beta| <= 90 deg, h0 3-45 mm, loads 2-25 N; docs/wheel.md, "Sharpness"): at
#: 0.1 the blends are 10 mm / 11 deg wide and the smooth model is still within 2.5 % of the exact
#: sinkage from load and 3 % of its Fz; below it the sinkage is off by 60 % at 0.03 and 100 % at 0.001
#: (a 1.8 m wide trench), and 1e-6 gives NaN. At 1000 the smooth model equals the exact one to 1e-11
#: relative; above it nothing changes but the conditioning, and 1e300 gives NaN (x / w overflows).
SHARPNESS_MIN = 0.1
SHARPNESS_MAX = 1000.0


@dataclass(frozen=True)
class Ops:
    """Branch primitives for the exact (``sharpness=None``) or smooth variant.

    Parameters
    ----------
    sharpness : float or None
        ``None`` for the exact variant. Otherwise a number in
        [:data:`SHARPNESS_MIN`, :data:`SHARPNESS_MAX`]: blends act over
        ``width / sharpness``.
    """

    sharpness: float | None = None

    @staticmethod
    def exact() -> "Ops":
        return Ops(None)

    @staticmethod
    def smooth(sharpness: float = 1.0) -> "Ops":
        """The smooth variant; :class:`dynamics.errors.ParameterError` outside the allowed sharpness."""
        check_range("sharpness", sharpness, SHARPNESS_MIN, SHARPNESS_MAX)
        return Ops(float(sharpness))

    @property
    def is_smooth(self) -> bool:
        return self.sharpness is not None

    def _w(self, width: float) -> float:
        assert self.sharpness is not None
        return width / self.sharpness

    # -- primitives -----------------------------------------------------
    def relu(self, x, width: float):
        """max(x, 0); smooth: softplus w * log(1 + exp(x / w)), stable form."""
        if not self.is_smooth:
            return ca.fmax(x, 0)
        w = self._w(width)
        return w * ca.logsumexp(ca.vertcat(0, x / w)) if _is_scalar(x) else _map1(
            lambda xi: w * ca.logsumexp(ca.vertcat(0, xi / w)), x
        )

    def max(self, a, b, width: float):
        """max(a, b) = b + relu(a - b)."""
        if not self.is_smooth:
            return ca.fmax(a, b)
        return b + self.relu(a - b, width)

    def min(self, a, b, width: float):
        """min(a, b) = a - relu(a - b)."""
        if not self.is_smooth:
            return ca.fmin(a, b)
        return a - self.relu(a - b, width)

    def clip(self, x, lo, hi, width: float):
        """min(max(x, lo), hi)."""
        return self.min(self.max(x, lo, width), hi, width)

    def abs(self, x, width: float):
        """|x|; smooth: sqrt(x^2 + w^2) - w (zero at zero, C-infinity)."""
        if not self.is_smooth:
            return ca.fabs(x)
        w = self._w(width)
        return ca.sqrt(x * x + w * w) - w

    def norm(self, components, width: float):
        """Euclidean length |(x1, x2, ...)|; smooth: sqrt(sum x_i^2 + w^2) - w (zero at zero, C-infinity).

        The exact sqrt has an infinite derivative where every component is 0
        (e.g. the screw's soil-displacement speed at zero slip, :mod:`dynamics.screw`).
        """
        q = sum(x * x for x in components)
        if not self.is_smooth:
            return ca.sqrt(q)
        w = self._w(width)
        return ca.sqrt(q + w * w) - w

    def step(self, x, width: float):
        """Heaviside H(x) (1 for x >= 0); smooth: (1 + tanh(x / w)) / 2."""
        if not self.is_smooth:
            return ca.if_else(x >= 0, 1.0, 0.0)
        w = self._w(width)
        return 0.5 * (1 + ca.tanh(x / w))

    def sign(self, x, width: float):
        """sign(x); smooth: tanh(x / w)."""
        if not self.is_smooth:
            return ca.sign(x)
        return ca.tanh(x / self._w(width))

    def where(self, x, a, b, width: float):
        """``a`` where x >= 0 else ``b``; smooth: a blend by :meth:`step`."""
        if not self.is_smooth:
            return ca.if_else(x >= 0, a, b)
        h = self.step(x, width)
        return h * a + (1 - h) * b

    def odd(self, f, x, width: float):
        """sign(x) f(|x|) for a function f with f(0) = 0 (odd extension).

        Smooth: (x / a) f(a) with a = sqrt(x^2 + w^2), C-infinity, and for
        f(u) ~ f'(0) u near 0 it keeps the slope f'(0) at x = 0 (a tanh(x/w)
        times a smoothed |x| would halve the function near 0). Used for the
        Janosi-Hanamoto shear sign(j) (1 - exp(-|j| / K)).
        """
        if not self.is_smooth:
            return ca.sign(x) * f(ca.fabs(x))
        w = self._w(width)
        a = ca.sqrt(x * x + w * w)
        return x / a * f(a)


def tan(x, numeric=math.tan):
    """tan of a number by ``numeric`` (math.tan), of a casadi expression by casadi's tan.

    A soil field may be a symbol (:meth:`dynamics.params.Soil.with_symbols`), and math.tan of a
    symbol is NaN, not an error.
    """
    return ca.tan(x) if isinstance(x, (ca.SX, ca.MX)) else numeric(x)


def _is_scalar(x) -> bool:
    try:
        return x.numel() == 1
    except AttributeError:
        return True


def _map1(f, x):
    return ca.vertcat(*[f(x[i]) for i in range(x.numel())]).reshape(x.shape)


EXACT = Ops.exact()
