"""Working passes on disturbed ground: the single-pass trench model chained over a height map.

A working pass drives the rover along a (possibly curved) path over the current
:class:`~dynamics.terrain.HeightMap`. Every wheel leaves the cross-section the
Pavlov & Johnson soil-flow model (ICRA 2019, Sec. II-B, eqs. 1-7;
:mod:`dynamics.trench`) gives for its sinkage, slip ratio and slip angle: the
trenching wheel its trench, the three driving wheels (slip angle 0) their ruts.
Then :func:`relax_slopes` lets every slope steeper than the angle of repose
slide until it is stable. All physics goes through the CasADi models
(:func:`dynamics.wheel.evaluate_wheel`, :func:`dynamics.trench.evaluate_trench`,
:func:`dynamics.rover.terrain_loads`); this module only does grid bookkeeping.

Frames as in :mod:`dynamics.terrain` (x, y horizontal, z up, metres) and
:mod:`dynamics.rover` (a wheel's lateral offset positive to the right of travel);
a pose is ``(x, y, heading)`` with the heading [rad] counter-clockwise from +x.

Approximations (each is also written where it is used; docs/multipass.md lists
their limits):

A1. *The surface a wheel meets* is the lowest node under its footprint (the
    rectangle of its contact length r (sin theta_2, sin theta_1) along its heading
    and its width b across, turned by its slip angle, widened by half a grid
    spacing so it always holds a node). The wheel sinks by the wheel model's
    sinkage below that point: a wheel running in an earlier trench sinks from
    that trench's floor. The model is steady-state on level ground (Sec. II-B);
    using it relative to the local floor is an extrapolation.
A2. *The soil it moves* is the column above the cut: the trench model's
    cross-section below its zero line, hung from that floor, cuts the surface
    wherever the surface is higher; what the cut removes in each segment of the
    path is laid on the model's piles of that segment, scaled to the volume
    actually removed, on top of the existing surface. On level, undisturbed
    ground that is the model's own cross-section; in an old trench less soil is
    met and the piles are smaller. Volume is conserved by construction.
A3. *Loads* follow from the terrain under the four wheels before the pass
    (:func:`dynamics.rover.terrain_loads`): the ruts the pass itself makes (mm)
    do not change the attitude. Sinkage follows from the load through the wheel
    model on undisturbed soil of the spec's parameters: no compaction, no
    layering, no weaker or stronger soil in a backfilled trench or a pile.
A4. *Order*: the front wheels carve before the rear wheels, so a rear wheel
    meets the front wheel's rut; all four use loads from A3.
A5. *Relaxation* (angle of repose = ``soil.friction_angle``, the same angle the
    trench model's walls stand at): a cohesionless Jacobi sweep, see
    :func:`relax_slopes`; piles have no cohesion and no time dependence.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import ParameterError, check_range
from .params import Rover, Soil
from .paths import centre_poses_for, path_headings, wheel_poses  # noqa: F401 - re-exported (their old home)
from .rover import WHEEL_POSITIONS, is_front, terrain_loads
from .terrain import HeightMap, project_to_path
from .trench import DEFAULT_TRENCH_MODEL, evaluate_trench
from .wheel import evaluate_wheel

#: Relaxation factor of the Jacobi sweep (docs/references.md: ~0.5 avoids oscillation and order effects).
RELAXATION_FACTOR = 0.5

#: A slope is stable if its drop over a neighbour distance L exceeds L tan(phi) by at most
#: SLOPE_TOL L (0.005 is 0.3 deg at phi = 33 deg).
SLOPE_TOL = 5e-3

#: Iteration cap of one relaxation (a cap reached is reported, never hidden).
MAX_RELAX_ITERATIONS = 20000

#: Lateral sampling step of the tabulated cross-sections, as a fraction of the grid spacing.
SECTION_STEP_FRACTION = 0.25

#: The 8 neighbour offsets of the relaxation (4 edge, 4 diagonal).
_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


def site_volume(height_map: HeightMap, datum: float = 0.0) -> float:
    """Soil volume above ``datum`` [m^3] on the node grid, sum (z - datum) spacing^2 (node-centred cells)."""
    return float(np.sum(height_map.z - datum)) * height_map.spacing ** 2


@dataclass(frozen=True)
class RelaxStats:
    """What a relaxation did: sweeps, volume moved [m^3], worst remaining slope excess [-]."""

    iterations: int
    moved_volume: float
    max_excess_slope: float
    converged: bool


@dataclass(frozen=True)
class PassOutcome:
    """The terrain after a working pass and what each wheel did (SI).

    Attributes
    ----------
    height_map : HeightMap
        The surface after carving and relaxation.
    poses : dict
        Position -> (N, 2) wheel contact points [m] along the pass.
    contact_z : dict
        Position -> (N,) height [m] of the surface the wheel rested on before the pass (A1, A3).
    loads, sinkage : dict
        Position -> (N,) vertical load [N] and sinkage [m] of each wheel.
    displaced_volume : float
        Soil the four wheels cut and laid on their piles [m^3].
    relax : RelaxStats
    """

    height_map: HeightMap
    poses: dict
    contact_z: dict
    loads: dict
    sinkage: dict
    displaced_volume: float
    relax: RelaxStats


class _Window:
    """The nodes of the map near a wheel's path, projected onto it (grid bookkeeping)."""

    def __init__(self, hm: HeightMap, path: np.ndarray, reach: float):
        h = hm.spacing
        nx, ny = hm.z.shape
        lo, hi = path.min(axis=0) - reach, path.max(axis=0) + reach
        i0, i1 = (int(np.clip(np.floor((v - hm.x0) / h), 0, nx)) for v in (lo[0], hi[0] + h))
        j0, j1 = (int(np.clip(np.floor((v - hm.y0) / h), 0, ny)) for v in (lo[1], hi[1] + h))
        self.sl = (slice(i0, i1 + 1), slice(j0, j1 + 1))
        X, Y = np.meshgrid(hm.x_nodes[self.sl[0]], hm.y_nodes[self.sl[1]], indexing="ij")
        self.shape = X.shape
        k, t, lat, valid = project_to_path(path, np.column_stack([X.ravel(), Y.ravel()]))
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        self.arc_vertices = np.concatenate([[0.0], np.cumsum(seg)])
        self.k, self.lateral = k, lat
        self.w = t / seg[k]
        self.arc = self.arc_vertices[k] + t
        self.valid = valid & (np.abs(lat) <= reach)


