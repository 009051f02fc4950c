"""Height map and trench carving (dynamics.terrain): sampling, conservation, sides, errors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from dynamics.errors import ParameterError
from dynamics.params import DEG
from dynamics.presets import soil, wheel
from dynamics.terrain import HeightMap, apply_cross_section, evaluate_height
from dynamics.trench import evaluate_trench, trench_profile

SOIL, WHEEL = soil("icra2019"), wheel("k10-mini")
H0, S, BETA = 0.015, 0.5, 45 * DEG  # Table I wheel, an asymmetric flat-bottomed trench
H = 1e-3  # map spacing [m]
Y_GRID = np.linspace(-0.1, 0.1, 801)  # lateral grid of the tabulated section [m]


@pytest.fixture(scope="module")
def section():
    """(TrenchProfile, (y_grid, dz)) for the test state, dz from dynamics.trench on Y_GRID."""
    # the carving is under test, not the reading: the paper reading's section here is asymmetric
    prof = trench_profile(SOIL, WHEEL, H0, S, BETA, trench_model="paper")
    dz = evaluate_trench(SOIL, WHEEL, sinkage=H0, slip_ratio=S, slip_angle=BETA, y_grid=Y_GRID,
                         trench_model="paper")["z"][0]
    return prof, (Y_GRID, dz)


def flat_map() -> HeightMap:
    return HeightMap.flat((0.0, 0.4), (-0.2, 0.2), H)


def test_straight_pass_conserves_volume_and_has_the_profile_depth(section):
    prof, table = section
    hm = flat_map()
    path = np.array([[0.05, 0.0], [0.35, 0.0]])
    dz = apply_cross_section(hm, path, table).z - hm.z
    length = 0.3 + H  # the node columns at both end stations are carved
    removed = -dz[dz < 0].sum() * H * H
    y_fine = np.linspace(prof.y[0], prof.y[-1], 200001)  # resolves the zero crossings to 1 um
    removed_area = -np.trapezoid(np.minimum(np.interp(y_fine, prof.y, prof.z), 0), y_fine)
    assert abs(prof.net_area) < 1e-12  # the trench model moves soil, it creates none
    assert removed == pytest.approx(removed_area * length, rel=5e-3)
    assert abs(dz.sum() * H * H - prof.net_area * length) < 2e-3 * removed
    assert dz.min() == pytest.approx(-prof.depth, abs=1e-9)
    assert dz.max() == pytest.approx(max(prof.pile_left, prof.pile_right), abs=1e-4)
    assert np.all(dz[hm.x_nodes < 0.05 - H / 2] == 0) and np.all(dz[hm.x_nodes > 0.35 + H / 2] == 0)


@pytest.mark.parametrize("u", [(1, 0), (-1, 0), (0, 1), (0, -1), (0.6, 0.8)])
def test_section_lies_right_of_travel(section, u):
    """Right of travel is (u_y, -u_x): the section sampled across the path's middle is the profile."""
    prof, table = section
    u = np.array(u, float)
    hm = HeightMap.flat((-0.2, 0.2), (-0.2, 0.2), H)
    carved = apply_cross_section(hm, np.array([-0.1 * u, 0.1 * u]), table)
    right = np.array([u[1], -u[0]])
    d = np.linspace(-0.095, 0.095, 381)
    z = evaluate_height(carved, d * right[0], d * right[1])
    expect = np.interp(d, prof.y, prof.z)
    assert np.abs(z - expect).max() < 0.5 * H  # bilinear sampling across kinks of slope <= 0.6
    left_pile, right_pile = z[d < 0].max(), z[d > 0].max()
    assert left_pile == pytest.approx(prof.pile_left, abs=1e-3)
    assert right_pile == pytest.approx(prof.pile_right, abs=1e-3)
    assert abs(left_pile - right_pile) > 4e-3  # the test can tell the sides apart


def test_stations_interpolate_along_the_path(section):
    _, (y, dz) = section
    hm = flat_map()
    path = np.array([[0.1, 0.0], [0.3, 0.0]])
    tabulated = apply_cross_section(hm, path, (y, np.vstack([dz, 3 * dz])))
    fn = apply_cross_section(hm, path, lambda lat, arc: np.interp(lat, y, dz, 0, 0) * (1 + arc / 0.1))
    np.testing.assert_allclose(tabulated.z, fn.z, atol=1e-12)
    i_mid = int(np.argmin(np.abs(hm.x_nodes - 0.2)))
    np.testing.assert_allclose(tabulated.z[i_mid], 2 * np.interp(-hm.y_nodes, y, dz, 0, 0), atol=1e-12)


