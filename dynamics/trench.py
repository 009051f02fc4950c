"""Trench cross-section left behind a trenching wheel (Pavlov & Johnson, ICRA 2019, Sec. II-B).

Maps sinkage h0 [m], slip ratio s [-] and slip angle beta [rad] to the
cross-section of the trench, through the four phases of the paper's soil-flow
model (eqs. 1-7, Fig. 4). One CasADi code gives the exact variant
(``ops=EXACT``) and the smooth, C2 variant (``Ops.smooth``) of each of two
readings of the model (``trench_model``):

* ``"reference"`` (default): the choices of the authors' validated
  implementation (:mod:`dynamics.trench_reference`), reproducing its output on
  the paper's 75-case grid;
* ``"paper"``: our reading of the text (:mod:`dynamics.trench_flow`).

The cross-section is a polyline of ``K = 8`` vertices (coincident where a
feature is absent), left to right:

0. left edge of the disturbed soil (z = 0)
1. left pile peak (height h_L3)
2. left end of the bottom / shelf
3. right end of the bottom / shelf (top of the step's face)
4. foot of the step's face (coincides with 3 without a step)
5. right end of the notch or of the bottom beside the step (coincides with 4
   where the face meets the right wall, and in the ``paper`` reading)
6. right pile peak (height h_R3)
7. right edge of the disturbed soil (z = 0)

Frame: y lateral, positive to the right of the direction of travel, 0 at the
centre of the wheel's footprint on the undisturbed surface; z up, 0 = the
undisturbed surface; metres. beta > 0 is the wheel turned to the right of its
direction of travel (the paper's case); beta < 0 mirrors the profile
(y -> -y, left <-> right), applied as a blend with ``ops.sign(beta)`` (the
profile is symmetric below 10 deg, so the blend is exact there).

Depth and sinkage: the exact variant never digs below h0 (depth <= h0). The
smooth variant may, by at most :data:`SMOOTH_DEPTH_EXCESS` at sharpness 1
(where its blends of the pointed / flat bottom and of the slip-angle regimes
overlap): measured on 20,000 random states per soil (icra2019, lunar,
toyoura; h0 in [1, 48] mm, s in [-1, 1), |beta| <= 90 deg), the ``reference``
reading goes above h0 in 4 % of them by at most 0.043 mm (0.18 % of h0), the
``paper`` reading in 15-25 % by at most 0.32 mm (up to 29 % of a 3 mm h0).
The excess shrinks with the sharpness (paper: 0.16 mm at 4, none at 1000) and
grows below 1 (0.9 mm at 0.1). It is kept, not clipped: a smooth min(d, h0)
would lift every flat bottom (d = h0 exactly) by its blend width, a larger
error than the excess, and the planner verifies every schedule on the exact
variant anyway.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .branching import EXACT, Ops, tan
from .errors import InputError, ParameterError, check_range
from .params import MIN_SINKAGE, Soil, Wheel, check_state
from .polyline import polyline_area, profile_on_grid
from .trench_flow import (ANGLE_WIDTH, DEFAULT_TRENCH_MODEL, HIGH_SPLIT_ANGLE, LENGTH_WIDTH, LOW_ANGLE, TRENCH_MODELS,
                          deposition, grouser_removal, inward_flow, soil_separation)
from .trench_reference import deposition_reference, pre_deposition

TRENCH_FEATURES = ("depth", "bottom_width", "step_width", "step_height", "pile_left", "pile_right",
                   "pile_left_y", "pile_right_y", "width", "net_area", "total_area", "rotated_area")

#: Number of polyline vertices.
K = 8

#: ``paper`` reading: a step lower than this [m] is not reported as a step (its shelf counts as
#: the flat bottom): about the 0.6 mm scan noise of the paper's flat surface (Sec. III). The
#: ``reference`` reading reports every step its implementation forms (even 0 high).
STEP_MIN_HEIGHT = 5e-4

#: Largest depth below h0 of the smooth variant at sharpness 1, per reading [m] (module doc; measured
#: 0.043 and 0.32 mm; tests/test_trench_smooth.py asserts it). The exact variant: none.
SMOOTH_DEPTH_EXCESS = {"reference": 0.06e-3, "paper": 0.35e-3}

#: Width tolerance [m] of :func:`classify_shape`.
SHAPE_TOL = 5e-4

#: Keys of :meth:`TrenchProfile.to_dict`, the JSON of ``trenchplan profile``.
PROFILE_JSON_KEYS = ("y", "z", "depth", "shape", "bottom_width", "step_width", "step_height",
                     "pile_left", "pile_right", "width", "net_area")


class UnknownTrenchModel(InputError):
    """A ``trench_model`` that is not one of :data:`TRENCH_MODELS`."""


def check_trench_model(trench_model: str) -> str:
    """The name if it is one of :data:`TRENCH_MODELS`, else :class:`UnknownTrenchModel` (one line)."""
    if trench_model not in TRENCH_MODELS:
        raise UnknownTrenchModel(f"trench_model = '{trench_model}' is unknown: allowed {', '.join(TRENCH_MODELS)}")
    return trench_model


def _check_inputs(wheel: Wheel, sinkage, slip_ratio, slip_angle) -> None:
    """Numeric inputs only: sinkage in [MIN_SINKAGE, r] (the projection of eq. 1 assumes h0 <= r), s, beta."""
    check_state(wheel, slip_ratio=slip_ratio, slip_angle=slip_angle)
    if isinstance(sinkage, (int, float)) and not isinstance(sinkage, bool):
        check_range("sinkage", sinkage, MIN_SINKAGE, wheel.radius, unit="m")


def _paper_section(soil: Soil, wheel: Wheel, sinkage, slip_ratio, a, ops: Ops) -> dict:
    """``paper`` reading, a = |beta| >= 0: vertices and features (unmirrored)."""
    T = tan(soil.friction_angle, np.tan)
    sep = soil_separation(wheel, sinkage, a, ops, trench_model="paper")
    rem = grouser_removal(soil, wheel, sep, slip_ratio, a, ops, trench_model="paper")
    flow = inward_flow(soil, wheel, sinkage, a, sep, rem, ops)
    dep = deposition(soil, wheel, a, sep, rem, flow, ops)
    d, yb = flow["d"], flow["y_b"]
    # exact: no effect (peaks >= 0); smooth: keeps the blended peaks >= 0, so y stays monotone
    hl, hr = ops.relu(flow["h_L3"], 1e-5), ops.relu(flow["h_R3"], 1e-5)
    yd = yb + flow["p3"]
    m, notch = dep["m"], dep["B"]
    y_notch = yd + m / T - notch / 2
    y = ca.vertcat(
        yb - (d + 2 * hl) / T,
        yb - (d + hl) / T,
        yb - m / T,
        yd + m / T - notch,
        y_notch,
        y_notch,  # the paper reading's notch has one bottom vertex
        yd + (d + hr) / T,
        yd + (d + 2 * hr) / T,
    )
    shelf_z = -d + m
    z_notch = shelf_z - notch * T / 2
    z = ca.vertcat(0 * d, hl, shelf_z, shelf_z, z_notch, z_notch, hr, 0 * d)
    step_height = notch * T / 2
    shelf = y[3] - y[2]
    is_step = ops.step(step_height - STEP_MIN_HEIGHT, LENGTH_WIDTH)
    feats = dict(
        depth=d - m + step_height,
        bottom_width=(1 - is_step) * shelf,
        step_width=is_step * shelf,
        step_height=step_height,
        pile_left=hl,
        pile_right=hr,
        total_area=sep["A_tot"],
        rotated_area=rem["A_rot"],
    )
    return dict(feats, y_vertices=y, z_vertices=z)


def _reference_section(soil: Soil, wheel: Wheel, sinkage, slip_ratio, a, ops: Ops) -> dict:
    """``reference`` reading, a = |beta| >= 0: vertices and features (unmirrored)."""
    sep = soil_separation(wheel, sinkage, a, ops, trench_model="reference")
    rem = grouser_removal(soil, wheel, sep, slip_ratio, a, ops, trench_model="reference")
    pre = pre_deposition(soil, wheel, sinkage, a, sep, rem, ops)
    dep = deposition_reference(soil, wheel, sinkage, a, sep, rem, pre, ops)
    feats = {k: dep[k] for k in ("depth", "bottom_width", "step_width", "step_height", "pile_left", "pile_right")}
    return dict(feats, total_area=sep["A_tot"], rotated_area=rem["A_rot"], y_vertices=dep["y"], z_vertices=dep["z"])


def _right_turned_section(soil: Soil, wheel: Wheel, sinkage, slip_ratio, a, ops: Ops, trench_model: str) -> dict:
    """Cross-section for a = |beta| >= 0 (unmirrored), with the peaks' positions and the width."""
    build = _reference_section if trench_model == "reference" else _paper_section
    sec = build(soil, wheel, sinkage, slip_ratio, a, ops)
    y = sec["y_vertices"]
    sec.update(pile_left_y=y[1], pile_right_y=y[K - 2], width=y[K - 1] - y[0])
    return sec