def _section_tables(soil: Soil, rover: Rover, sinkage, slip_ratio, slip_angle, step: float, trench_model: str):
    """(y_grid, dz (N, M)) of the trench model's cross-sections, through the CasADi trench Function."""
    probe = evaluate_trench(soil, rover.wheel, sinkage=sinkage, slip_ratio=slip_ratio, slip_angle=slip_angle,
                            y_grid=[0.0], trench_model=trench_model)
    y_lo, y_hi = float(probe["y_vertices"].min()), float(probe["y_vertices"].max())
    n = max(int(math.ceil((y_hi - y_lo) / step)) + 1, 3)
    y = np.linspace(y_lo, y_hi, n)
    dz = evaluate_trench(soil, rover.wheel, sinkage=sinkage, slip_ratio=slip_ratio, slip_angle=slip_angle,
                         y_grid=y, trench_model=trench_model)["z"]
    return y, dz


def _footprint_floor(z: np.ndarray, win: _Window, wheel, slip_angle, entry_angle, exit_angle,
                     spacing: float) -> np.ndarray:
    """A1: lowest node [m] under the wheel's footprint at each station; NaN where none is on the map.

    The footprint, in the wheel's frame: along its heading from r sin(theta_2) to
    r sin(theta_1), across it |.| <= b / 2; widened by half a spacing (a grid
    node is then always inside). The path frame is (arc, lateral right), the
    wheel turned by beta to the right: along = da cos(beta) + dl sin(beta),
    across = -da sin(beta) + dl cos(beta).
    """
    r, half_b, pad = wheel.radius, 0.5 * wheel.width, 0.5 * spacing
    zw = z[win.sl].ravel()
    n = len(win.arc_vertices)
    reach = r + half_b + spacing
    near = win.valid & (np.abs(win.lateral) <= reach)
    idx = np.flatnonzero(near)
    floor = np.full(n, np.nan)
    order = np.argsort(win.arc[idx])
    arc_sorted = win.arc[idx][order]
    for k in range(n):
        a0 = win.arc_vertices[k]
        lo, hi = np.searchsorted(arc_sorted, [a0 - reach, a0 + reach])
        cand = idx[order[lo:hi]]
        da, dl = win.arc[cand] - a0, win.lateral[cand]
        cb, sb = math.cos(slip_angle[k]), math.sin(slip_angle[k])
        along, across = da * cb + dl * sb, -da * sb + dl * cb
        inside = ((along >= r * math.sin(exit_angle[k]) - pad) & (along <= r * math.sin(entry_angle[k]) + pad)
                  & (np.abs(across) <= half_b + pad))
        if inside.any():
            floor[k] = zw[cand[inside]].min()
    if np.all(np.isnan(floor)):
        raise ParameterError("pass path", float("nan"), "a wheel track with its footprint on the map")
    ok = ~np.isnan(floor)  # stations whose footprint is off the map take their neighbours' floor
    return np.interp(np.arange(n), np.flatnonzero(ok), floor[ok])


