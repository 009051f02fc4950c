"""The Screw Drive Rover's traction (dynamics.screw.rover): the dissertation's stated trends, limits, symmetries,
smooth against exact, and the smooth variant's derivatives against finite differences.

Each trend test names the figure or sentence of Nagaoka (2011) it checks (docs/screw.md lists them).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from dynamics.branching import EXACT, Ops
from dynamics.errors import InputError, ParameterError
from dynamics.params import DEG
from dynamics.presets import soil
from dynamics.screw import conventional, synthetic
from dynamics.screw.comparison import vehicle_drawbar_pulls, vehicle_loads
from dynamics.screw.geometry import (
    ellipse_radius, profile_angle, shearing_distance, shearing_factor, unit_contact,
)
from dynamics.screw.params import ScrewUnit
from dynamics.screw.presets import SCREW_UNITS, screw_unit
from dynamics.screw import quadrature
from dynamics.screw.rover import (
    MODELS, SCREW_OUTPUTS, evaluate_screw, front_bulldozing, screw_function, screw_unit_state,
)

LUNAR = soil("lunar")
UNIT = screw_unit("nagaoka-eta16")
SLIPS = np.linspace(0.0, 1.0, 11)
SMOOTH = Ops.smooth(1.0)


def fig_3_20_soil(c4: float = 0.03):
    """Table 3.4's lunar soil with the slip-sinkage coefficient c4 of Fig. 3.20."""
    return LUNAR.replace(slip_sinkage=c4)


def drawbar(unit, soil_, sinkage=0.01, slip=SLIPS, **kw):
    return evaluate_screw(soil_, unit, sinkage=sinkage, slip=slip, **kw)["Fx"]


# -- geometry: eqs. 3.23, 3.30, 3.31 and Fig. 3.19 ---------------------------------------------------
def test_presets_are_table_3_4():
    assert sorted(SCREW_UNITS) == ["nagaoka-eta16", "nagaoka-eta30", "nagaoka-eta5"]
    for eta in (5, 16, 30):
        u = SCREW_UNITS[f"nagaoka-eta{eta}"]
        assert u.slope_angle == pytest.approx(eta * DEG)
        assert (u.cylinder_radius, u.flight_radius, u.rear_angle_ratio) == (0.035, 0.05, 0.2)


def test_the_shearing_factor_changes_sign_at_45_deg():
    """Eq. 3.30: 'The positive f_s obviously appears at 45 deg <= eta <= 90 deg'."""
    for eta in (1, 5, 16, 30, 44.9):
        assert shearing_factor(UNIT.replace(slope_angle=eta * DEG)) < 0, eta
    for eta in (45, 45.1, 60, 89):
        assert shearing_factor(UNIT.replace(slope_angle=eta * DEG)) >= -1e-12, eta


def test_effective_shearing_distance_is_continuous_and_within_fig_3_16():
    """Eq. 3.31 and Fig. 3.16(b): d_s / pi (R0 + r0) is continuous at 45 deg (both branches 1 / (2 cos 45 deg))
    and grows with eta, from 0 toward the figure's top of 4 near 83 deg."""
    scale = math.pi * (UNIT.flight_radius + UNIT.cylinder_radius)
    ds = lambda eta: shearing_distance(UNIT.replace(slope_angle=eta * DEG)) / scale  # noqa: E731
    assert ds(45 - 1e-9) == pytest.approx(ds(45), rel=1e-7) == pytest.approx(1 / (2 * math.cos(math.pi / 4)))
    grid = np.linspace(1, 89, 177)
    values = np.array([ds(e) for e in grid])
    assert np.all(np.diff(values) > 0) and values[0] < 0.01
    assert ds(82) < 4 < ds(84)


def test_ellipse_radius_and_profile_angle():
    """Eq. 3.23 with gamma_E = 90 deg - eta: R_E(0) = R0, R_E(90 deg) = R0 / sin(eta); tan xi = sin(eta) tan theta."""
    for eta in (5, 16, 30, 60):
        u = UNIT.replace(slope_angle=eta * DEG)
        assert float(ellipse_radius(u, 0.0)) == pytest.approx(u.flight_radius)
        assert float(ellipse_radius(u, math.pi / 2)) == pytest.approx(u.flight_radius / math.sin(eta * DEG))
        assert float(profile_angle(u, 0.7)) == pytest.approx(math.atan(math.sin(eta * DEG) * math.tan(0.7)))


