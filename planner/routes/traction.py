"""Slip and traction margin of the transiting rover against the local slope, tabulated once per soil.

The route planner's propagator and validity checker run in OMPL's inner loop
(microseconds per call), so the wheel model is not evaluated there. Instead
:func:`traction_table` evaluates the CasADi wheel/rover model once on a
(slip ratio, slope) grid through a mapped ``casadi.Function`` and keeps, per
slope, the quantities the planner needs (numpy interpolation afterwards is
grid bookkeeping, not a second copy of the physics).

Model of a transit (all four wheels driving straight, none trenching):

* slope ``theta`` [rad] along the direction of travel, uphill positive;
  each wheel carries its static load (:func:`dynamics.rover.static_loads`)
  times ``cos theta`` (no front/rear load transfer: the CG height is not
  a rover parameter);
* every wheel runs at the same slip ratio ``s`` and slip angle 0 (turning slip
  angles are neglected);
* net traction ``F(s, theta) = sum_i F_t,i`` (:func:`dynamics.rover.net_traction`,
  drawbar pull minus frontal bulldozing) must balance the downhill weight
  component ``W sin theta``; the steady slip is the root of
  ``F(s, theta) = W sin theta`` nearest to s = 0 (driving s > 0 uphill or on
  level ground, braking s < 0 where gravity pulls harder than the wheels' rolling
  resistance);
* the traction margin is ``min(max_s F - W sin theta, W sin theta - min_s F)``
  [N]: how much more pull (or braking) the wheels could give. Negative: the
  rover cannot hold its speed on that slope (it stalls uphill or slides down);
* the mechanical energy per metre of travel is ``sum_i relu(T_i) rho(s) / r``
  [J/m] (:func:`dynamics.rover.wheel_power` at unit speed), at the steady slip.

Note: with the seed paper's Table I sand (``icra2019``) the wheel model gives
negative net traction at every slip on level ground for the K10 mini's 10 N
wheels; routes on it are then infeasible, which is the model's answer.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dynamics.kinematics import inverse_spin_ratio
from dynamics.branching import EXACT
from dynamics.params import Rover, Soil
from dynamics.rover import WHEEL_POSITIONS, net_traction, static_loads, wheel_power
from dynamics.wheel import wheel_state_from_load

#: Slip-ratio grid of the table [-]: braking to driving, short of a locked or spinning wheel.
SLIP_GRID = np.linspace(-0.95, 0.95, 191)

#: Largest |slope| tabulated [rad]; steeper states are invalid (margin -inf).
MAX_SLOPE = math.radians(30.0)

#: Slope grid step [rad].
SLOPE_STEP = math.radians(1.0)


@functools.lru_cache(maxsize=16)
def _traction_function(soil: Soil, rover: Rover) -> ca.Function:
    """casadi.Function (slip_ratio, slope) -> (net_traction [N], energy per metre [J/m]), scalars."""
    s, theta = ca.SX.sym("slip_ratio"), ca.SX.sym("slope")
    loads = static_loads(rover)
    states = {p: wheel_state_from_load(soil, rover.wheel, loads[p] * ca.cos(theta), s, 0.0)
              for p in WHEEL_POSITIONS}
    force = net_traction(states, {})
    energy = sum(wheel_power(st, s, rover.wheel, 1.0) for st in states.values())
    return ca.Function("transit_traction", [s, theta], [force, energy],
                       ["slip_ratio", "slope"], ["net_traction", "energy_per_metre"])


@dataclass(frozen=True, eq=False)
class TractionTable:
    """Per-slope steady slip, traction margin and energy of a transit (see module doc).

    Arrays over ``slope`` [rad] (uniform, step :data:`SLOPE_STEP`): ``slip_ratio`` [-]
    (nan where no slip balances the slope), ``margin`` [N], ``energy_per_metre`` [J/m],
    ``speed_ratio`` = v / (r omega) = 1 / rho(s) [-] (travel speed per commanded rim
    speed, :func:`dynamics.kinematics.inverse_spin_ratio`; nan where traction is lost).
    ``weight`` [N] is the rover's.
    """

    slope: np.ndarray
    slip_ratio: np.ndarray
    margin: np.ndarray
    energy_per_metre: np.ndarray
    speed_ratio: np.ndarray
    weight: float

    def __post_init__(self):
        # plain lists and floats: these lookups run in OMPL's inner loop, where numpy scalars are slow
        object.__setattr__(self, "_lists", {k: getattr(self, k).tolist() for k in
                                            ("slip_ratio", "margin", "energy_per_metre", "speed_ratio")})
        object.__setattr__(self, "_grid", (float(self.slope[0]), float(self.slope[1] - self.slope[0]),
                                           len(self.slope)))

    def _at(self, name: str, theta: float, outside: float) -> float:
        """Linear interpolation of column ``name`` at slope ``theta`` [rad]; ``outside`` beyond the table."""
        lo, step, n = self._grid
        u = (theta - lo) / step
        if not 0.0 <= u <= n - 1:
            return outside
        i = min(int(u), n - 2)
        w = u - i
        col = self._lists[name]
        return (1 - w) * col[i] + w * col[i + 1]

    def margin_at(self, theta: float) -> float:
        """Traction margin [N] at slope ``theta`` [rad], linear in slope.

        -inf beyond the table and wherever the interpolated slip is nan (an end of the
        slope interval where no slip balances the slope), so that wherever the
        margin is finite the slip and the travel speed are too.
        """
        if self._at("slip_ratio", theta, math.nan) != self._at("slip_ratio", theta, math.nan):
            return -math.inf
        return self._at("margin", theta, -math.inf)

    def slip_at(self, theta: float) -> float:
        """Steady slip ratio [-] at slope ``theta`` [rad]; nan where traction is lost."""
        return self._at("slip_ratio", theta, math.nan)

    def speed_ratio_at(self, theta: float) -> float:
        """Travel speed per rim speed v / (r omega) [-] at slope ``theta`` [rad]; nan where traction is lost."""
        return self._at("speed_ratio", theta, math.nan)

    def energy_at(self, theta: float) -> float:
        """Mechanical energy per metre [J/m] at slope ``theta`` [rad]; nan where traction is lost."""
        return self._at("energy_per_metre", theta, math.nan)


def _steady_slip(force: np.ndarray, required: float) -> float:
    """Root of force(s) = required on SLIP_GRID nearest to s = 0 (linear between grid points), or nan."""
    d = force - required
    i0 = int(np.argmin(np.abs(SLIP_GRID)))
    # walk outwards from s = 0: towards driving if the wheels must pull harder, braking otherwise
    step = 1 if d[i0] < 0 else -1
    i = i0
    while 0 <= i + step < len(SLIP_GRID):
        a, b = d[i], d[i + step]
        if a == 0.0:
            return float(SLIP_GRID[i])
        if (a < 0) != (b < 0):
            w = a / (a - b)
            return float(SLIP_GRID[i] + w * (SLIP_GRID[i + step] - SLIP_GRID[i]))
        i += step
    return math.nan


@functools.lru_cache(maxsize=16)
def traction_table(soil: Soil, rover: Rover) -> TractionTable:
    """The transit table of a soil and rover, evaluated once (about 0.5 s) and cached."""
    slopes = np.arange(-MAX_SLOPE, MAX_SLOPE + 0.5 * SLOPE_STEP, SLOPE_STEP)
    S, TH = np.meshgrid(SLIP_GRID, slopes, indexing="ij")
    f = _traction_function(soil, rover).map(S.size)
    force, energy = (np.asarray(v).reshape(S.shape) for v in f(S.reshape(1, -1), TH.reshape(1, -1)))
    required = rover.weight * np.sin(slopes)
    margin = np.minimum(force.max(axis=0) - required, required - force.min(axis=0))
    slip = np.array([_steady_slip(force[:, j], required[j]) for j in range(len(slopes))])
    e = np.array([np.interp(slip[j], SLIP_GRID, energy[:, j]) if np.isfinite(slip[j]) else np.nan
                  for j in range(len(slopes))])
    # v / (r omega): driving v = r omega (1 - s), braking v = r omega / (1 + s) (the package's convention)
    s_sym = ca.SX.sym("s")
    ratio_fn = ca.Function("speed_ratio", [s_sym], [inverse_spin_ratio(s_sym, EXACT)])
    ok = np.isfinite(slip)
    ratio = np.full(len(slopes), np.nan)
    if ok.any():
        ratio[ok] = np.asarray(ratio_fn.map(int(ok.sum()))(slip[ok].reshape(1, -1))).ravel()
    return TractionTable(slopes, slip, margin, e, ratio, rover.weight)


__all__ = ["SLIP_GRID", "MAX_SLOPE", "SLOPE_STEP", "TractionTable", "traction_table"]