def test_bend_carves_both_legs_without_gaps(section):
    prof, table = section
    hm = HeightMap.flat((-0.05, 0.35), (-0.3, 0.1), H)
    carved = apply_cross_section(hm, np.array([[0.0, 0.0], [0.2, 0.0], [0.2, -0.2]]), table)
    # the path centre line is the trench bottom everywhere, through the corner too
    t = np.linspace(0.0, 1.0, 41)
    line = np.concatenate([np.column_stack([0.2 * t, 0 * t]), np.column_stack([0.2 + 0 * t, -0.2 * t])])
    z = evaluate_height(carved, line[:, 0], line[:, 1])
    np.testing.assert_allclose(z, -prof.depth, atol=1e-9)
    # outer side of the right turn (x > 0.2, y > 0, left of travel): the vertex's section, fanned
    for a in (20 * DEG, 45 * DEG, 70 * DEG):
        d = np.linspace(0.005, 0.08, 31)
        z = evaluate_height(carved, 0.2 + d * np.cos(a), d * np.sin(a))
        assert np.abs(z - np.interp(-d, prof.y, prof.z)).max() < 0.5 * H


def bilinear(x, y):
    return 0.3 - 0.7 * x + 1.1 * y + 2.3 * x * y


@pytest.fixture(scope="module")
def bilinear_map():
    xs, ys = -0.3 + 0.1 * np.arange(7), 1.0 + 0.1 * np.arange(5)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return HeightMap(-0.3, 1.0, 0.1, tuple(map(tuple, bilinear(X, Y))))


def test_sampling_is_exact_for_a_bilinear_surface(bilinear_map):
    rng = np.random.default_rng(1)
    (xl, xh), (yl, yh) = bilinear_map.bounds
    x, y = rng.uniform(xl, xh, 200), rng.uniform(yl, yh, 200)
    np.testing.assert_allclose(evaluate_height(bilinear_map, x, y), bilinear(x, y), atol=1e-13)
    assert bilinear_map.height(x[0], y[0]) == pytest.approx(bilinear(x[0], y[0]), abs=1e-13)
    assert bilinear_map.height(xh, yh) == pytest.approx(bilinear(xh, yh), abs=1e-13)  # upper corner is on the map
    # symbolic: the same expression in SX, with the bilinear gradient inside a cell
    xs, ys = ca.SX.sym("x"), ca.SX.sym("y")
    zs = bilinear_map.height(xs, ys)
    f = ca.Function("f", [xs, ys], [zs, ca.gradient(zs, ca.vertcat(xs, ys))])
    z, g = f(x[0], y[0])
    assert float(z) == pytest.approx(bilinear(x[0], y[0]), abs=1e-13)
    np.testing.assert_allclose(np.array(g).ravel(), [-0.7 + 2.3 * y[0], 1.1 + 2.3 * x[0]], atol=1e-12)


def test_random_map_is_c0_and_interpolates_its_nodes():
    rng = np.random.default_rng(2)
    hm = HeightMap(0.0, 0.0, 0.05, rng.normal(0.0, 0.01, (6, 4)))
    X, Y = np.meshgrid(hm.x_nodes, hm.y_nodes, indexing="ij")
    np.testing.assert_allclose(evaluate_height(hm, X, Y), hm.z, atol=1e-15)
    y = rng.uniform(0.0, 0.15, 20)
    for x_line in hm.x_nodes[1:-1]:  # across the kinks the surface is continuous
        jump = evaluate_height(hm, x_line + 1e-10, y) - evaluate_height(hm, x_line - 1e-10, y)
        assert np.abs(jump).max() < 1e-9


def test_map_is_read_only_and_independent_of_the_input():
    z = np.zeros((3, 3))
    hm = HeightMap(0.0, 0.0, 1.0, z)
    z[1, 1] = 5.0
    assert hm.height(1.0, 1.0) == 0.0
    with pytest.raises(ValueError):
        hm.z[0, 0] = 1.0


@pytest.mark.parametrize("call, field, allowed", [
    (lambda hm: hm.height(0.45, 0.0), "x", "[0, 0.4] m"),
    (lambda hm: evaluate_height(hm, [0.1, 0.2], [0.0, -0.3]), "y", "[-0.2, 0.2] m"),
    (lambda hm: evaluate_height(hm, [0.1, np.nan], 0.0), "x", "[0, 0.4] m"),
    (lambda hm: apply_cross_section(hm, [[0.1, 0.0], [0.5, 0.0]], lambda a, b: 0 * a), "x", "[0, 0.4] m"),
    (lambda hm: apply_cross_section(hm, [[0.1, 0.0], [0.1, 0.0]], lambda a, b: 0 * a),
     "path segment length", "(0, inf) m"),
    (lambda hm: HeightMap(0.0, 0.0, -1.0, hm.z), "spacing", "(0, inf) m"),
    (lambda hm: HeightMap(0.0, 0.0, 1.0, [[1.0, 2.0]]), "z.shape nx", "[2, inf)"),
])
def test_bad_input_is_a_one_line_error_naming_the_field(call, field, allowed):
    with pytest.raises(ParameterError) as err:
        call(flat_map())
    msg = str(err.value)
    assert err.value.field == field and msg.startswith(f"{field} = ") and allowed in msg and "\n" not in msg