def test_elliptic_surface_angle_components_favour_traction_more_at_small_eta():
    """Fig. 3.19 / 3.4.3: 'cos xi > cos theta_s' and the elliptic surface's advantage is larger with smaller eta
    (the seed also prints '-sin xi < -sin theta_s'; with xi < theta_s it is the other way, docs/screw.md)."""
    theta = np.radians(np.linspace(5, 85, 17))
    gaps = []
    for eta in (15, 30, 45, 60):
        xi = np.array([float(profile_angle(UNIT.replace(slope_angle=eta * DEG), t)) for t in theta])
        assert np.all(np.cos(xi) > np.cos(theta)) and np.all(-np.sin(xi) > -np.sin(theta))
        gaps.append(np.mean(np.cos(xi) - np.cos(theta)))
    assert np.all(np.diff(gaps) < 0)


def test_rim_slip_is_wong_reece_for_a_round_rim():
    """The reading of eq. 3.28: j along the elliptic rim; for eta -> 90 deg (a circle) the wheel's
    R0 [(theta_1 - theta) - q (sin theta_1 - sin theta)]."""
    u = UNIT.replace(slope_angle=89.0 * DEG)
    c = unit_contact(LUNAR, u, 0.02, 0.3, EXACT)
    t1 = float(c.theta_1)
    for theta in (-0.3, 0.0, 0.4, 0.9 * t1):
        for q in (0.0, 0.5, 1.0):
            j = float(conventional.displacement(u, c, theta, q))
            wheel = u.flight_radius * ((t1 - theta) - q * (math.sin(t1) - math.sin(theta)))
            assert j == pytest.approx(wheel, rel=2e-4, abs=1e-7)


# -- bulldozing: eqs. 3.32-3.33, Fig. 3.18 ---------------------------------------------------------
@pytest.mark.parametrize("name", ["lunar", "dry-sand"])
def test_front_bulldozing_grows_with_bulldozing_depth(name):
    """Fig. 3.18: F_Bx against h_B for dry sand and the lunar soil, alpha = 0: rising (up to 0.05 m; beyond, the
    cohesion term of dry sand fades as the face turns flat, docs/screw.md), F_By = 0, and next to nothing while
    the cylinder is above the surface (h <= R0 - r0)."""
    s = soil(name)
    depth_offset = UNIT.flight_radius - UNIT.cylinder_radius
    hb = np.linspace(0.002, 0.05, 30)
    fx = np.array([float(front_bulldozing(s, UNIT, depth_offset + h, 0.0, EXACT)[0]) for h in hb])
    assert np.all(np.diff(fx) > 0)
    assert float(front_bulldozing(s, UNIT, 0.06, 0.0, EXACT)[1]) == 0.0
    assert 0 <= float(front_bulldozing(s, UNIT, 0.9 * depth_offset, 0.0, EXACT)[2]) < 1e-6


def test_front_bulldozing_acts_against_the_travel():
    """Eq. 3.33 over Theta in [alpha, pi + alpha]: the resultant 2 r0 B against the direction of travel."""
    bx, by, b = (float(v) for v in front_bulldozing(LUNAR, UNIT, 0.03, 10 * DEG, EXACT))
    assert math.hypot(bx, by) == pytest.approx(b)
    assert math.atan2(by, bx) == pytest.approx(10 * DEG)  # travel turned left: pushed back and to the right


# -- Fig. 3.20: drawbar pull against slip -----------------------------------------------------------
def test_fig_3_20a_drawbar_pull_rises_with_slip_and_smaller_eta_pulls_more():
    """3.4.4: 'F_x increases with an increase in s_x in most situations' and 'smaller eta works to exert the
    drawbar pull' (c3 = 0.2, c4 = 0.03, h0 = 0.01 m)."""
    fx = {eta: drawbar(screw_unit(f"nagaoka-eta{eta}"), fig_3_20_soil()) for eta in (5, 16, 30)}
    for eta in (5, 16):
        assert np.all(np.diff(fx[eta]) > 0), eta
    assert np.all(np.diff(fx[30][SLIPS <= 0.8]) > 0)  # 'most situations': eta = 30 deg levels off beyond
    assert np.all(fx[5][1:] > fx[16][1:]) and np.all(fx[16][1:] > fx[30][1:])


