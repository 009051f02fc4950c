"""Free-pivot load model: each rocker in moment equilibrium about its unactuated pivot.

Seed paper Sec. IV ("Selection of trenching wheel"): a rocker's wheel "is allowed to sink too deep by
the free movement about the pivot". With ``load_model="free-pivot"`` the rocker moment M moves M / L
of load from the rocker's rear wheel onto its front wheel (dynamics.rover.free_pivot_loads), solved
together with the sinkages; ``"static"`` keeps the lever-rule loads.
"""

from pathlib import Path

import numpy as np
import pytest

from dynamics import presets
from dynamics import rover as rv
from dynamics.params import DEG
from dynamics.wheel import evaluate_wheel
from planner.spec import targets
from planner.schedule.evaluation import evaluate, stage_key
from planner.problem import Constraints, Problem
from planner.schedule import solve
from planner.spec import SpecError, load_problem, load_spec_text
from planner.schedule.stage import eval_stage, grid_weights, nlp_stage, unpack
from planner.schedule.verify import verify

ROOT = Path(__file__).resolve().parents[1]
ROVER = presets.rover("k10-mini")
Y = targets.lateral_grid(ROVER.wheel, points=21)
X = (0.0, 0.01, 0.02, 0.03)
# a spread of (s_t, beta_t, s_d): braked / driven, low / high slip angle
S_T = np.array([0.3, -0.5, 0.8, 0.6])
BETA = np.array([0.0, 45.0, 70.0, 20.0]) * DEG
S_D = np.array([0.6, 0.4, 0.8, 0.2])
ROLE_SLIPS = {"t": (S_T, BETA)}


def problem(trenching="front-right", soil="toyoura", load_model="free-pivot", **kw) -> Problem:
    args = dict(name="fp", soil=presets.soil(soil), rover=ROVER, trenching_wheel=trenching, stations=X,
                speed=0.03, target=targets.depth_width_target(Y, X, depth=0.01, width=0.05),
                constraints=Constraints(traction_margin=0.0), load_model=load_model)
    args.update(kw)
    return Problem(**args)


def _positions(trenching: str) -> dict[str, str]:
    """role -> position under free pivots (partner on the trenching rocker, df / dr the other rocker)."""
    other = "left" if rv.side(trenching) == "right" else "right"
    return {"t": trenching, "p": rv.rocker_partner(trenching), "df": "front-" + other, "dr": "rear-" + other}


def _pivot_moments(p: Problem, ev: dict, s_t, beta_t, s_d, k: int) -> dict[str, float]:
    """Nose-down moment about each pivot (static loads as reference) from wheels rebuilt at the exact sinkages.

    The wheels are evaluated independently of the planner (dynamics.wheel.evaluate_wheel); at the
    free-pivot equilibrium the wheel loads' change from static cancels the soil's moment exactly.
    """
    states, betas = {}, {p.trenching_wheel: beta_t[k]}
    for role, pos in _positions(p.trenching_wheel).items():
        s, b = (s_t[k], beta_t[k]) if role == "t" else (s_d[k], 0.0)
        w = evaluate_wheel(p.soil, p.rover.wheel, slip_ratio=s, slip_angle=b, sinkage=ev["h0_" + role][k])
        states[pos] = {key: float(v) for key, v in w.items()}
    return {r: float(rv.rocker_moment(p.rover, states, betas, r, rv.static_loads(p.rover)))
            for r in ("left", "right")}


@pytest.fixture(scope="module")
def evaluations():
    return {t: evaluate(problem(t), S_T, BETA, S_D, exact=True) for t in ("front-right", "rear-right")}


@pytest.fixture(scope="module")
def shipped():
    """The shipped K10 front / rear specs (free pivots) and their solutions."""
    out = {}
    for name in ("k10-front", "k10-rear"):
        p = load_problem(ROOT / "problems" / f"{name}.yaml")
        out[name] = (p, solve(p))
    return out


