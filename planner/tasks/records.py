"""The steps of a task as plain data (:class:`PassRecord`) and the failure that ends one (:class:`TaskFailed`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class PassRecord:
    """One step of a task (SI): a working pass, a transit, or the lay-cable step.

    ``kind``: dig | lay | backfill | pile | transit. ``path``: (M, 3) rover centre
    poses [x, y, heading] (a working pass: lead-in, stations, lead-out).
    ``stations``: the working pass's schedule (arc s [m], t [s], s_t, beta_t_deg,
    s_d, sinkage [m]) and ``achieved`` what the terrain shows after it (floor depth
    or height per station, see the task). ``duration`` [s], ``energy`` [J],
    ``soil_moved`` [m^3], ``timing`` [s] by part (ompl, nlp, terrain; a
    working pass's ompl: the transits tried for it and not driven, module doc, Planning time).
    """

    kind: str
    path: np.ndarray
    message: str = ""
    wheel_path: np.ndarray | None = None
    stations: list = field(default_factory=list)
    achieved: dict = field(default_factory=dict)
    duration: float = 0.0
    energy: float = 0.0
    soil_moved: float = 0.0
    lead: tuple = (0.0, 0.0)
    direction: str = "forward"
    timing: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "message": self.message,
               "path": np.round(self.path, 6).tolist(), "duration": self.duration, "energy": self.energy,
               "soil_moved": self.soil_moved, "timing": self.timing}
        if self.kind != "transit":
            out["direction"] = self.direction
        if self.wheel_path is not None:
            out["wheel_path"] = np.round(self.wheel_path, 6).tolist()
        if self.kind in ("dig", "backfill", "pile"):
            out["lead_in"], out["lead_out"] = self.lead
            out["stations"] = self.stations
        out.update(self.achieved)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> PassRecord:
        """The inverse of :meth:`to_dict` (a record read back from result.json); unknown keys are ``achieved``."""
        known = {"kind", "message", "path", "duration", "energy", "soil_moved", "timing", "direction",
                 "wheel_path", "lead_in", "lead_out", "stations"}
        wheel_path = data.get("wheel_path")
        return cls(kind=data["kind"], path=np.asarray(data["path"], float).reshape(-1, 3),
                   message=data.get("message", ""),
                   wheel_path=None if wheel_path is None else np.asarray(wheel_path, float),
                   stations=list(data.get("stations", [])),
                   achieved={k: v for k, v in data.items() if k not in known},
                   duration=float(data.get("duration", 0.0)), energy=float(data.get("energy", 0.0)),
                   soil_moved=float(data.get("soil_moved", 0.0)),
                   lead=(float(data.get("lead_in", 0.0)), float(data.get("lead_out", 0.0))),
                   direction=data.get("direction", "forward"), timing=dict(data.get("timing", {})))



#: A :class:`TaskFailed` cause: some way of driving a pass was refused because a wheel would come over the laid
#: cable's corridor (the cable task words its failure after it).
OVER_LAID_CABLE = "over-laid-cable"



class TaskFailed(Exception):
    """A task that cannot be completed: ``status`` (infeasible, not-converged, ...) and a one-line message.

    ``causes``: what the failure came from, for the callers that word it (e.g. :data:`OVER_LAID_CABLE`).
    """

    def __init__(self, status: str, message: str, details: dict | None = None, causes=()):
        super().__init__(message)
        self.status, self.message, self.details = status, message, details or {}
        self.causes = frozenset(causes)


__all__ = ["PassRecord", "OVER_LAID_CABLE", "TaskFailed"]