def test_fig_3_20b_a_larger_exit_angle_gives_more_drawbar_pull():
    """3.4.4: 'an increase of the exit angle theta'_sr introduces larger F_x' (c4 = 0.03, eta = 16 deg)."""
    fx = [drawbar(UNIT.replace(rear_angle_ratio=c3), fig_3_20_soil()) for c3 in (0.2, 0.5, 0.8)]
    assert np.all(fx[1][1:] > fx[0][1:]) and np.all(fx[2][1:] > fx[1][1:])


def test_fig_3_20c_more_slip_sinkage_gives_more_drawbar_pull():
    """3.4.4: the sinkage h = h0 + c4 s 'exerts an effect on F_x' (c3 = 0.2, eta = 16 deg): larger c4, larger F_x
    at every slip, and the same at s = 0."""
    fx = [drawbar(UNIT, fig_3_20_soil(c4)) for c4 in (0.01, 0.02, 0.03)]
    assert fx[0][0] == pytest.approx(fx[2][0], rel=1e-12)
    assert np.all(fx[1][1:] > fx[0][1:]) and np.all(fx[2][1:] > fx[1][1:])


def test_fig_3_21_screw_rover_against_wheeled_and_tracked_vehicles():
    """3.4.4 (h = 0.03 m, c3 = 0.8, c4 = 0): 'the wheeled vehicle exerts negative drawbar pull at any slips',
    the rover does better, and 'the tracked vehicle provided better tractive performance than the proposed rover'."""
    out = vehicle_drawbar_pulls(LUNAR, UNIT.replace(rear_angle_ratio=0.8), 0.03, SLIPS)
    assert np.all(out["wheeled"] < 0)
    assert np.all(out["screw"] > out["wheeled"]) and np.all(out["screw"] > 0)
    assert np.all(out["tracked"][SLIPS >= 0.1] > out["screw"][SLIPS >= 0.1])


# -- the synthetic model: section 3.5, Fig. 3.23 ----------------------------------------------------
FIG_3_23 = UNIT.replace(rear_angle_ratio=1.0, transport_factor=0.1)


def test_fig_3_23a_synthetic_drawbar_pull_is_proportional_to_slip():
    """3.5.3: 'the drawbar pull is proportional to the slip under constant sinkage' (c3 = 1, c4 = 0, c5 = 0.1,
    h0 = 0.03 m, one unit): zero at s = 0 (bar the front's bulldozing), and F_x / s spreads by under 30 % of its
    mean over (0, 1]."""
    fixed = LUNAR.replace(slip_sinkage=0.0)
    out = evaluate_screw(fixed, FIG_3_23, sinkage=0.03, slip=SLIPS, model="synthetic", single=True)
    traction = out["Fx"] + out["bulldozing"]
    assert traction[0] == pytest.approx(0.0, abs=1e-12)
    ratio = traction[1:] / SLIPS[1:]
    assert np.all(np.diff(traction) > 0) and np.ptp(ratio) < 0.3 * ratio.mean()


def test_fig_3_23b_synthetic_rover_pulls_where_the_wheeled_vehicle_cannot():
    """3.5.3: 'While the wheeled vehicle does not exert positive traction with any slips, the Screw Drive Rover
    model can exert positive traction'."""
    out = vehicle_drawbar_pulls(LUNAR, FIG_3_23, 0.03, SLIPS, model="synthetic")
    assert np.all(out["wheeled"] < 0) and np.all(out["screw"][SLIPS >= 0.1] > 0)


def test_synthetic_drawbar_pull_is_the_outside_soils_axial_shear_whatever_the_friction():
    """Eqs. 3.44-3.47 with F0 = mu N: the axial force is n_t int F3 sin(alpha3): mu and K0 cancel (torque does not)."""
    fixed = LUNAR.replace(slip_sinkage=0.0)
    base = evaluate_screw(fixed, FIG_3_23, sinkage=0.03, slip=SLIPS, model="synthetic", single=True)
    other = evaluate_screw(fixed, FIG_3_23.replace(wall_friction=1.0, lateral_pressure_ratio=1.5), sinkage=0.03,
                           slip=SLIPS, model="synthetic", single=True)
    np.testing.assert_allclose(other["Fx"], base["Fx"], rtol=1e-9, atol=1e-12)
    assert np.all(other["torque"] > 1.5 * base["torque"])
    c = unit_contact(fixed, FIG_3_23, 0.03, 0.5, EXACT)

    def axial_shear(theta, rear):
        f = synthetic.block_forces(fixed, FIG_3_23, c, theta, 0.5, 0.0, 1, EXACT, rear=rear)
        return f["F3"] * ca.sin(f["alpha3"])

    direct = quadrature.over_contact(axial_shear, c)
    axial = float(synthetic.synthetic_forces(fixed, FIG_3_23, c, 0.5, 0.0, 1, EXACT)["axial"])
    assert axial == pytest.approx(FIG_3_23.length / FIG_3_23.pitch * float(direct), rel=1e-9)


