"""Shortening a route by Dubins / Reeds-Shepp shortcuts checked densely against the validity checker.

A route here is its start pose and a list of pieces ``(gear, curvature, length)``:
``gear`` +1 forward or -1 reverse, ``curvature`` [1/m], arc ``length`` [m] > 0.
The rover's kinematics (:mod:`planner.routes.propagate`) trace the same arcs
whatever the slip, so a route's geometry is fixed by its pieces and the slip
only sets the time along it.

Shortcut pass: pick two arc positions a < b on the route at random (numpy
Generator, seeded: the pass repeats), join their poses with the shortest
curve of turning radius 1 / max_curvature (OMPL's ``DubinsStateSpace``,
forward only, or ``ReedsSheppStateSpace`` when reversing is allowed: arcs of
curvature +/- max_curvature and straights, i.e. controls the rover has;
:func:`curve_space`), and keep it if it is
shorter and every pose along it at ``resolution`` spacing is valid. OMPL gives
the curve's poses only (``interpolate``, uniform in arc length), not its
segments, so the pieces are recovered from poses sampled every
``resolution / 10``: each interval is classified by its gear (the sign of its
chord along the heading) and its heading change, which places each segment
boundary to within that spacing; the segment lengths are then corrected by a
few Gauss-Newton steps to end exactly on the target pose. The route that
results is re-traced from its pieces and re-checked in full by the caller.
"""

from __future__ import annotations

import math

import numpy as np

from .propagate import arc, wrap_angle


def merge(pieces: list) -> list:
    """Consecutive pieces of equal gear and curvature joined; empty ones dropped."""
    out: list = []
    for g, k, L in pieces:
        if L <= 1e-12:
            continue
        if out and out[-1][0] == g and out[-1][1] == k:
            out[-1] = (g, k, out[-1][2] + L)
        else:
            out.append((g, k, L))
    return out


def route_cost(pieces: list, reverse_cost: float = 1.0) -> float:
    """Arc length [m] with every reverse piece counted ``reverse_cost`` times (>= 1: backing up costs more)."""
    return float(sum(L * (reverse_cost if g < 0 else 1.0) for g, _, L in pieces))


def split(pieces: list, s: float) -> tuple[list, list]:
    """The pieces before and after arc position ``s`` [m]."""
    before, after, acc = [], [], 0.0
    for g, k, L in pieces:
        if acc + L <= s:
            before.append((g, k, L))
        elif acc >= s:
            after.append((g, k, L))
        else:
            before.append((g, k, s - acc))
            after.append((g, k, acc + L - s))
        acc += L
    return before, after


def pose_at(start, pieces: list, s: float) -> tuple[float, float, float]:
    """Pose at arc position ``s`` [m] (exact arcs)."""
    x, y, yaw = start
    for g, k, L in split(pieces, s)[0]:
        x, y, yaw = arc(x, y, yaw, g * L, k)
    return x, y, wrap_angle(yaw)


def _pieces_from_poses(poses: list, delta: float, max_curvature: float) -> list:
    """Dubins / Reeds-Shepp pieces from poses sampled every ``delta`` [m] of arc (see module doc)."""
    pieces = []
    for (x0, y0, a0), (x1, y1, a1) in zip(poses[:-1], poses[1:]):
        dyaw = wrap_angle(a1 - a0)
        mid = a0 + 0.5 * dyaw
        gear = 1 if (x1 - x0) * math.cos(mid) + (y1 - y0) * math.sin(mid) >= 0 else -1
        turn = round(dyaw / (gear * delta * max_curvature))
        pieces.append((gear, max(-1, min(1, turn)) * max_curvature, delta))
    return merge(pieces)


def curve_space(ompl_base, max_curvature: float, reverse: bool):
    """OMPL's Dubins (forward only) or Reeds-Shepp (``reverse``) space of radius 1 / max_curvature."""
    if reverse:
        return ompl_base.ReedsSheppStateSpace(1.0 / max_curvature)
    return ompl_base.DubinsStateSpace(1.0 / max_curvature)


