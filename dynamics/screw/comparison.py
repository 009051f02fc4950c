"""The Screw Drive Rover against a wheeled and a tracked vehicle of equal contact area (Figs. 3.21, 3.23(b)).

The dissertation's comparison vehicles (its Appendix C) are not in the
repository's text; they are built here from trenchplan's own models at the
same fixed sinkage and "with equitable contact surface areas in total"
(section 3.4.4):

* the rover: two units, envelope area b R0 (theta_sf - theta'_sr) each
  (:func:`dynamics.screw.rover.unit_contact_area`);
* a four-wheeled vehicle: rigid wheels without grousers of the units' radius
  R0, each as wide as gives a quarter of that area over its contact
  r (theta_1 - theta_2), drawbar pull Fx - bulldozing from
  :func:`dynamics.wheel.evaluate_wheel`;
* a two-tracked vehicle: tracks as long as the units, each as wide as gives
  half of that area (:mod:`dynamics.track`).
"""

from __future__ import annotations

import math

import numpy as np

from ..branching import EXACT, Ops
from ..params import Soil, Wheel
from ..track import Track, track_state
from ..wheel import evaluate_wheel
from .params import ScrewUnit
from .rover import evaluate_screw, unit_contact_area

WHEELS, TRACKS, UNITS = 4, 2, 2


def equal_area_wheel(soil: Soil, unit: ScrewUnit, sinkage: float) -> Wheel:
    """A rigid wheel of radius R0 whose contact at ``sinkage`` is a quarter of the rover's (theta_2 = 0 soils)."""
    area = UNITS * unit_contact_area(soil.replace(slip_sinkage=0.0), unit, sinkage)
    r = unit.flight_radius
    theta_1 = math.acos(1 - sinkage / r)
    width = area / (WHEELS * r * theta_1)
    return Wheel(radius=r, width=width, grouser_height=0.0, grouser_tip_ratio=0.0, grouser_fill=0.0,
                 name="equal-area wheel")


def equal_area_track(soil: Soil, unit: ScrewUnit, sinkage: float) -> Track:
    """A track as long as a unit whose contact is half of the rover's."""
    area = UNITS * unit_contact_area(soil.replace(slip_sinkage=0.0), unit, sinkage)
    return Track(length=unit.length, width=area / (TRACKS * unit.length), name="equal-area track")


def vehicle_drawbar_pulls(soil: Soil, unit: ScrewUnit, sinkage: float, slip, *, model: str = "conventional",
                          ops: Ops = EXACT) -> dict:
    """Drawbar pull [N] against slip of the rover, the wheeled and the tracked vehicle at a fixed sinkage [m].

    Slip-sinkage is off (c4 = 0), as in Figs. 3.21 and 3.23(b). Keys "screw",
    "wheeled", "tracked"; arrays of the shape of ``slip``.
    """
    fixed = soil.replace(slip_sinkage=0.0)
    slip = np.asarray(slip, dtype=float)
    screw = evaluate_screw(fixed, unit, sinkage=sinkage, slip=slip, model=model, ops=ops)["Fx"]
    wheel = evaluate_wheel(fixed, equal_area_wheel(soil, unit, sinkage), sinkage=sinkage,
                           slip_ratio=np.minimum(slip, 0.99), slip_angle=0.0, ops=ops)
    track = equal_area_track(soil, unit, sinkage)
    tracked = np.array([float(track_state(fixed, track, sinkage, float(s), ops)["Fx"]) for s in slip.ravel()])
    return {"screw": screw, "wheeled": WHEELS * (wheel["Fx"] - wheel["bulldozing"]),
            "tracked": TRACKS * tracked.reshape(slip.shape)}


def vehicle_loads(soil: Soil, unit: ScrewUnit, sinkage: float) -> dict:
    """The vertical load [N] each vehicle of :func:`vehicle_drawbar_pulls` carries at the sinkage (s = 0).

    Equal sinkage is not equal load: a flat track carries far more than a
    round envelope sunk as deep. Keys "screw", "wheeled", "tracked".
    """
    fixed = soil.replace(slip_sinkage=0.0)
    screw = float(evaluate_screw(fixed, unit, sinkage=sinkage, slip=0.0)["Fz"])
    wheel = float(evaluate_wheel(fixed, equal_area_wheel(soil, unit, sinkage), sinkage=sinkage, slip_ratio=0.0,
                                 slip_angle=0.0)["Fz"])
    track = float(track_state(fixed, equal_area_track(soil, unit, sinkage), sinkage, 0.0)["Fz"])
    return {"screw": screw, "wheeled": WHEELS * wheel, "tracked": TRACKS * track}