def test_synthetic_model_refuses_a_self_locking_flight():
    with pytest.raises(ParameterError, match=r"unit.slope_angle .* atan\(1 / unit.wall_friction\)"):
        evaluate_screw(LUNAR, UNIT.replace(slope_angle=70 * DEG, wall_friction=0.5), sinkage=0.01, slip=0.3,
                       model="synthetic")


# -- symmetries of the dual-unit rover (Fig. 4.6's slip angle) --------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_rover_lateral_forces_cancel_straight_and_mirror_with_the_slip_angle(model):
    s = fig_3_20_soil()
    kw = dict(sinkage=0.012, slip=np.array([0.0, 0.3, 0.7]), model=model)
    straight = evaluate_screw(s, UNIT, slip_angle=0.0, **kw)
    assert np.all(np.abs(straight["Fy"]) < 1e-9)
    plus = evaluate_screw(s, UNIT, slip_angle=10 * DEG, **kw)
    minus = evaluate_screw(s, UNIT, slip_angle=-10 * DEG, **kw)
    np.testing.assert_allclose(minus["Fy"], -plus["Fy"], rtol=1e-9, atol=1e-12)
    for k in ("Fx", "Fz", "torque", "bulldozing", "sinkage"):
        np.testing.assert_allclose(minus[k], plus[k], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_a_left_handed_unit_is_the_mirror_image_of_a_right_handed_one(model):
    s = fig_3_20_soil()
    for alpha in (-10 * DEG, 0.0, 10 * DEG):
        right = screw_unit_state(s, UNIT, 0.012, 0.4, alpha, handedness=1, model=model)
        left = screw_unit_state(s, UNIT, 0.012, 0.4, -alpha, handedness=-1, model=model)
        assert float(left["Fy"]) == pytest.approx(-float(right["Fy"]), rel=1e-9)
        assert float(left["Fx"]) == pytest.approx(float(right["Fx"]), rel=1e-9)


def test_sideways_travel_is_resisted():
    """Travel turned left (alpha > 0): the rover's lateral force points right, against the travel."""
    for model in MODELS:
        out = evaluate_screw(fig_3_20_soil(), UNIT, sinkage=0.012, slip=np.array([0.3, 0.7]), slip_angle=10 * DEG,
                             model=model)
        assert np.all(out["Fy"] > 0), model


# -- variants, derivatives, quadrature --------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_smooth_matches_exact(model):
    s = fig_3_20_soil()
    grid = dict(sinkage=np.array([[0.008], [0.02]]), slip=np.array([0.1, 0.4, 0.9]), slip_angle=5 * DEG)
    ex = evaluate_screw(s, UNIT, model=model, **grid)
    sm = evaluate_screw(s, UNIT, model=model, ops=SMOOTH, **grid)
    for k in SCREW_OUTPUTS:
        np.testing.assert_allclose(sm[k], ex[k], rtol=0.01, atol=0.02, err_msg=k)


def _jacobian_check(f: ca.Function, x0, rtol: float) -> None:
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(*f(x[0], x[1], x[2]))
    jac, val = ca.Function("j", [x], [ca.jacobian(y, x)]), ca.Function("v", [x], [y])
    x0 = np.asarray(x0, dtype=float)
    analytic = np.array(jac(x0))
    h = 1e-6 * np.maximum(np.abs(x0), 1e-2)
    fd = np.column_stack([(np.array(val(x0 + h[i] * np.eye(3)[i])) - np.array(val(x0 - h[i] * np.eye(3)[i]))).ravel()
                          / (2 * h[i]) for i in range(3)])
    assert np.all(np.isfinite(analytic))
    np.testing.assert_allclose(analytic, fd, rtol=rtol, atol=rtol * np.abs(fd).max())


@pytest.mark.slow  # jacobians / sweeps of compiled screw models, over a second
@pytest.mark.parametrize("model", MODELS)
def test_derivatives_match_finite_differences(model):
    """Smooth variant at the branch points (s = 0, alpha = 0, the front cap reaching the surface at
    h = R0 - r0 = 15 mm) and elsewhere; exact at generic points."""
    s = fig_3_20_soil()
    smooth = screw_function(s, UNIT, model=model, ops=SMOOTH)
    for x0 in ((0.01, 0.0, 0.0), (0.015, 0.0, 0.1), (0.012, 0.5, 0.0), (0.02, 0.8, -0.15)):
        _jacobian_check(smooth, x0, 1e-4)
    exact = screw_function(s, UNIT, model=model)
    for x0 in ((0.02, 0.3, 0.1), (0.025, 0.7, -0.05)):
        _jacobian_check(exact, x0, 1e-4)


@pytest.mark.parametrize("model", MODELS)
def test_quadrature_is_converged(model, monkeypatch):
    """The default node count against four times as many: within 0.2 % on every output."""
    s = fig_3_20_soil()
    args = (s, UNIT, 0.012, 0.4, 5 * DEG)
    coarse = {k: float(v) for k, v in screw_unit_state(*args, model=model).items()}
    monkeypatch.setattr(quadrature, "CONTACT_NODES", 4 * quadrature.CONTACT_NODES)
    fine = {k: float(v) for k, v in screw_unit_state(*args, model=model).items()}
    for k in SCREW_OUTPUTS:
        assert coarse[k] == pytest.approx(fine[k], rel=2e-3, abs=1e-6), k


# -- parameters and states --------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    (dict(slope_angle=0.5 * DEG), "unit.slope_angle"),
    (dict(flight_radius=0.03), "unit.flight_radius"),
    (dict(rear_angle_ratio=1.5), "unit.rear_angle_ratio"),
    (dict(transport_factor=0.0), "unit.transport_factor"),
    (dict(length=-1.0), "unit.length"),
])
def test_unit_parameters_are_validated(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field} = .* allowed"):
        UNIT.replace(**kw)