def trench_section(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, *, ops: Ops = EXACT,
                   trench_model: str = DEFAULT_TRENCH_MODEL) -> dict:
    """Trench cross-section as CasADi expressions.

    Parameters
    ----------
    soil, wheel : Soil, Wheel
    sinkage : float or casadi expression
        h0 [m], 0 < h0 <= wheel.radius.
    slip_ratio : float or casadi expression
        s [-] in [-1, 1) (convention of :mod:`dynamics.kinematics`).
    slip_angle : float or casadi expression
        beta [rad] in [-pi/2, pi/2], > 0 with the wheel turned right of travel.
    ops : Ops
        ``EXACT`` or ``Ops.smooth(sharpness)``.
    trench_model : str
        ``"reference"`` (default, the authors' implementation) or ``"paper"``.

    Returns
    -------
    dict
        Every name of :data:`TRENCH_FEATURES` (lengths [m], areas [m^2]; depth and
        pile heights positive) and ``y_vertices``, ``z_vertices`` (K x 1 columns).
    """
    _check_inputs(wheel, sinkage, slip_ratio, slip_angle)
    check_trench_model(trench_model)
    sigma = ops.sign(slip_angle, ANGLE_WIDTH)
    # |beta| = beta sign(beta): smooth, beta tanh(beta / w) is exact to exp(-2|beta|/w) away
    # from 0 (ops.abs would shift every angle by w).
    a = slip_angle * sigma
    sec = _right_turned_section(soil, wheel, sinkage, slip_ratio, a, ops, trench_model)
    keep, flip = (1 + sigma) / 2, (1 - sigma) / 2
    y, z = sec["y_vertices"], sec["z_vertices"]
    rev = list(range(K - 1, -1, -1))
    y_m = keep * y + flip * (-y[rev])
    z_m = keep * z + flip * z[rev]
    out = dict(sec)
    out["y_vertices"], out["z_vertices"] = y_m, z_m
    out["pile_left"] = keep * sec["pile_left"] + flip * sec["pile_right"]
    out["pile_right"] = keep * sec["pile_right"] + flip * sec["pile_left"]
    out["pile_left_y"] = keep * sec["pile_left_y"] - flip * sec["pile_right_y"]
    out["pile_right_y"] = keep * sec["pile_right_y"] - flip * sec["pile_left_y"]
    out["net_area"] = polyline_area(y_m, z_m)
    return out


