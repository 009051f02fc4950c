"""Working passes on disturbed ground (dynamics.multipass): conservation, stability, rut-following, loads."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dynamics.errors import ParameterError
from dynamics.multipass import (SLOPE_TOL, centre_poses_for, relax_slopes, site_volume, wheel_poses,
                                working_pass)
from dynamics.params import DEG
from dynamics.presets import rover, soil
from dynamics.rover import WHEEL_POSITIONS, static_loads, terrain_loads
from dynamics.terrain import HeightMap, evaluate_height
from dynamics.trench import evaluate_trench
from dynamics.wheel import evaluate_wheel

SOIL, ROVER = soil("toyoura"), rover("k10-mini")
TAN_PHI = math.tan(SOIL.friction_angle)


def max_slope(hm: HeightMap) -> float:
    """Steepest drop per distance [-] between 8-neighbours of the grid."""
    z, h = hm.z, hm.spacing
    out = 0.0
    for a, b, d in ((z[1:], z[:-1], h), (z[:, 1:], z[:, :-1], h), (z[1:, 1:], z[:-1, :-1], h * math.sqrt(2)),
                    (z[1:, :-1], z[:-1, 1:], h * math.sqrt(2))):
        out = max(out, float(np.abs(a - b).max()) / d)
    return out


def curved_route(n=13, length=0.3):
    t = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.05 + length * t, 0.03 * np.sin(2.5 * t)])


@pytest.mark.slow
def test_twenty_passes_conserve_volume_and_leave_every_slope_stable():
    """Issue 9: soil volume over the site conserved to 0.1 % after 20 passes (here to round-off)."""
    hm = HeightMap.flat((-0.1, 0.8), (-0.15, 0.45), 0.01)
    v0 = site_volume(hm, datum=-0.1)  # the soil column above a datum below any cut
    route = curved_route()
    c = centre_poses_for(ROVER, "rear-right", route)
    rng = np.random.default_rng(3)
    displaced = 0.0
    for i in range(20):
        beta = (1 if i % 2 == 0 else -1) * rng.uniform(10, 60) * DEG  # piles on both sides, over one another
        out = working_pass(hm, SOIL, ROVER, c, "rear-right", rng.uniform(0.2, 0.8), beta, 0.1)
        hm = out.height_map
        displaced += out.displaced_volume
        assert out.relax.converged
        assert max_slope(hm) <= TAN_PHI + SLOPE_TOL + 1e-9
    drift = abs(site_volume(hm, datum=-0.1) - v0)
    assert drift <= 1e-3 * v0 and drift <= 1e-9 * displaced
    assert displaced > 20 * 1e-4  # the passes did move soil (the test can fail)
    assert hm.z.min() < -0.03  # and dug deeper than one pass can


def test_first_wheel_on_level_ground_leaves_the_trench_models_section():
    """The front-left wheel meets undisturbed ground: across its track the surface is the model's rut."""
    hm = HeightMap.flat((-0.3, 0.6), (-0.12, 0.42), 0.002)
    route = np.array([[0.0, 0.0], [0.3, 0.0]])
    c = centre_poses_for(ROVER, "rear-right", route)
    out = working_pass(hm, SOIL, ROVER, c, "rear-right", 0.5, 30 * DEG, 0.2, relax=False)
    fl = out.poses["front-left"]
    x_mid = 0.5 * (fl[0, 0] + fl[-1, 0])
    assert np.all(np.abs(fl[:, 1] - fl[0, 1]) < 1e-12)
    h0 = out.sinkage["front-left"][0]
    y = np.linspace(-0.07, 0.07, 141)
    model = evaluate_trench(SOIL, ROVER.wheel, sinkage=h0, slip_ratio=0.2, slip_angle=0.0, y_grid=y)["z"][0]
    # right of travel (+x heading) is -y on the map
    got = evaluate_height(out.height_map, np.full_like(y, x_mid), fl[0, 1] - y)
    assert np.abs(got - model).max() < 0.25 * np.abs(model).max()  # sampled at 2 mm, piles rescaled per segment
    assert got.min() == pytest.approx(model.min(), abs=5e-4)
    static = evaluate_wheel(SOIL, ROVER.wheel, slip_ratio=0.2, slip_angle=0.0, load=ROVER.weight / 4)
    assert h0 == pytest.approx(float(static["sinkage"]), rel=1e-9)  # level ground: the static load


@pytest.mark.slow
def test_a_wheel_in_an_earlier_trench_sinks_from_its_floor():
    """Repeated passes deepen the trench, by less each time (the wheel meets less soil, the piles slide back)."""
    hm = HeightMap.flat((-0.3, 0.55), (-0.12, 0.42), 0.004)
    route = np.column_stack([np.linspace(0.0, 0.25, 11), np.zeros(11)])
    c = centre_poses_for(ROVER, "rear-right", route)
    X, Y = np.meshgrid(route[3:8, 0], np.linspace(-0.03, 0.03, 31), indexing="ij")
    floors, met = [np.zeros(5)], []
    for _ in range(4):
        out = working_pass(hm, SOIL, ROVER, c, "rear-right", 0.5, 20 * DEG, 0.1)
        met.append(out.contact_z["rear-right"][3:8])
        hm = out.height_map
        floors.append(evaluate_height(hm, X, Y).min(axis=1))
    # each pass's trenching wheel rested on the floor the previous pass left (the front wheel runs ahead
    # in the same track, so it meets that floor before its own rut: A1, A3)
    for prev, now in zip(floors[:-1], met):
        assert np.all(now <= prev + 1e-3) and np.all(now >= prev - 3e-3)  # footprint 34 mm x 50 mm vs a line
    gains = -np.diff([f.mean() for f in floors])
    assert np.all(gains > 0)
    assert gains[-1] < gains[0]
    h_t = out.sinkage["rear-right"].max()
    assert gains[0] <= h_t + out.sinkage["front-right"].max() + 1e-3  # cut from the front rut's floor at most


