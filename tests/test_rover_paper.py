"""Seed paper Sec. IV, "Selection of trenching wheel", on the real wheel model.

Claim: the net moment about a rover's rocker tends to pitch the front of the
rocker down when one wheel trenches, whichever wheel trenches; a trenching
front wheel is then pushed deeper. The sweep is the paper's: its Table I soil,
10 N per wheel, slip ratio and slip angle of the trenching wheel over their
ranges, the other wheels driving straight.
"""

import casadi as ca
import numpy as np
import pytest

from dynamics import presets
from dynamics import rover as rv
from dynamics.params import DEG
from dynamics.wheel import evaluate_wheel, wheel_state_from_load

K10 = presets.rover("k10-mini")
S = np.linspace(-1.0, 0.9, 14)
B = np.linspace(0.0, 90.0, 10) * DEG


def moment_function(soil, position):
    s, b, d = ca.SX.sym("s"), ca.SX.sym("b"), ca.SX.sym("d")
    load = rv.static_loads(K10)[position]
    st_t = wheel_state_from_load(soil, K10.wheel, load, s, b)
    st_d = wheel_state_from_load(soil, K10.wheel, load, d, 0.0)
    states = {p: (st_t if p == position else st_d) for p in rv.WHEEL_POSITIONS}
    f = rv.rover_forces(soil, K10, position, states, b)
    return ca.Function("m", [s, b, d], [f["rocker_moment"], f["load_transfer_front"]])


def sweep(soil, position, s_d):
    SS, BB = np.meshgrid(S, B, indexing="ij")
    m, dn = moment_function(soil, position).map(SS.size)(SS.ravel()[None], BB.ravel()[None],
                                                        np.full((1, SS.size), s_d))
    return np.asarray(m).ravel(), np.asarray(dn).ravel()


@pytest.mark.parametrize("s_d, floor", [(0.0, 0.0), (0.3, -0.01)])
@pytest.mark.parametrize("position", ["front-left", "rear-left"])
def test_one_trenching_wheel_pitches_its_rocker_front_down(position, s_d, floor):
    m, _ = sweep(presets.soil("icra2019"), position, s_d)
    assert np.all(m > floor), m.min()          # nose-down over the (s, beta) sweep [N m]
    assert np.mean(m > 0) > 0.95


def test_the_moment_does_not_depend_on_which_wheel_of_the_rocker_trenches():
    front, _ = sweep(presets.soil("icra2019"), "front-left", 0.3)
    rear, _ = sweep(presets.soil("icra2019"), "rear-left", 0.3)
    # equal static loads (cg at mid-wheelbase): the soil forces act at the same heights
    assert np.allclose(front, rear, atol=1e-9)


def test_the_nose_down_moment_presses_a_front_trenching_wheel_deeper_and_lifts_a_rear_one():
    soil = presets.soil("icra2019")
    _, dn = sweep(soil, "front-left", 0.0)
    n = rv.static_loads(K10)["front-left"]
    k = int(np.argmax(dn))
    s, b = S[k // B.size], B[k % B.size]
    deeper = evaluate_wheel(soil, K10.wheel, slip_ratio=s, slip_angle=b, load=n + dn[k])["sinkage"]
    static = evaluate_wheel(soil, K10.wheel, slip_ratio=s, slip_angle=b, load=n)["sinkage"]
    lifted = evaluate_wheel(soil, K10.wheel, slip_ratio=s, slip_angle=b, load=n - dn[k])["sinkage"]
    assert dn[k] > 0.5                                   # newtons moved onto the front wheel
    assert deeper > static > lifted


def test_a_hard_pulling_partner_can_reverse_the_moment_where_trenching_resistance_is_small():
    # Where the claim stops holding in this model (reported in docs/solver.md): with
    # the partner wheel at high slip its pull and drive torque pitch the rocker nose-up
    # at the (s, beta) of least trenching resistance.
    m, _ = sweep(presets.soil("icra2019"), "rear-left", 0.9)
    assert np.any(m < 0) and np.mean(m > 0) > 0.5