def _carve(z: np.ndarray, win: _Window, floor: np.ndarray, table) -> float:
    """A2: cut the section hung from ``floor`` into z (in place), lay the cut soil on its piles; volume moved [m^3].

    Each node takes the section of its nearest path point, linear in arc length
    between stations (as :func:`dynamics.terrain.apply_cross_section`). The cut
    soil of the nodes on segment k goes to the pile nodes of segment k, scaled
    by removed / pile volume, so the segment's soil is conserved exactly; a
    segment with cut soil but no pile node on the map keeps its soil (no cut).
    """
    y, dz = table
    cut_tab, pile_tab = np.minimum(dz, 0.0), np.maximum(dz, 0.0)
    nodes = np.flatnonzero(win.valid)
    k, w, lat = win.k[nodes], win.w[nodes], win.lateral[nodes]
    cut, pile = np.zeros(len(nodes)), np.zeros(len(nodes))
    for kk in np.unique(k):
        m = k == kk
        for out, tab in ((cut, cut_tab), (pile, pile_tab)):
            lo, hi = (np.interp(lat[m], y, tab[kk + i], left=0.0, right=0.0) for i in (0, 1))
            out[m] = (1 - w[m]) * lo + w[m] * hi
    ref = (1 - w) * floor[k] + w * floor[k + 1]
    zw = z[win.sl].ravel()  # a copy (the window is not contiguous), written back below
    old = zw[nodes]
    removed = np.where(cut < 0, np.maximum(old - (ref + cut), 0.0), 0.0)
    n_seg = len(floor) - 1
    removed_seg = np.bincount(k, removed, n_seg)
    pile_seg = np.bincount(k, pile, n_seg)
    has_pile = pile_seg > 0
    scale = np.where(has_pile, removed_seg / np.where(has_pile, pile_seg, 1.0), 0.0)
    removed = np.where(has_pile[k], removed, 0.0)
    zw[nodes] = old - removed + pile * scale[k]
    z[win.sl] = zw.reshape(win.shape)
    return float(removed.sum())


@functools.lru_cache(maxsize=16)
def _terrain_loads_function(rover: Rover) -> ca.Function:
    """casadi.Function (z of the four contacts, WHEEL_POSITIONS order) -> four loads [N] (terrain_loads)."""
    z = {p: ca.SX.sym("z_" + p.replace("-", "_")) for p in WHEEL_POSITIONS}
    loads = terrain_loads(rover, z)
    return ca.Function("terrain_loads", [z[p] for p in WHEEL_POSITIONS], [loads[p] for p in WHEEL_POSITIONS])