@pytest.mark.slow
def test_loads_carry_the_weight_rocker_by_rocker(evaluations):
    half = 0.5 * ROVER.weight
    for t, ev in evaluations.items():
        total = ev["load_t"] + ev["load_p"] + ev["load_df"] + ev["load_dr"]
        assert np.allclose(total, ROVER.weight, rtol=1e-12)
        assert np.allclose(ev["load_t"] + ev["load_p"], half, rtol=1e-12)      # the trenching rocker's pivot
        assert np.allclose(ev["load_df"] + ev["load_dr"], half, rtol=1e-12)    # the other rocker's
        # and the load is really moved: not the static split
        assert np.all(np.abs(ev["load_t"] - 0.25 * ROVER.weight) > 0.1)


def test_the_fixed_point_balances_the_loads_on_the_exact_models(evaluations):
    for t, ev in evaluations.items():
        for role in ("t", "p", "df", "dr"):
            assert np.max(np.abs(ev["res_" + role])) < 1e-6, (t, role)
        assert verify(problem(t), S_T, BETA, S_D).groups["load-balance"] < 1e-6


def test_the_moment_about_each_pivot_balances(evaluations):
    for t, ev in evaluations.items():
        p = problem(t)
        for k in range(len(S_T)):
            m = _pivot_moments(p, ev, S_T, BETA, S_D, k)
            assert abs(m["left"]) < 1e-6 and abs(m["right"]) < 1e-6, (t, k, m)
            # the static loads would leave the rocker moment unbalanced (the model's point)
            assert abs(ev["rocker_moment"][k]) > 1e-2


def test_load_moves_with_the_sign_of_the_rocker_moment(evaluations):
    n0 = 0.25 * ROVER.weight
    for t, ev in evaluations.items():
        sign = 1.0 if rv.is_front(t) else -1.0
        assert np.allclose(ev["load_t"] - n0, sign * ev["rocker_moment"] / ROVER.wheelbase, atol=1e-6)
        assert np.allclose(ev["load_shift_t"], ev["load_t"] - n0)
        # the other rocker: drive torque and pull pitch it nose-up, so its rear wheel takes load
        assert np.all(ev["rocker_moment_other"] < 0)
        assert np.all(ev["load_dr"] > ev["load_df"])
    # same (s_t, beta_t, s_d): a front and a rear trenching wheel carry different loads
    f, r = evaluations["front-right"]["load_t"], evaluations["rear-right"]["load_t"]
    assert np.all(np.abs(f - r) > 0.1)


@pytest.mark.slow
def test_a_nose_down_moment_presses_a_trenching_front_wheel_deeper():
    # The paper's soil: one trenching wheel pitches its rocker front down (docs/solver.md), so under a
    # free pivot the front wheel takes load and sinks deeper; a rear trenching wheel is unloaded.
    s_t, beta, s_d = np.array([0.3, 0.5]), np.array([30.0, 60.0]) * DEG, np.array([0.0, 0.3])
    ev = {t: evaluate(problem(t, soil="icra2019", stations=X[:2],
                              target=targets.depth_width_target(Y, X[:2], depth=0.01, width=0.05)),
                      s_t, beta, s_d, exact=True) for t in ("front-right", "rear-right")}
    static = evaluate(problem("front-right", soil="icra2019", load_model="static", stations=X[:2],
                              target=targets.depth_width_target(Y, X[:2], depth=0.01, width=0.05)),
                      s_t, beta, s_d, exact=True)
    assert np.all(ev["front-right"]["rocker_moment"] > 0)
    assert np.all(ev["front-right"]["load_t"] > 0.25 * ROVER.weight)
    assert np.all(ev["rear-right"]["load_t"] < 0.25 * ROVER.weight)
    assert np.all(ev["front-right"]["z_t"] > static["z_t"])
    assert np.all(ev["rear-right"]["z_t"] < static["z_t"])


