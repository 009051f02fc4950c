"""Rover statics, traction aggregation and rocker moment on hand-made wheel states."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynamics import presets, rover as rv
from dynamics.params import DEG, Rover

K10 = presets.rover("k10-mini")


def state(Fx=0.0, Fy=0.0, Fz=10.0, torque=0.0, bulldozing=0.0, sinkage=0.01, entry=0.6, exit_=0.0):
    return {"Fx": Fx, "Fy": Fy, "Fz": Fz, "torque": torque, "bulldozing": bulldozing,
            "sinkage": sinkage, "entry_angle": entry, "exit_angle": exit_}


def num(x) -> float:
    return float(ca.evalf(x)) if isinstance(x, (ca.SX, ca.MX, ca.DM)) else float(x)


def loaded_states(r: Rover, **kw):
    loads = rv.static_loads(r)
    return {p: state(Fz=loads[p], **kw) for p in rv.WHEEL_POSITIONS}


@settings(max_examples=30, deadline=None)
@given(cg=st.floats(-0.4, 0.4), mass=st.floats(1.0, 500.0))
def test_static_loads_carry_weight_with_pressure_centre_under_cg(cg, mass):
    r = K10.replace(mass=mass, cg_x=cg * K10.wheelbase)
    loads = rv.static_loads(r)
    assert sum(loads.values()) == pytest.approx(r.weight)
    moment = sum(rv.wheel_x(r, p) * n for p, n in loads.items())
    assert moment == pytest.approx(r.weight * r.cg_x, abs=1e-9)
    assert loads["front-left"] == loads["front-right"] and loads["rear-left"] == loads["rear-right"]


def test_k10_mini_carries_the_papers_ten_newtons_per_wheel():
    assert all(n == pytest.approx(10.0) for n in rv.static_loads(K10).values())


def test_positions_partners_and_driving_wheels():
    assert rv.rocker_partner("rear-left") == "front-left"
    assert rv.rocker_partner("front-right") == "rear-right"
    assert set(rv.driving_positions("rear-left")) == {"front-left", "front-right", "rear-right"}
    with pytest.raises(ValueError, match="allowed"):
        rv.side("middle")


@settings(max_examples=40, deadline=None)
@given(fx=st.floats(-5, 5), fy=st.floats(-5, 5), bull=st.floats(0, 3), beta=st.floats(-90, 90))
def test_rotation_into_travel_keeps_the_horizontal_force_magnitude(fx, fy, bull, beta):
    s = state(Fx=fx, Fy=fy, bulldozing=bull)
    b = beta * DEG
    ft, fl = num(rv.force_along_travel(s, b)), num(rv.lateral_force(s, b))
    assert math.hypot(ft, fl) == pytest.approx(math.hypot(fx - bull, fy), abs=1e-9)
    if beta == 0:
        assert ft == pytest.approx(fx - bull) and fl == pytest.approx(fy)


def test_a_wheel_turned_ninety_degrees_pushes_sideways_and_its_side_force_resists_travel():
    s = state(Fx=2.0, Fy=3.0, bulldozing=0.5)
    assert num(rv.force_along_travel(s, math.pi / 2)) == pytest.approx(-3.0)
    assert num(rv.lateral_force(s, math.pi / 2)) == pytest.approx(1.5)


def test_net_traction_is_the_sum_of_the_rotated_pulls():
    states = {p: state(Fx=1.0) for p in rv.WHEEL_POSITIONS}
    states["rear-left"] = state(Fx=-0.5, Fy=2.0, bulldozing=0.3)
    b = 40 * DEG
    expected = 3.0 + (-0.5 * math.cos(b) - 2.0 * math.sin(b) - 0.3 * math.cos(b))
    assert num(rv.net_traction(states, {"rear-left": b})) == pytest.approx(expected)
    f = rv.rover_forces(presets.soil("lunar"), K10, "rear-left", states, b)
    assert num(f["driving_pull"]) - num(f["trenching_resistance"]) == pytest.approx(expected)


def test_lateral_capacity_is_mohr_coulomb_on_the_contact_patch():
    soil = presets.soil("toyoura")
    s = state(Fz=10.0, entry=0.5, exit_=-0.1)
    area = K10.wheel.radius * K10.wheel.width * 0.6
    assert num(rv.lateral_capacity(soil, K10.wheel, s)) == pytest.approx(
        soil.cohesion * area + 10.0 * math.tan(soil.friction_angle))


def test_lateral_margin_shrinks_with_the_side_force_either_way():
    soil = presets.soil("toyoura")
    states = loaded_states(K10)
    base = num(rv.lateral_margin(soil, K10.wheel, states, {}, rv.driving_positions("rear-left")))
    for fy in (-2.0, 2.0):
        states["rear-left"] = state(Fz=10.0, Fy=fy)
        m = num(rv.lateral_margin(soil, K10.wheel, states, {}, rv.driving_positions("rear-left")))
        assert m == pytest.approx(base - 2.0)


def test_rocker_moment_vanishes_at_static_loads_without_horizontal_forces():
    r = K10.replace(cg_x=0.03, pivot_x=-0.02)
    for rocker in ("left", "right"):
        assert num(rv.rocker_moment(r, loaded_states(r), {}, rocker)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("position", ["front-left", "rear-left"])
def test_a_backward_force_below_the_pivot_pitches_the_front_down_whichever_wheel(position):
    # The mechanism of seed paper Sec. IV: the resistance acts below the pivot,
    # so its moment does not depend on whether the front or rear wheel feels it.
    states = loaded_states(K10)
    states[position] = dict(states[position], Fx=-2.0)
    m = num(rv.rocker_moment(K10, states, {}, "left"))
    axle = K10.wheel.radius - states[position]["sinkage"]
    assert m == pytest.approx(2.0 * (K10.pivot_height - axle))
    assert m > 0
    assert num(rv.rocker_moment(K10, states, {}, "right")) == pytest.approx(0.0, abs=1e-12)


def test_drive_torque_and_forward_pull_pitch_the_front_up():
    states = loaded_states(K10)
    states["rear-right"] = dict(states["rear-right"], torque=0.1)
    assert num(rv.rocker_moment(K10, states, {}, "right")) == pytest.approx(-0.1)
    states["rear-right"] = dict(states["rear-right"], torque=0.0, Fx=1.0)
    assert num(rv.rocker_moment(K10, states, {}, "right")) < 0


def test_bulldozing_acts_below_the_surface():
    states = loaded_states(K10)
    states["front-left"] = dict(states["front-left"], bulldozing=1.0, sinkage=0.015)
    m = num(rv.rocker_moment(K10, states, {}, "left"))
    assert m == pytest.approx(K10.pivot_height + 2.0 / 3.0 * 0.015)


@settings(max_examples=30, deadline=None)
@given(fx=st.floats(-4, 4), torque=st.floats(-0.3, 0.3), px=st.floats(-0.1, 0.1))
def test_the_load_transfer_of_a_free_pivot_cancels_the_moment(fx, torque, px):
    r = K10.replace(pivot_x=px)
    loads = rv.static_loads(r)
    states = loaded_states(r)
    states["front-left"] = dict(states["front-left"], Fx=fx, torque=torque)
    m = num(rv.rocker_moment(r, states, {}, "left"))
    dn = num(rv.rocker_load_transfer(r, m))
    states["front-left"]["Fz"] = loads["front-left"] + dn
    states["rear-left"] = dict(states["rear-left"], Fz=loads["rear-left"] - dn)
    assert num(rv.rocker_moment(r, states, {}, "left")) == pytest.approx(0.0, abs=1e-9)


def test_functions_accept_symbols_and_return_casadi_expressions():
    x = ca.SX.sym("x", 3)
    states = loaded_states(K10)
    states["rear-left"] = state(Fx=x[0], Fy=x[1], Fz=10.0, torque=x[2])
    f = ca.Function("f", [x], [rv.net_traction(states, {"rear-left": 0.3}),
                               rv.rocker_moment(K10, states, {"rear-left": 0.3}, "left")])
    t, m = (float(v) for v in f(np.array([1.0, 0.5, 0.05])))
    assert t == pytest.approx(1.0 * math.cos(0.3) - 0.5 * math.sin(0.3))
    assert np.isfinite(m)


def test_wheel_power_counts_motoring_only():
    w = K10.wheel
    p = num(rv.wheel_power(state(torque=0.2), 0.5, w, 0.03))
    assert p == pytest.approx(0.2 * 0.03 * 2.0 / w.radius)
    assert num(rv.wheel_power(state(torque=-0.2), -0.5, w, 0.03)) == 0.0