def _shifted(a: np.ndarray, di: int, dj: int, fill) -> np.ndarray:
    """a[i + di, j + dj] on a's grid, ``fill`` beyond its edges."""
    out = np.full_like(a, fill)
    ni, nj = a.shape
    src = (slice(max(di, 0), ni + min(di, 0)), slice(max(dj, 0), nj + min(dj, 0)))
    dst = (slice(max(-di, 0), ni + min(-di, 0)), slice(max(-dj, 0), nj + min(-dj, 0)))
    out[dst] = a[src]
    return out


def _add_shifted(acc: np.ndarray, f: np.ndarray, di: int, dj: int) -> None:
    """acc[i + di, j + dj] += f[i, j] (f is 0 where the neighbour is off the grid)."""
    ni, nj = acc.shape
    src = (slice(max(-di, 0), ni + min(-di, 0)), slice(max(-dj, 0), nj + min(-dj, 0)))
    dst = (slice(max(di, 0), ni + min(di, 0)), slice(max(dj, 0), nj + min(dj, 0)))
    acc[dst] += f[src]


def _sweep_excess(z: np.ndarray, active: np.ndarray, limits) -> list[np.ndarray]:
    """Excess drop [m] to each neighbour, relu(z - z_n - L tan(phi)), 0 unless both cells are active."""
    out = []
    for (di, dj), lim in zip(_NEIGHBOURS, limits):
        zn = _shifted(z, di, dj, np.inf)
        both = active & _shifted(active, di, dj, False)
        out.append(np.where(both, np.maximum(z - zn - lim, 0.0), 0.0))
    return out


def _dilate(mask: np.ndarray, cells: int) -> np.ndarray:
    out = mask.copy()
    for _ in range(cells):
        grown = out.copy()
        for di, dj in _NEIGHBOURS[:4]:
            grown |= _shifted(out, di, dj, False)
        out = grown
    return out


