"""Result round trip through JSON (infinities as null)."""

import json
import math

import pytest

from planner.result import Profiles, Result, SolverStats, Station, Verification, WarmStart


def make(status="success"):
    st = Station(x=0.0, t=0.0, s_t=0.5, beta_t_deg=45.0, s_d=0.3, sinkage=0.012, depth=0.011,
                 shape="pointed", traction_margin=0.4, torque=0.1, profile_error=1e-3,
                 rocker_moment=0.05, sinkage_driving=0.009, net_traction=0.9, lateral_margin=math.inf)
    return Result(name="t", status=status, message="ok",
                  solver=SolverStats(12, "Solve_Succeeded", 0.02, 1.5, 4),
                  verification=Verification(1e-3, 0.0, "", {"traction": 0.0}),
                  soil={"name": "lunar"}, wheel={"radius": 0.048}, rover={"mass": 4.0},
                  trenching_wheel="rear-left", stations=[st],
                  profiles=Profiles(y=[0.0, 0.01], target=[[0.0, -0.01]], achieved=[[0.0, -0.009]]),
                  warm_start=WarmStart([1.0, 2.0], [0.0, 0.0], [0.1], "k"))


def test_round_trip_through_json_with_infinity_as_null():
    r = make()
    text = json.dumps(r.to_dict(include_warm_start=True), allow_nan=False)
    d = json.loads(text)
    assert d["success"] is True and d["stations"][0]["lateral_margin"] is None
    back = Result.from_dict(d)
    assert back.stations[0].s_t == 0.5 and math.isnan(back.stations[0].lateral_margin)
    assert back.warm_start.x == [1.0, 2.0]
    assert back.to_dict() == r.to_dict()
    assert list(r.column("beta_t_deg")) == [45.0]


def test_unknown_status_is_rejected_and_success_follows_status():
    assert not make("infeasible").success
    with pytest.raises(ValueError, match="allowed"):
        make("optimal")
