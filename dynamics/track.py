"""A rigid flat track at a fixed sinkage (Bekker; Wong, Theory of Ground Vehicles, 4th ed. 2008, ch. 2).

The comparison vehicle of the dissertation's Fig. 3.21 (its Appendix C is
not in the repository's text, so the classical model is used). Uniform
pressure under a track of length l and width b sunk z0:

    p = (k_c / b + k_phi) z0^n,                                  W = p b l,
    H = b l (c + p tan phi) [1 - K / (s l) (1 - exp(-s l / K))]  (thrust, Janosi-Hanamoto),
    R_c = b (k_c / b + k_phi) z0^(n + 1) / (n + 1)               (compaction resistance),

drawbar pull H - R_c, slip s in [0, 1] on the track speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .branching import EXACT, Ops
from .errors import check_range
from .params import Soil

#: Smallest s l / K [-] in the thrust's (1 - exp(-x)) / x, which is 0 / 0 at zero slip.
MIN_SHEAR_RATIO = 1e-9


@dataclass(frozen=True)
class Track:
    """A rigid flat track: contact length l [m] and width b [m]."""

    length: float
    width: float
    name: str = "custom"

    def __post_init__(self) -> None:
        check_range("track.length", self.length, 0, 20.0, lo_open=True, unit="m")
        check_range("track.width", self.width, 0, 5.0, lo_open=True, unit="m")


def track_state(soil: Soil, track: Track, sinkage, slip, ops: Ops = EXACT) -> dict:
    """Fx drawbar pull, Fz load carried, thrust H, compaction resistance [N] at sinkage z0 [m] and slip s [-]."""
    if isinstance(sinkage, (int, float)):
        check_range("sinkage", sinkage, 0, track.length, lo_open=True, unit="m")
    if isinstance(slip, (int, float)):
        check_range("slip", slip, 0, 1)
    k = soil.k_c / track.width + soil.k_phi
    n = soil.sinkage_exponent
    p = k * sinkage ** n
    x = ops.max(slip * track.length / soil.shear_modulus_x, MIN_SHEAR_RATIO, MIN_SHEAR_RATIO)
    mobilised = 1 + ca.expm1(-x) / x
    area = track.width * track.length
    thrust = area * (soil.cohesion + p * ca.tan(soil.friction_angle)) * mobilised
    compaction = track.width * k * sinkage ** (n + 1) / (n + 1)
    return {"Fx": thrust - compaction, "Fz": p * area, "thrust": thrust, "compaction": compaction}