def relax_slopes(height_map: HeightMap, friction_angle: float, *, band: np.ndarray | None = None,
                 omega: float = RELAXATION_FACTOR, slope_tol: float = SLOPE_TOL,
                 max_iterations: int = MAX_RELAX_ITERATIONS) -> tuple[HeightMap, RelaxStats]:
    """Angle-of-repose relaxation: every slope made stable, soil volume conserved to round-off.

    Jacobi sweep over the 8 neighbours (edge L = spacing, diagonal L = spacing sqrt 2):
    with the excess drop E_n = max(z - z_n - L_n tan(phi), 0) to neighbour n, each
    cell sends out omega max_n(E_n) / 2 (half the worst excess would level that
    pair; omega ~ 0.5 damps the simultaneous updates), shared among its lower
    neighbours in proportion to E_n. Every transfer is subtracted from one cell and
    added to another, so the volume over the grid is conserved to round-off, and
    no soil crosses the map's edge. Stops when no drop exceeds L (tan(phi) +
    ``slope_tol``) (A5: cohesionless, talus-like; no cohesion of piles, no
    compaction, no time: the pile slides at once).

    ``band`` (bool, the map's shape) limits the sweep to cells near the last pass
    (docs/references.md: "limit the sweep to a band"); where soil still wants to flow across
    the band's edge the band grows and the sweep goes on, so the result is stable
    everywhere the pass disturbed. The sweep runs on the band's bounding box.
    """
    check_range("friction_angle", friction_angle, 0, math.pi / 2, lo_open=True, hi_open=True, unit="rad")
    z_all = np.array(height_map.z)
    h, tan_phi = height_map.spacing, math.tan(friction_angle)
    dist = [h * math.hypot(di, dj) for di, dj in _NEIGHBOURS]
    limits = [L * tan_phi for L in dist]
    tol = [L * slope_tol for L in dist]
    band_all = np.ones(z_all.shape, bool) if band is None else np.asarray(band, bool).copy()
    moved, it, worst = 0.0, 0, 0.0
    grow = max(2, int(round(0.02 / h)))  # the band grows by ~2 cm (at least 2 cells) at a time
    while True:
        ii, jj = np.nonzero(band_all)
        if ii.size == 0:
            break
        sl = (slice(max(ii.min() - 1, 0), ii.max() + 2), slice(max(jj.min() - 1, 0), jj.max() + 2))
        z, active = z_all[sl].copy(), band_all[sl]
        worst = 0.0
        while it < max_iterations:
            ex = _sweep_excess(z, active, limits)
            worst = max(float((e - t).max()) for e, t in zip(ex, tol))
            if worst <= 0.0:
                break
            total = np.sum(ex, axis=0)
            send = omega * 0.5 * np.max(ex, axis=0)
            share = np.where(total > 0, send / np.where(total > 0, total, 1.0), 0.0)
            new = z.copy()
            for (di, dj), e in zip(_NEIGHBOURS, ex):
                f = share * e
                new -= f
                _add_shifted(new, f, di, dj)
            moved += float(send.sum()) * h * h
            z = new
            it += 1
        z_all[sl] = z
        if band is None or it >= max_iterations:
            break
        # soil that wants to leave the band: grow the band there and go on
        edge = _sweep_excess(z_all, np.ones(z_all.shape, bool), limits)
        unstable = np.zeros(z_all.shape, bool)
        for (di, dj), e, t in zip(_NEIGHBOURS, edge, tol):
            bad = e > t
            unstable |= bad | _shifted(bad, -di, -dj, False)
        unstable &= ~band_all | _dilate(~band_all, 1)
        if not unstable.any():
            break
        band_all |= _dilate(unstable, grow)
    excess = max(float((e / L).max()) for e, L in zip(_sweep_excess(z_all, np.ones(z_all.shape, bool), limits), dist))
    stats = RelaxStats(iterations=it, moved_volume=moved, max_excess_slope=excess,
                       converged=excess <= slope_tol * (1 + 1e-9))
    return HeightMap(height_map.x0, height_map.y0, h, z_all), stats