@pytest.mark.parametrize("kw, field", [
    (dict(sinkage=0.01, slip=1.2), "slip"),
    (dict(sinkage=0.01, slip=-0.1), "slip"),
    (dict(sinkage=0.09, slip=0.0), "sinkage"),
    (dict(sinkage=0.08, slip=1.0), r"sinkage h0 \+ c4 s"),
    (dict(sinkage=0.01, slip=0.2, slip_angle=50 * DEG), "slip_angle"),
    (dict(sinkage=np.nan, slip=0.2), "sinkage"),
])
def test_states_are_validated(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field} = .* allowed"):
        evaluate_screw(fig_3_20_soil(), UNIT, **kw)


def test_unknown_model_is_an_input_error():
    with pytest.raises(InputError, match="model = 'fem' is unknown: allowed conventional, synthetic"):
        evaluate_screw(LUNAR, UNIT, sinkage=0.01, slip=0.2, model="fem")


def test_a_custom_unit_is_usable():
    unit = ScrewUnit(slope_angle=20 * DEG, cylinder_radius=0.02, flight_radius=0.04, length=0.3)
    out = evaluate_screw(fig_3_20_soil(0.02), unit, sinkage=0.01, slip=np.array([0.2, 0.8]))
    assert all(np.all(np.isfinite(v)) for v in out.values()) and out["Fx"][1] > out["Fx"][0]


def test_equal_sinkage_is_not_equal_load():
    """docs/screw.md, Fig. 3.21: at 0.03 m the tracks' flat plates carry more than the rover's round envelopes,
    and the rover's load is its Fz."""
    unit = UNIT.replace(rear_angle_ratio=0.8)
    loads = vehicle_loads(LUNAR, unit, 0.03)
    fz = evaluate_screw(LUNAR.replace(slip_sinkage=0.0), unit, sinkage=0.03, slip=0.0)["Fz"]
    assert loads["screw"] == pytest.approx(float(fz))
    assert loads["tracked"] > 2 * loads["screw"] > 0 and loads["wheeled"] > 0