def _fit_lengths(pa, pb, pieces: list, iterations: int = 4):
    """The pieces with their lengths corrected (least-norm Gauss-Newton) so that they end exactly at ``pb``.

    The sampled boundaries are within a sample spacing of the true ones; the
    correction is of that size. None if it would make a length negative or fails.
    """
    lengths = np.array([L for _, _, L in pieces])

    def residual(ls):
        x, y, yaw = pa
        for (g, k, _), L in zip(pieces, ls):
            x, y, yaw = arc(x, y, yaw, g * L, k)
        return np.array([x - pb[0], y - pb[1], wrap_angle(yaw - pb[2])])

    if len(pieces) < 3:
        return pieces if np.abs(residual(lengths)).max() <= 1e-7 else None
    for _ in range(iterations):
        r = residual(lengths)
        if np.abs(r).max() <= 1e-9:
            break
        jac = np.empty((3, len(lengths)))
        for i in range(len(lengths)):
            step = np.zeros(len(lengths))
            step[i] = 1e-7
            jac[:, i] = (residual(lengths + step) - r) / 1e-7
        lengths = lengths - np.linalg.pinv(jac) @ r
        if lengths.min() < 0:
            return None
    return [(g, k, float(L)) for (g, k, _), L in zip(pieces, lengths)]


def set_pose(state, pose) -> None:
    """Put the pose (x m, y m, yaw rad) into an OMPL SE(2), Dubins or Reeds-Shepp state."""
    state.setX(float(pose[0]))
    state.setY(float(pose[1]))
    state.setYaw(float(pose[2]))


def rs_connect(space, is_valid, pa, pb, *, max_curvature: float, resolution: float, scratch, accept=None):
    """Curve pieces from pose ``pa`` to ``pb`` if every pose along the curve is valid, else None.

    ``space`` is a :func:`curve_space` and
    ``scratch`` three of its states. Checked every ``resolution`` metres; the
    pieces are recovered from poses every ``resolution / 10`` (module doc), their
    lengths then corrected to end exactly at ``pb`` (:func:`_fit_lengths`; None if
    that fails). ``accept(pieces) -> bool``, if given, is asked before the (costlier)
    validity checks: a curve it refuses is None.
    """
    sa, sb, si = scratch
    set_pose(sa, pa)
    set_pose(sb, pb)
    d = space.distance(sa, sb)

    def valid() -> bool:
        n = max(1, math.ceil(d / resolution))
        for i in range(1, n + 1):
            space.interpolate(sa, sb, i / n, si)
            if not is_valid(si.getX(), si.getY(), si.getYaw()):
                return False
        return True

    if accept is None and not valid():
        return None
    m = max(1, math.ceil(10 * d / resolution))
    poses = [tuple(pa)]
    for i in range(1, m + 1):
        space.interpolate(sa, sb, i / m, si)
        poses.append((si.getX(), si.getY(), si.getYaw()))
    new = _fit_lengths(pa, pb, _pieces_from_poses(poses, d / m, max_curvature))
    if new is None:
        return None
    end = pose_at(pa, new, sum(L for _, _, L in new))
    if math.hypot(end[0] - pb[0], end[1] - pb[1]) > 1e-7 or abs(wrap_angle(end[2] - pb[2])) > 1e-7:
        return None
    if accept is not None and not (accept(new) and valid()):
        return None
    return new