def working_pass(height_map: HeightMap, soil: Soil, rover: Rover, centre_poses, trenching_wheel: str,
                 slip_ratio_t, slip_angle_t, slip_ratio_d, *, model: str = "closed-form",
                 slip_sinkage: bool = False, trench_model: str = DEFAULT_TRENCH_MODEL,
                 relax: bool = True) -> PassOutcome:
    """One working pass over ``height_map`` along ``centre_poses``; returns the new terrain and what the wheels did.

    Parameters
    ----------
    centre_poses : array (N, 3), N >= 2
        Rover centre poses [x, y, heading] [m, m, rad] in the order of travel
        (:func:`centre_poses_for` puts the trenching wheel on a route).
    trenching_wheel : str
        One of :data:`dynamics.rover.WHEEL_POSITIONS`.
    slip_ratio_t, slip_angle_t, slip_ratio_d : array (N,) or scalars
        The schedule at the stations: the trenching wheel's slip ratio [-] and slip
        angle [rad] (> 0 turned right of travel), the driving wheels' slip ratio [-]
        (they drive straight, slip angle 0).
    model, slip_sinkage
        The wheel model used for sinkage from load (as the single-pass planner).
    trench_model : str
        The reading of the trench model (:data:`dynamics.trench.TRENCH_MODELS`), as the schedule's.
    relax : bool
        Run :func:`relax_slopes` on a band around the pass afterwards.

    Steps: loads from the terrain under the four wheels (A3) -> sinkage from load
    (wheel model) -> each wheel's cross-section (trench model) -> carve, front
    wheels first (A1, A2, A4) -> relax (A5).
    """
    if trenching_wheel not in WHEEL_POSITIONS:
        raise ParameterError("trenching_wheel", float("nan"), ", ".join(WHEEL_POSITIONS))
    c = np.asarray(centre_poses, dtype=float)
    if c.ndim != 2 or c.shape[1] != 3:
        raise ParameterError("centre_poses columns", c.shape[-1] if c.ndim else 0, "3 (x, y, heading)")
    check_range("centre_poses rows", c.shape[0], 2, None)
    n = c.shape[0]
    sched = {"s_t": slip_ratio_t, "beta_t": slip_angle_t, "s_d": slip_ratio_d}
    sched = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in sched.items()}
    poses = wheel_poses(rover, c)
    for track in poses.values():  # every wheel on the map (a wheel off it would lose its soil)
        for x, y in track[[0, -1]]:
            height_map.check_inside(float(x), float(y))
        height_map.check_inside(float(track[:, 0].min()), float(track[:, 1].min()))
        height_map.check_inside(float(track[:, 0].max()), float(track[:, 1].max()))
    h = height_map.spacing
    wheel = rover.wheel
    step = SECTION_STEP_FRACTION * h
    slips = {p: ((sched["s_t"], sched["beta_t"]) if p == trenching_wheel else (sched["s_d"], np.zeros(n)))
             for p in WHEEL_POSITIONS}
    z = np.array(height_map.z)
    reach = 3.0 * (wheel.radius + wheel.width)  # covers the widest cross-section (piles at beta ~ 90 deg)
    windows = {p: _Window(height_map, poses[p], reach) for p in WHEEL_POSITIONS}

    # A3: loads from the terrain before the pass (footprint of the static sinkage)
    static = evaluate_wheel(soil, wheel, slip_ratio=0.0, slip_angle=0.0, load=rover.weight / 4, model=model)
    contact_z = {p: _footprint_floor(z, windows[p], wheel, slips[p][1], np.full(n, static["entry_angle"]),
                                     np.full(n, static["exit_angle"]), h) for p in WHEEL_POSITIONS}
    loads_n = _terrain_loads_function(rover).map(n)(*(contact_z[p].reshape(1, n) for p in WHEEL_POSITIONS))
    loads = {p: np.asarray(v, dtype=float).reshape(n) for p, v in zip(WHEEL_POSITIONS, loads_n)}
    states = {p: evaluate_wheel(soil, wheel, slip_ratio=slips[p][0], slip_angle=slips[p][1], load=loads[p],
                                model=model, slip_sinkage=slip_sinkage) for p in WHEEL_POSITIONS}
    sinkage = {p: np.minimum(states[p]["sinkage"], wheel.radius) for p in WHEEL_POSITIONS}  # trench model: h0 <= r

    displaced = 0.0
    for p in sorted(WHEEL_POSITIONS, key=lambda q: not is_front(q)):  # A4: front wheels first
        table = _section_tables(soil, rover, sinkage[p], slips[p][0], slips[p][1], step, trench_model)
        floor = _footprint_floor(z, windows[p], wheel, slips[p][1], states[p]["entry_angle"],
                                 states[p]["exit_angle"], h)
        displaced += _carve(z, windows[p], floor, table) * h * h
    carved = HeightMap(height_map.x0, height_map.y0, h, z)
    if relax:
        band = _dilate(np.abs(z - height_map.z) > 0, max(2, int(math.ceil(wheel.radius / h))))
        carved, stats = relax_slopes(carved, soil.friction_angle, band=band)
    else:
        stats = RelaxStats(0, 0.0, float("nan"), False)
    return PassOutcome(height_map=carved, poses=poses, contact_z=contact_z, loads=loads, sinkage=sinkage,
                       displaced_volume=displaced, relax=stats)


__all__ = ["RELAXATION_FACTOR", "SLOPE_TOL", "MAX_RELAX_ITERATIONS", "site_volume", "path_headings",
           "wheel_poses", "centre_poses_for", "RelaxStats", "PassOutcome", "relax_slopes", "working_pass"]