def _outputs() -> tuple[str, ...]:
    return ("z",) + TRENCH_FEATURES + ("y_vertices", "z_vertices")


def trench_function(soil: Soil, wheel: Wheel, y_grid: tuple[float, ...], *, ops: Ops = EXACT,
                    trench_model: str = DEFAULT_TRENCH_MODEL) -> ca.Function:
    """CasADi Function (sinkage, slip_ratio, slip_angle) -> z on ``y_grid`` [m], features, vertices.

    Outputs, by name: ``z`` (len(y_grid) x 1), each of :data:`TRENCH_FEATURES`,
    ``y_vertices`` and ``z_vertices`` (K x 1). Built once per (soil, wheel,
    grid, ops, trench_model) and cached; SX inside, so ``.map(N)`` batches it cheaply.
    """
    return _trench_function(soil, wheel, tuple(y_grid), ops, check_trench_model(trench_model))


@functools.lru_cache(maxsize=64)
def _trench_function(soil: Soil, wheel: Wheel, y_grid: tuple[float, ...], ops: Ops, trench_model: str) -> ca.Function:
    h0, s, beta = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("slip_angle")
    sec = trench_section(soil, wheel, h0, s, beta, ops=ops, trench_model=trench_model)
    grid = ca.DM(list(y_grid)) if len(y_grid) else ca.DM.zeros(0, 1)
    z = profile_on_grid(sec["y_vertices"], sec["z_vertices"], grid, ops=ops) if len(y_grid) else ca.SX.zeros(0, 1)
    names = _outputs()
    values = [z] + [sec[k] for k in TRENCH_FEATURES] + [sec["y_vertices"], sec["z_vertices"]]
    tag = "smooth" if ops.is_smooth else "exact"
    return ca.Function(f"trench_{trench_model}_{tag}", [h0, s, beta], values,
                       ["sinkage", "slip_ratio", "slip_angle"], list(names))