class Connector:
    """Valid shortest curves between poses, Reeds-Shepp and (with a price on reversing) Dubins.

    With ``reverse`` and ``reverse_cost`` > 1 both curves are tried and the one of least
    :func:`route_cost` is returned: the Reeds-Shepp curve is the shortest, the Dubins curve
    never backs up. ``ompl_base`` is the ``ompl.base`` module.
    """

    def __init__(self, ompl_base, *, max_curvature: float, reverse: bool, resolution: float,
                 reverse_cost: float = 1.0):
        kinds = [reverse] + ([False] if reverse and reverse_cost > 1.0 else [])
        self.spaces = [curve_space(ompl_base, max_curvature, k) for k in kinds]
        self.scratch = [(sp.allocState(), sp.allocState(), sp.allocState()) for sp in self.spaces]
        self.max_curvature, self.resolution, self.reverse_cost = max_curvature, resolution, reverse_cost

    def distance(self, pa, pb, space: int = 0) -> float:
        """Length [m] of the curve in ``self.spaces[space]``; the first's (the shortest) bounds any route's cost."""
        sa, sb, _ = self.scratch[space]
        set_pose(sa, pa)
        set_pose(sb, pb)
        return float(self.spaces[space].distance(sa, sb))

    def __call__(self, is_valid, pa, pb, bound: float = math.inf):
        """The cheapest valid curve's pieces from ``pa`` to ``pb`` costing less than ``bound``, or None.

        Without a price (one space) the shortest valid curve, ``bound`` unused. With one, the
        Reeds-Shepp curve first, then the Dubins curve only if its length is below both the
        bound and the Reeds-Shepp curve's priced cost; each curve's cost is known from its
        geometry before its poses are checked.
        """
        kw = dict(max_curvature=self.max_curvature, resolution=self.resolution)
        if len(self.spaces) == 1:
            return rs_connect(self.spaces[0], is_valid, pa, pb, scratch=self.scratch[0], **kw)
        # the cost before the poses' checks only where there is a bound to meet (in a shortcut): the
        # goal connection has none, and most of its curves fail the checks, which are cheaper there
        def below(limit):
            return None if math.isinf(limit) else (lambda p: route_cost(p, self.reverse_cost) < limit)

        best = rs_connect(self.spaces[0], is_valid, pa, pb, scratch=self.scratch[0], accept=below(bound), **kw)
        limit = min(bound, math.inf if best is None else route_cost(best, self.reverse_cost))
        if self.distance(pa, pb, 1) < limit:
            forward = rs_connect(self.spaces[1], is_valid, pa, pb, scratch=self.scratch[1], accept=below(limit), **kw)
            if forward is not None and route_cost(forward, self.reverse_cost) < limit:
                best = forward
        return best


def shortcut(is_valid, start, pieces: list, *, max_curvature: float, reverse: bool, resolution: float,
             iterations: int, rng: np.random.Generator, ompl_base, reverse_cost: float = 1.0) -> list:
    """The route after ``iterations`` shortcut attempts (see module doc; ``reverse``: Reeds-Shepp).

    A shortcut is kept if it lowers :func:`route_cost` (``reverse_cost`` >= 1 weighs its
    reverse pieces), so with a price on reversing a shorter curve that backs up more is refused.

    ``is_valid(x, y, yaw) -> bool`` is the validity check. A shortcut ends exactly
    (1e-7) on the pose it replaces up to, so the rest of the route is unchanged.
    ``ompl_base`` is the ``ompl.base`` module (passed in so that no OMPL object
    lives at module scope).
    """
    connector = Connector(ompl_base, max_curvature=max_curvature, reverse=reverse, resolution=resolution,
                          reverse_cost=reverse_cost)
    pieces = merge(list(pieces))
    for _ in range(iterations):
        total = sum(L for _, _, L in pieces)
        a, b = np.sort(rng.uniform(0.0, total, 2))
        if b - a < 2 * resolution:
            continue
        pa, pb = pose_at(start, pieces, a), pose_at(start, pieces, b)
        old = route_cost(split(split(pieces, a)[1], b - a)[0], reverse_cost)
        if connector.distance(pa, pb) >= old - resolution:
            continue
        new = connector(is_valid, pa, pb, bound=old)
        if new is None or route_cost(new, reverse_cost) >= old:
            continue
        pieces = merge(split(pieces, a)[0] + new + split(pieces, b)[1])
    return pieces


__all__ = ["merge", "split", "pose_at", "curve_space", "rs_connect", "shortcut", "route_cost", "Connector", "set_pose"]
