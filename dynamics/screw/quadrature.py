"""Gauss-Legendre rules on intervals whose ends are CasADi expressions (the contact angles).

The screw models integrate stresses over the contact and, at each node, a
soil displacement from the entry angle to that node (eq. 3.28). Both are
fixed-node rules written out as expressions, so the result is an ordinary
CasADi expression of the state, differentiable wherever the integrands are.
"""

from __future__ import annotations

import functools

import numpy as np

#: Gauss-Legendre nodes per contact region (front, rear) of a screw unit, and of each displacement integral
#: (read at call time: tests/test_screw_unit.py checks convergence against four times as many).
CONTACT_NODES = 12


@functools.lru_cache(maxsize=None)
def _unit_rule(n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return tuple(0.5 * (x + 1.0)), tuple(0.5 * w)


def rule(lo, hi, n: int) -> list[tuple[object, object]]:
    """(node, weight) pairs of the n-point Gauss-Legendre rule on [lo, hi]."""
    x, w = _unit_rule(n)
    span = hi - lo
    return [(lo + xi * span, wi * span) for xi, wi in zip(x, w)]


def integrate(f, lo, hi, n: int):
    """int_lo^hi f(theta) dtheta by the n-point rule; f maps a node to an expression."""
    return sum(w * f(t) for t, w in rule(lo, hi, n))


def over_contact(f, c):
    """int over a unit's contact [theta_2, theta_1] of f(theta, rear), split at the stress peak theta_m.

    ``c`` a :class:`dynamics.contact.Contact`; ``rear`` tells f which region
    (the Wong-Reece stress is written per region); :data:`CONTACT_NODES` per region.
    """
    return (integrate(lambda t: f(t, False), c.theta_m, c.theta_1, CONTACT_NODES)
            + integrate(lambda t: f(t, True), c.theta_2, c.theta_m, CONTACT_NODES))