def classify_shape(bottom_width: float, step_width: float, tol: float = SHAPE_TOL) -> str:
    """Trench shape of Fig. 2 / Fig. 8: "stepped" if q > tol, else "flat" if p3 > tol, else "pointed"."""
    if step_width > tol:
        return "stepped"
    if bottom_width > tol:
        return "flat"
    return "pointed"


@dataclass
class TrenchProfile:
    """A numeric trench cross-section (SI: metres, square metres).

    ``y``, ``z``: the polyline with duplicate vertices removed; ``shape``: see
    :func:`classify_shape`; the other fields are :data:`TRENCH_FEATURES`.
    """

    y: np.ndarray
    z: np.ndarray
    depth: float
    shape: str
    bottom_width: float
    step_width: float
    step_height: float
    pile_left: float
    pile_right: float
    width: float
    net_area: float
    pile_left_y: float = 0.0
    pile_right_y: float = 0.0
    total_area: float = 0.0
    rotated_area: float = 0.0

    def to_dict(self) -> dict:
        """The JSON object of ``trenchplan profile --json`` (keys :data:`PROFILE_JSON_KEYS`)."""
        out = {"y": [float(v) for v in self.y], "z": [float(v) for v in self.z]}
        for k in PROFILE_JSON_KEYS[2:]:
            v = getattr(self, k)
            out[k] = v if isinstance(v, str) else float(v)
        return out


def _dedupe(y: np.ndarray, z: np.ndarray, tol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    keep = np.ones(len(y), dtype=bool)
    keep[1:] = (np.abs(np.diff(y)) > tol) | (np.abs(np.diff(z)) > tol)
    return y[keep], z[keep]


def trench_profile(soil: Soil, wheel: Wheel, sinkage: float, slip_ratio: float, slip_angle: float, *,
                   ops: Ops = EXACT, trench_model: str = DEFAULT_TRENCH_MODEL) -> TrenchProfile:
    """Numeric cross-section for one (h0 [m], s [-], beta [rad]); validates the inputs."""
    _check_inputs(wheel, sinkage, slip_ratio, slip_angle)
    res = trench_function(soil, wheel, (), ops=ops, trench_model=trench_model)(
        sinkage=sinkage, slip_ratio=slip_ratio, slip_angle=slip_angle)
    f = {k: float(res[k]) for k in TRENCH_FEATURES}
    y, z = _dedupe(np.array(res["y_vertices"]).ravel(), np.array(res["z_vertices"]).ravel())
    return TrenchProfile(y=y, z=z, shape=classify_shape(f["bottom_width"], f["step_width"]), **f)


def slip_angle_switches(wheel: Wheel, sinkage, trench_model: str = DEFAULT_TRENCH_MODEL) -> np.ndarray:
    """Slip angles |beta| [rad] where the exact model switches regime, for each sinkage h0 [m].

    10 and 80 deg (Sec. II-B-1), the corner alignment tan(beta) = b / (2 sqrt(2 r h0 - h0^2))
    (Sec. II-B-2) and, in the ``reference`` reading, the even split by area
    (A_el = h0 b cos(beta): tan(beta) = 3 b / (4 sqrt(2 r h0 - h0^2))). Shape (n_switches, len(h0)).
    """
    h0 = np.atleast_1d(np.asarray(sinkage, float))
    half_chord = np.sqrt(2 * wheel.radius * h0 - h0 * h0)
    rows = [np.full_like(h0, LOW_ANGLE), np.full_like(h0, HIGH_SPLIT_ANGLE), np.arctan2(wheel.width, 2 * half_chord)]
    if check_trench_model(trench_model) == "reference":
        rows.append(np.arctan2(3 * wheel.width, 4 * half_chord))
    return np.stack(rows)


@functools.lru_cache(maxsize=8)
def _margin_function(soil: Soil, wheel: Wheel) -> ca.Function:
    h0, s, a = ca.SX.sym("sinkage"), ca.SX.sym("slip_ratio"), ca.SX.sym("a")
    sep = soil_separation(wheel, h0, a, EXACT, trench_model="reference")
    rem = grouser_removal(soil, wheel, sep, s, a, EXACT, trench_model="reference")
    pre = pre_deposition(soil, wheel, h0, a, sep, rem, EXACT)
    return ca.Function("pointed_margins", [h0, s, a], [pre["pt_depth_margin"], pre["pt_pile_margin"]])


def pointed_flat_margin(soil: Soil, wheel: Wheel, *, sinkage, slip_ratio, slip_angle) -> np.ndarray:
    """``reference`` reading: distance [m] to its pointed/flat switch (a jump of the exact model).

    min(|h0 - d|, distance of a peak outside its pile) with d the depth of eqs. 5-7 as printed
    (:func:`dynamics.trench_reference.pre_deposition`); the smooth variant blends across it, so
    its deviation from the exact model is largest within ~1 mm of it. Inputs broadcast (SI).
    """
    h0, s, beta = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (sinkage, slip_ratio, slip_angle)))
    depth_m, pile_m = (np.array(v).ravel() for v in _margin_function(soil, wheel).map(h0.size)(
        h0.reshape(1, -1), s.reshape(1, -1), np.abs(beta).reshape(1, -1)))
    return np.minimum(np.abs(depth_m), np.where(pile_m < 0, -pile_m, np.inf))


