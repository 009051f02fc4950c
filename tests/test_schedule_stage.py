"""Station stage Functions: the NLP stage and the evaluation stage are the same physics."""

import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from planner.spec import targets
from planner.schedule.evaluation import stage_key
from planner.problem import Problem
from planner.schedule.stage import (STAGE_OUTPUTS, eval_stage, grid_weights, nlp_stage, profile_cost_function,
                           profile_cost_matrix_function, unpack)

ROVER = presets.rover("k10-mini")
Y = targets.lateral_grid(ROVER.wheel, points=31)
X = (0.0,)
PROBLEM = Problem(name="s", soil=presets.soil("lunar"), rover=ROVER, trenching_wheel="rear-right", stations=X,
                  speed=0.03, target=targets.depth_width_target(Y, X, depth=0.01, width=0.06))


def test_cost_matrix_is_the_profile_cost_of_every_pair():
    rng = np.random.default_rng(0)
    Z, T, w = rng.normal(size=(6, 5)) * 1e-2, rng.normal(size=(6, 3)) * 1e-2, rng.random(6)
    C = np.asarray(profile_cost_matrix_function(6, 5, 3)(Z, T, w))
    for k in range(3):
        for j in range(5):
            assert C[k, j] == pytest.approx(float(profile_cost_function(6)(Z[:, j], T[:, k], w)), rel=1e-12)


def test_grid_weights_are_a_normalised_trapezoid_rule():
    w = grid_weights(Y, np.ones_like(Y))
    assert w.sum() == pytest.approx(1.0)
    assert w[0] == pytest.approx(0.5 * w[1])
    f = Y**2
    assert np.dot(w, f) == pytest.approx(np.trapezoid(f, Y) / (Y[-1] - Y[0]))
    assert np.all(grid_weights(Y, np.zeros_like(Y)) == 0)


@pytest.mark.parametrize("exact", [True, False])
def test_nlp_stage_at_the_load_sinkages_matches_the_evaluation_stage(exact):
    key = stage_key(PROBLEM, exact=exact)
    u = np.array([0.4, 50 * DEG, 0.5, 0.0])
    tz = PROBLEM.target.z_array()[0]
    wq = grid_weights(Y, PROBLEM.target.weight)
    out_e, z_e, _extra = eval_stage(key, False)(u, tz, wq, PROBLEM.speed)
    e = unpack(np.asarray(out_e))
    v = np.array([u[0], u[1], u[2], e["z_t"][0], e["z_df"][0], e["z_dr"][0]])
    out_n, z_n = nlp_stage(key)(v, tz, wq, PROBLEM.speed)
    n = unpack(np.asarray(out_n))
    for k in STAGE_OUTPUTS:
        assert n[k][0] == pytest.approx(e[k][0], rel=1e-7, abs=1e-9), k
    assert np.allclose(np.asarray(z_n), np.asarray(z_e), atol=1e-12)
    # at the load sinkages the load equalities of the NLP hold
    assert abs(n["res_t"][0]) < 1e-6 and abs(n["res_df"][0]) < 1e-6
