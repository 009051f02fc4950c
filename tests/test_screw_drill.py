"""The screw drill (dynamics.screw.drill, .cavity) and the propulsive depth limit (dynamics.screw.depth_limit):
the cavity-expansion solution's own equations, the drill's trends, smooth against exact, derivatives against
finite differences, and the numbers of Table 5.5 / Fig. 5.6."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from dynamics.branching import EXACT, Ops
from dynamics.errors import ParameterError
from dynamics.params import DEG
from dynamics.presets import soil
from dynamics.screw import cavity
from dynamics.screw.depth_limit import depth_limit, required_mass, skin_friction
from dynamics.screw.drill import DRILL_OUTPUTS, drill_function, evaluate_drill
from dynamics.screw.params import CavitySoil
from dynamics.screw.presets import BORERS, borer, cavity_soil, drill_screw

SAND = cavity_soil("quartz-sand")
SSD = drill_screw("ssd")
SMOOTH = Ops.smooth(1.0)
DEPTHS = np.linspace(0.06, 1.0, 12)


def wall(soil_, z, xi, ops=EXACT):
    return float(cavity.wall_stress(soil_, z, xi, ops))


def radial(soil_, z, xi, r, ops=EXACT):
    return float(cavity.radial_stress(soil_, z, xi, 1.0, r, ops))


# -- presets: 5.4 and 5.5.3 -----------------------------------------------------------------------------
def test_presets_are_the_seeds():
    assert (SSD.length, 2 * SSD.cone_radius, 2 * SSD.flight_radius) == (0.05, 0.03, 0.05)
    assert SSD.slope_angle == pytest.approx(10 * DEG)
    assert SAND.friction_angle == pytest.approx(33 * DEG) and SAND.cohesion == 0
    assert SAND.weight_density == pytest.approx(1523 * 9.81)
    assert (SAND.at_rest_ratio, SAND.plastic_volume_change, SAND.poisson_ratio, SAND.youngs_modulus,
            SAND.wall_friction) == (0.5, 0.03, 0.4, 1.0e6, 0.5)


def test_a_wheel_soil_preset_is_a_cavity_soil_with_its_strength():
    lunar = cavity_soil("lunar")
    assert lunar.friction_angle == soil("lunar").friction_angle and lunar.cohesion == soil("lunar").cohesion
    assert lunar.weight_density == soil("lunar").weight_density and lunar.youngs_modulus == SAND.youngs_modulus


# -- the cylindrical cavity expansion: eqs. 5.27-5.44 --------------------------------------------------
COHESIVE = SAND.replace(cohesion=500.0)


@pytest.mark.parametrize("s", [SAND, COHESIVE], ids=["sand", "cohesive"])
def test_cross_section_balance_holds_with_the_plastic_radius_of_eq_5_41(s):
    """Eqs. 5.34-5.38: R_p^2 - r_p^2 = (R_e^2 - R_p^2) Delta + R_e^2 - (R_e - C3 R_e)^2 with R_e from eq. 5.41."""
    for z in (0.1, 0.5, 2.0):
        for xi in (0.3, 0.7, 0.95):
            re2 = float(cavity.plastic_radius_ratio(s, z, xi))  # R_p = 1
            c3 = float(cavity.elastic_strain(s, z))
            re = math.sqrt(re2)
            lhs = 1 - xi * xi
            rhs = (re2 - 1) * s.plastic_volume_change + re2 - (re - c3 * re) ** 2
            assert lhs == pytest.approx(rhs, rel=1e-12)


@pytest.mark.parametrize("s", [SAND, COHESIVE], ids=["sand", "cohesive"])
def test_plastic_zone_is_in_equilibrium_on_the_yield_surface(s):
    """Eqs. 5.27-5.28: with sigma_psi from the Mohr-Coulomb criterion, d sigma_r / dr + (sigma_r - sigma_psi) / r = 0."""
    phi, c = s.friction_angle, s.cohesion
    z, xi = 0.4, 0.6
    re = math.sqrt(float(cavity.plastic_radius_ratio(s, z, xi)))
    for r in np.linspace(1.05, 0.95 * re, 5):
        h = 1e-6
        sr = radial(s, z, xi, r)
        dsr = (radial(s, z, xi, r + h) - radial(s, z, xi, r - h)) / (2 * h)
        spsi = (sr * (1 - math.sin(phi)) - 2 * c * math.cos(phi)) / (1 + math.sin(phi))
        assert dsr + (sr - spsi) / r == pytest.approx(0.0, abs=1e-6 * sr)


@pytest.mark.parametrize("s", [SAND, COHESIVE], ids=["sand", "cohesive"])
def test_stress_is_continuous_at_the_elasto_plastic_boundary(s):
    """Eqs. 5.30, 5.32: at r = R_e both zones give K0 gamma z + (K0 gamma z + C cot phi) sin phi."""
    z, xi = 0.4, 0.6
    re = math.sqrt(float(cavity.plastic_radius_ratio(s, z, xi)))
    p0 = s.at_rest_ratio * s.weight_density * z
    expected = p0 + (p0 + s.cohesion / math.tan(s.friction_angle)) * math.sin(s.friction_angle)
    assert radial(s, z, xi, re * (1 - 1e-9)) == pytest.approx(expected, rel=1e-6)
    assert radial(s, z, xi, re * (1 + 1e-9)) == pytest.approx(expected, rel=1e-6)
    assert radial(s, z, xi, 1e3 * re) == pytest.approx(p0, rel=1e-5)  # the at-rest pressure far away


def test_wall_stress_is_continuous_where_the_plastic_zone_vanishes_and_at_rest_without_expansion():
    """Eq. 5.42: the plastic zone exists for xi < |C3 - 1|; beyond, the elastic expansion meets it, and an
    unexpanded cavity (xi = 1, the cylinder of a cylindrical screw) keeps the at-rest pressure K0 gamma z."""
    z = 0.4
    c3 = float(cavity.elastic_strain(SAND, z))
    edge = 1 - c3
    # a kink (the two slopes differ), no jump: 1e-10 either side of the edge the stresses agree to 1e-3 Pa
    assert abs(wall(SAND, z, edge * (1 - 1e-10)) - wall(SAND, z, edge * (1 + 1e-10))) < 1e-3
    assert wall(SAND, z, 1.0) == pytest.approx(SAND.at_rest_ratio * SAND.weight_density * z, rel=1e-12)
    xi = np.linspace(0.2, 1.0, 41)
    values = np.array([wall(SAND, z, x) for x in xi])
    assert np.all(np.diff(values) < 0)  # a larger expansion, a larger pressure


def test_wall_stress_is_eq_5_43():
    z, xi = 0.3, 0.5
    s = COHESIVE
    phi, ccot = s.friction_angle, s.cohesion / math.tan(s.friction_angle)
    p0 = s.at_rest_ratio * s.weight_density * z
    c3 = (1 + s.poisson_ratio) / s.youngs_modulus * (p0 + ccot) * math.sin(phi)
    ratio = (1 + s.plastic_volume_change - xi ** 2) / (1 + s.plastic_volume_change - (c3 - 1) ** 2)
    expected = (p0 + ccot) * (1 + math.sin(phi)) * ratio ** (math.sin(phi) / (1 + math.sin(phi))) - ccot
    assert wall(s, z, xi) == pytest.approx(expected, rel=1e-12)


# -- the drill: 5.5.1 ---------------------------------------------------------------------------------
def nominal(depth=DEPTHS, **kw):
    args = dict(depth=depth, rotation_speed=1.0, penetration_speed=0.005)
    args.update(kw)
    return evaluate_drill(SAND, SSD, **args)


def test_torque_rises_with_depth():
    """5.5: 'the model enables to calculate required torque of the screw with depth': more soil above, more
    pressure, more torque; the net thrust turns resisting as the overburden's friction grows."""
    out = nominal()
    assert np.all(np.diff(out["torque"]) > 0) and np.all(out["torque"] > 0)
    assert np.all(np.diff(out["thrust"]) < 0)
    np.testing.assert_allclose(out["power"], 2 * math.pi * out["torque"], rtol=1e-12)