def sinkage_for_load(soil: Soil, wheel: Wheel, load: float, slip_ratio: float, slip_angle: float, *,
                     ops: Ops = EXACT, model: str = "closed-form") -> float:
    """Sinkage h0 [m] that carries ``load`` [N] at (s, beta [rad]), from the wheel model (:mod:`dynamics.wheel`).

    A load that sinks the wheel past the trench model's limit (h0 <= r) is a
    :class:`dynamics.errors.ParameterError` on ``load`` naming the largest load
    the wheel carries there (the most Fz over sinkages in (0, r]).
    """
    from .wheel import evaluate_wheel  # the trench model itself does not need the wheel model

    out = evaluate_wheel(soil, wheel, slip_ratio=slip_ratio, slip_angle=slip_angle, load=load, ops=ops, model=model)
    h0 = float(np.ravel(out["sinkage"])[0])
    if not h0 <= wheel.radius:
        z = np.linspace(0.02, 1.0, 50) * wheel.radius
        fz = evaluate_wheel(soil, wheel, slip_ratio=slip_ratio, slip_angle=slip_angle, sinkage=z, ops=ops,
                            model=model)["Fz"]
        raise ParameterError("load", float(load), f"(0, {np.nanmax(fz):.3g}] N at slip ratio {slip_ratio:g}, "
                             f"slip angle {np.degrees(slip_angle):.3g} deg: a heavier load sinks the wheel deeper "
                             f"than its radius ({wheel.radius * 1e3:g} mm), the trench model's limit", "N")
    return h0


def evaluate_trench(soil: Soil, wheel: Wheel, *, sinkage, slip_ratio, slip_angle, y_grid,
                    ops: Ops = EXACT, trench_model: str = DEFAULT_TRENCH_MODEL) -> dict[str, np.ndarray]:
    """Batched evaluation through ``trench_function(...).map(N)``.

    Inputs broadcast to a common length N (scalars or 1-D arrays, SI). Returns
    ``z`` as (N, len(y_grid)), ``y_vertices``/``z_vertices`` as (N, K) and each
    feature as (N,).
    """
    h0, s, beta = np.broadcast_arrays(np.atleast_1d(np.asarray(sinkage, float)),
                                      np.atleast_1d(np.asarray(slip_ratio, float)),
                                      np.atleast_1d(np.asarray(slip_angle, float)))
    for name, arr in (("sinkage", h0), ("slip_ratio", s), ("slip_angle", beta)):
        bad = arr[~np.isfinite(arr)]
        for v in ([bad[0]] if bad.size else [arr.min(), arr.max()]):
            _check_inputs(wheel, **{"sinkage": 0.5 * wheel.radius, "slip_ratio": 0.0, "slip_angle": 0.0,
                                    name: float(v)})
    n = h0.size
    fn = trench_function(soil, wheel, tuple(float(v) for v in np.ravel(y_grid)), ops=ops, trench_model=trench_model)
    res = fn.map(n)(sinkage=h0.reshape(1, -1), slip_ratio=s.reshape(1, -1), slip_angle=beta.reshape(1, -1))
    out = {k: np.array(res[k]).T for k in ("z", "y_vertices", "z_vertices")}
    out.update({k: np.array(res[k]).ravel() for k in TRENCH_FEATURES})
    return out


__all__ = ["TRENCH_FEATURES", "TRENCH_MODELS", "DEFAULT_TRENCH_MODEL", "UnknownTrenchModel", "check_trench_model", "SMOOTH_DEPTH_EXCESS", "K", "STEP_MIN_HEIGHT", "SHAPE_TOL", "PROFILE_JSON_KEYS", "trench_section",
           "profile_on_grid", "trench_function", "TrenchProfile", "trench_profile", "classify_shape",
           "sinkage_for_load", "slip_angle_switches", "pointed_flat_margin",
           "evaluate_trench"]