def test_relaxation_conserves_volume_is_symmetric_and_stable():
    h = 0.005
    n = 41
    z = np.zeros((n, n))
    z[18:23, 18:23] = 0.05  # a 5 cm column, far beyond the angle of repose
    hm = HeightMap(0.0, 0.0, h, z)
    out, stats = relax_slopes(hm, SOIL.friction_angle)
    assert stats.converged and stats.iterations > 0
    assert site_volume(out) == pytest.approx(site_volume(hm), rel=1e-12)
    assert max_slope(out) <= TAN_PHI + SLOPE_TOL + 1e-9
    np.testing.assert_allclose(out.z, out.z[::-1, :], atol=1e-12)  # Jacobi: no update-order bias
    np.testing.assert_allclose(out.z, out.z.T, atol=1e-12)
    assert out.z.max() < 0.05 and out.z.min() >= 0.0  # slid down, never dug below the ground it fell on
    # a stable surface is left alone
    again, stats2 = relax_slopes(out, SOIL.friction_angle)
    assert stats2.iterations == 0 and np.array_equal(again.z, out.z)


def test_band_limited_relaxation_grows_until_the_slope_is_stable():
    h = 0.005
    z = np.zeros((60, 20))
    z[5:8, 8:12] = 0.04
    hm = HeightMap(0.0, 0.0, h, z)
    band = np.zeros(z.shape, bool)
    band[4:9, 7:13] = True  # too small for the pile's runout
    out, stats = relax_slopes(hm, SOIL.friction_angle, band=band)
    full, _ = relax_slopes(hm, SOIL.friction_angle)
    assert stats.converged and max_slope(out) <= TAN_PHI + SLOPE_TOL + 1e-9
    assert site_volume(out) == pytest.approx(site_volume(hm), rel=1e-12)
    assert np.abs(out.z - full.z).max() < 2e-3  # same runout within the stopping tolerance


def test_terrain_loads_reduce_to_the_lever_rule_and_follow_the_slope():
    flat = {p: 0.0 for p in WHEEL_POSITIONS}
    rov = ROVER.replace(cg_x=0.03)
    loads = {p: float(v) for p, v in terrain_loads(rov, flat).items()}
    for p, v in static_loads(rov).items():
        assert loads[p] == pytest.approx(v, rel=1e-12)
    rng = np.random.default_rng(5)
    for _ in range(5):
        z = {p: float(v) for p, v in zip(WHEEL_POSITIONS, rng.normal(0, 0.01, 4))}
        assert sum(float(v) for v in terrain_loads(rov, z).values()) == pytest.approx(rov.weight, rel=1e-12)
    nose_down = {"front-left": -0.01, "front-right": -0.01, "rear-left": 0.0, "rear-right": 0.0}
    right_down = {"front-left": 0.0, "front-right": -0.01, "rear-left": 0.0, "rear-right": -0.01}
    nd = {p: float(v) for p, v in terrain_loads(ROVER, nose_down).items()}
    rd = {p: float(v) for p, v in terrain_loads(ROVER, right_down).items()}
    assert nd["front-left"] > nd["rear-left"] and rd["front-right"] > rd["front-left"]


def test_loads_in_a_pass_follow_the_terrain_under_the_wheels():
    hm = HeightMap.flat((-0.3, 0.55), (-0.35, 0.25), 0.005)
    z = np.array(hm.z)
    z[:, hm.y_nodes < -0.1] -= 0.02  # a step down under the right-hand wheels (right of +x travel is -y)
    hm = HeightMap(hm.x0, hm.y0, hm.spacing, z)
    c = centre_poses_for(ROVER, "rear-right", np.array([[0.0, -0.15], [0.2, -0.15]]))
    out = working_pass(hm, SOIL, ROVER, c, "rear-right", 0.3, 0.0, 0.1, relax=False)
    assert np.all(out.contact_z["front-right"] < out.contact_z["front-left"] - 0.015)
    assert np.all(out.loads["front-right"] > out.loads["front-left"])
    assert np.all(out.sinkage["front-right"] > out.sinkage["front-left"])
    assert sum(out.loads[p] for p in WHEEL_POSITIONS) == pytest.approx(np.full(2, ROVER.weight), rel=1e-12)


def test_wheel_poses_put_the_trenching_wheel_on_the_route():
    route = curved_route(n=21)
    c = centre_poses_for(ROVER, "rear-right", route)
    np.testing.assert_allclose(wheel_poses(ROVER, c)["rear-right"], route, atol=1e-12)
    fl = wheel_poses(ROVER, c)["front-left"]
    assert np.allclose(np.linalg.norm(fl - route, axis=1), math.hypot(ROVER.wheelbase, ROVER.track))


def test_bad_pass_input_names_the_field():
    hm = HeightMap.flat((0.0, 0.3), (-0.2, 0.2), 0.01)
    with pytest.raises(ParameterError, match="centre_poses columns"):
        working_pass(hm, SOIL, ROVER, np.zeros((3, 2)), "rear-right", 0.3, 0.0, 0.1)
    with pytest.raises(ParameterError, match="x = "):
        working_pass(hm, SOIL, ROVER, np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]), "rear-right", 0.3, 0.0, 0.1)