def test_a_screw_above_the_ground_meets_no_soil():
    out = nominal(depth=np.array([1e-4, 0.005]))
    assert np.all(np.abs(out["torque"]) < 1e-6) and np.all(np.abs(out["thrust"]) < 1e-4)


def test_the_torque_depends_on_the_kinematics_only_through_the_advance_per_revolution():
    """Eqs. 5.12-5.40 see v_z and f only as v_z / f."""
    a = nominal(rotation_speed=1.0, penetration_speed=0.005)
    b = nominal(rotation_speed=3.0, penetration_speed=0.015)
    np.testing.assert_allclose(a["torque"], b["torque"], rtol=1e-12)
    np.testing.assert_allclose(b["power"], 3 * a["power"], rtol=1e-12)


@pytest.mark.slow  # jacobians / sweeps of compiled screw models, over a second
@pytest.mark.parametrize("field, low, high", [
    ("friction_angle", 28 * DEG, 38 * DEG), ("at_rest_ratio", 0.4, 0.6), ("wall_friction", 0.3, 0.7),
    ("youngs_modulus", 0.5e6, 2.0e6), ("plastic_volume_change", 0.01, 0.1),
])
def test_parametric_trends_of_the_figure(field, low, high):
    """The parametric analysis of 5.5.3 (scripts/plot_screw.py --only drill-parametric): the direction each
    parameter moves the torque at 0.5 m. Stiffer, more frictional soil at rest under more lateral pressure needs
    more torque; a plastic zone that gives more volume (Delta) needs less."""
    lo, hi = (float(evaluate_drill(SAND.replace(**{field: v}), SSD, depth=0.5, rotation_speed=1.0,
                                   penetration_speed=0.005)["torque"]) for v in (low, high))
    assert (hi < lo) if field == "plastic_volume_change" else (hi > lo)