@pytest.mark.slow
@pytest.mark.parametrize("exact", [True, False])
def test_the_nlp_stage_at_the_equilibrium_sinkages_matches_the_evaluation_stage(exact):
    p = problem("rear-left")
    key = stage_key(p, exact=exact)
    u = np.array([0.4, 50 * DEG, 0.5, 0.0])
    tz, wq = p.target.z_array()[0], grid_weights(Y, p.target.weight)
    out_e, z_e, _ = eval_stage(key, False)(u, tz, wq, p.speed)
    e = unpack(np.asarray(out_e))
    v = np.array([u[0], u[1], u[2], e["h0_t"][0], e["h0_df"][0], e["h0_dr"][0], e["h0_p"][0]])
    out_n, z_n = nlp_stage(key)(v, tz, wq, p.speed)
    n = unpack(np.asarray(out_n))
    for k in ("net_traction", "rocker_moment", "load_t", "load_p", "z_p", "torque_p", "depth", "profile_cost"):
        assert n[k][0] == pytest.approx(e[k][0], rel=1e-7, abs=1e-9), k
    for role in ("t", "p", "df", "dr"):     # the NLP's load equalities hold there
        assert abs(n["res_" + role][0]) < 1e-6
    assert np.allclose(np.asarray(z_n), np.asarray(z_e), atol=1e-12)


def test_static_mode_keeps_the_lever_rule_and_front_equals_rear():
    ev = evaluate(problem("rear-right", load_model="static"), S_T, BETA, S_D, exact=True)
    for role in ("t", "p", "df", "dr"):
        assert np.all(ev["load_" + role] == 0.25 * ROVER.weight)
    # the partner (front-right) shares the front driving wheels' sinkage variable
    assert np.array_equal(ev["z_p"], ev["z_df"]) and np.array_equal(ev["torque_p"], ev["torque_df"])
    # static loads: a front and a rear trenching wheel are the same problem
    front = evaluate(problem("front-right", load_model="static"), S_T, BETA, S_D, exact=True)
    for k in ("z_t", "net_traction", "rocker_moment", "depth"):
        assert np.allclose(front[k], ev[k], rtol=1e-12), k


@pytest.mark.slow
def test_the_shipped_front_and_rear_specs_solve_and_differ(shipped):
    (pf, rf), (pr, rr) = shipped["k10-front"], shipped["k10-rear"]
    assert pf.load_model == pr.load_model == "free-pivot"
    assert rf.status == "success" and rr.status == "success", (rf.message, rr.message)
    n0 = 0.25 * ROVER.weight
    for p, res, sign in ((pf, rf, 1.0), (pr, rr, -1.0)):
        s_t, beta, s_d = (np.array([getattr(s, a) for s in res.stations]) for a in ("s_t", "beta_t_deg", "s_d"))
        ev = evaluate(p, s_t, beta * DEG, s_d, exact=True)
        # the trenching wheel's load moved by +-M / L, and the solution is a free-pivot equilibrium
        assert np.allclose(ev["load_t"] - n0, sign * ev["rocker_moment"] / ROVER.wheelbase, atol=1e-6)
        m = _pivot_moments(p, ev, s_t, beta * DEG, s_d, 0)
        assert abs(m["left"]) < 1e-5 and abs(m["right"]) < 1e-5
        margin = p.constraints.traction_margin
        assert np.all(ev["net_traction"] >= margin - p.solver.verify_tol)
    # nose-up moments on Toyoura with traction held: the rear trenching wheel is pressed deeper
    load_f = np.array([s.load_shift for s in rf.stations]) + n0
    load_r = np.array([s.load_shift for s in rr.stations]) + n0
    assert np.all([s.rocker_moment < 0 for s in rf.stations + rr.stations])
    assert np.all(load_r > n0) and np.all(load_f < n0)
    assert np.all(np.array([s.sinkage for s in rr.stations]) > np.array([s.sinkage for s in rf.stations]))


def test_the_spec_key_and_its_errors():
    base = (ROOT / "problems" / "k10-rear.yaml").read_text()
    assert load_spec_text(base.replace("loads: free-pivot", "loads: static")).to_problem().load_model == "static"
    with pytest.raises(SpecError, match=r"loads = 'pivot': allowed static or free-pivot"):
        load_spec_text(base.replace("loads: free-pivot", "loads: pivot"))
    with pytest.raises(SpecError, match=r"loads = 'free-pivot': .*needs mode load"):
        load_spec_text(base + "sinkage: {mode: fixed, value: 0.01}\n").to_problem()
    with pytest.raises(ValueError, match="needs sinkage_mode 'load'"):
        problem(sinkage_mode="fixed", fixed_sinkage=0.01)
    with pytest.raises(ValueError, match="load_model"):
        problem(load_model="dynamic")