def test_smooth_matches_exact():
    grid = dict(depth=np.array([0.03, 0.08, 0.3, 0.9]), rotation_speed=1.0, penetration_speed=0.005)
    ex = evaluate_drill(SAND, SSD, **grid)
    sm = evaluate_drill(SAND, SSD, ops=SMOOTH, **grid)
    for k in DRILL_OUTPUTS:
        np.testing.assert_allclose(sm[k], ex[k], rtol=0.01, atol=1e-3, err_msg=k)


def _jacobian_check(f, x0, rtol):
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(*f(x[0], x[1], x[2]))
    jac, val = ca.Function("j", [x], [ca.jacobian(y, x)]), ca.Function("v", [x], [y])
    x0 = np.asarray(x0, dtype=float)
    analytic = np.array(jac(x0))
    h = 1e-6 * np.maximum(np.abs(x0), 1e-3)
    fd = np.column_stack([(np.array(val(x0 + h[i] * np.eye(3)[i])) - np.array(val(x0 - h[i] * np.eye(3)[i]))).ravel()
                          / (2 * h[i]) for i in range(3)])
    assert np.all(np.isfinite(analytic))
    np.testing.assert_allclose(analytic, fd, rtol=rtol, atol=rtol * np.abs(fd).max())


@pytest.mark.slow  # jacobians / sweeps of compiled screw models, over a second
def test_derivatives_match_finite_differences():
    """Smooth variant where the screw crosses the surface (h near L = 0.05 m) and deep; exact deep."""
    for x0 in ((0.03, 1.0, 0.005), (0.05, 1.0, 0.005), (0.4, 2.0, 0.004)):
        _jacobian_check(drill_function(SAND, SSD, ops=SMOOTH), x0, 1e-4)
    _jacobian_check(drill_function(SAND, SSD), (0.4, 2.0, 0.004), 1e-4)


@pytest.mark.parametrize("kw, field", [
    (dict(depth=-0.1), "depth"), (dict(depth=20.0), "depth"), (dict(rotation_speed=0.0), "rotation_speed"),
    (dict(penetration_speed=2.0), "penetration_speed"), (dict(depth=np.nan), "depth"),
])
def test_states_are_validated(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field} = .* allowed"):
        nominal(**kw)


@pytest.mark.parametrize("kw, field", [
    (dict(poisson_ratio=0.5), "soil.poisson_ratio"), (dict(youngs_modulus=10.0), "soil.youngs_modulus"),
    (dict(friction_angle=0.0), "soil.friction_angle"), (dict(at_rest_ratio=0.0), "soil.at_rest_ratio"),
])
def test_soil_parameters_are_validated(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field} = .* allowed"):
        SAND.replace(**kw)


def test_screw_parameters_are_validated():
    with pytest.raises(ParameterError, match=r"^screw.flight_radius = .* allowed .*screw.cone_radius"):
        SSD.replace(flight_radius=0.01)


# -- the depth limit: 5.3, eqs. 5.1-5.2, Table 5.5, Fig. 5.6 -------------------------------------------
BORING, EXPLORER = borer("boring-drill"), borer("subsurface-explorer")


def test_table_5_5():
    assert sorted(BORERS) == ["boring-drill", "subsurface-explorer"]
    assert (BORING.radius, BORING.length, BORING.gravity, BORING.density) == (0.05, None, 9.81, 1600.0)
    assert (EXPLORER.radius, EXPLORER.length, EXPLORER.gravity, EXPLORER.density) == (0.05, 0.3, 9.81, 1600.0)


def test_eq_5_2_cases_and_their_continuity():
    h = np.linspace(0.0, 1.0, 101)
    explorer = np.array([float(skin_friction(EXPLORER, x, 0.4)) for x in h])
    boring = np.array([float(skin_friction(BORING, x, 0.4)) for x in h])
    k = math.pi * 0.05 * 0.4 * 1600 * 9.81
    np.testing.assert_allclose(boring, k * h ** 2, rtol=1e-12)
    np.testing.assert_allclose(explorer[h <= 0.3], k * h[h <= 0.3] ** 2, rtol=1e-12)
    np.testing.assert_allclose(explorer[h > 0.3], k * (2 * h[h > 0.3] * 0.3 - 0.09), rtol=1e-12)
    assert np.all(explorer[h > 0.3] < boring[h > 0.3])  # 'the subsurface explorer performs much better'


def test_fig_5_6_numbers():
    """Fig. 5.6 at 1 m, mu K_P = 0.8: 201 kg for the boring drill (axis to 240 kg) and 103 kg for the explorer
    (axis to 120 kg); 'to reach 1 meter ... even the subsurface explorer needs larger propulsive force'."""
    assert float(required_mass(BORING, 1.0, 0.8)) == pytest.approx(math.pi * 0.05 * 0.8 * 1600, rel=1e-12)
    assert float(required_mass(BORING, 1.0, 0.8)) == pytest.approx(201.06, abs=0.01) and 201.06 < 240
    assert float(required_mass(EXPLORER, 1.0, 0.8)) == pytest.approx(102.54, abs=0.01) and 102.54 < 120
    assert float(required_mass(EXPLORER, 1.0, 0.2)) > 20


def test_the_required_mass_does_not_depend_on_gravity():
    """5.3: 'these simulation results do not depend on gravitational environments'."""
    moon = EXPLORER.replace(gravity=1.62)
    for h in (0.2, 0.7):
        assert float(required_mass(moon, h, 0.6)) == pytest.approx(float(required_mass(EXPLORER, h, 0.6)), rel=1e-12)


def test_depth_limit_inverts_the_skin_friction():
    for b in (BORING, EXPLORER):
        for m in (5.0, 30.0, 150.0):
            h = depth_limit(b, m, 0.5)
            assert float(required_mass(b, h, 0.5)) == pytest.approx(m, rel=1e-12)


def test_smooth_skin_friction_is_close_and_differentiable():
    h = ca.SX.sym("h")
    f = ca.Function("f", [h], [skin_friction(EXPLORER, h, 0.4, SMOOTH), ca.jacobian(skin_friction(EXPLORER, h, 0.4,
                                                                                                       SMOOTH), h)])
    for x in (0.1, 0.3, 0.8):
        value, slope = (float(v) for v in f(x))
        assert value == pytest.approx(float(skin_friction(EXPLORER, x, 0.4)), rel=1e-3, abs=0.05)
        fd = (float(f(x + 1e-7)[0]) - float(f(x - 1e-7)[0])) / 2e-7
        assert slope == pytest.approx(fd, rel=1e-5)


def test_cavity_soil_from_a_soil_preset_names_bad_fields():
    with pytest.raises(ParameterError, match="^soil.poisson_ratio"):
        CavitySoil.from_soil(soil("lunar"), poisson_ratio=0.6)
