"""A symmetric problem reports the mirror optimum of non-negative slip angle (planner.schedule.canonical_sign).

Its two optima, beta and -beta, score the same to rounding, and rounding (so the machine) decided
which one the solver reached (docs/solver.md, "Choices where the sources are silent"). The tests
force the negative one by a warm start at it, so they do not depend on which one this machine reaches.
"""

from __future__ import annotations

import contextlib
import dataclasses
from pathlib import Path

import numpy as np
import pytest

import planner.schedule as schedule
import planner.schedule.solver  # where ScheduleSolver looks canonical_sign up
from planner.problem import Interval
from planner.schedule.nlp import schedule_objective, structure_key
from planner.result import WarmStart
from planner.spec import load_problem
from planner.schedule.verify import verify

ROOT = Path(__file__).resolve().parents[1]


def _problem(name: str):
    return load_problem(ROOT / "problems" / f"{name}.yaml")


def _u(result) -> np.ndarray:
    return np.array([[s.s_t for s in result.stations], np.radians([s.beta_t_deg for s in result.stations]),
                     [s.s_d for s in result.stations]])


@contextlib.contextmanager
def _as_reached():
    """The solver without the canonical sign: reports the optimum IPOPT reached."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(planner.schedule.solver, "canonical_sign", lambda problem, layout, u, best, report, f: (u, best, report, f))
        yield


def _negative_start(problem, result) -> WarmStart:
    """A warm start at the mirror image of ``result`` that has negative slip angles (multipliers zero)."""
    x = np.array(result.warm_start.x)
    ix = structure_key(problem).layout.schedule(np.arange(len(x)))[1]
    if np.sum(x[ix]) > 0:
        x[ix] = -x[ix]
    return WarmStart(list(x), [0.0] * len(x), [0.0] * len(result.warm_start.lam_g), result.warm_start.structure,
                     result.warm_start.sharpness)


@pytest.fixture(scope="module")
def testbed():
    """The testbed: its plain solve, the optimum reached from a negative warm start, and the reported one."""
    p = _problem("testbed")
    plain = schedule.solve(p)
    neg = _negative_start(p, plain)
    with _as_reached():
        reached = schedule.solve(p, warm_start=neg)
    return p, plain, reached, schedule.solve(p, warm_start=neg)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["testbed", "depth-ramp"])
def test_a_symmetric_problem_reports_the_non_negative_sign(name):
    p = _problem(name)
    r = schedule.solve(p)
    u = _u(r)
    assert r.success
    assert np.sum(u[1]) > 0
    # the premise: the problem is symmetric, the mirror scores the same
    f_m = schedule_objective(p, u[0], -u[1], u[2], exact=True)["objective"]
    assert f_m == pytest.approx(r.solver.exact_objective, rel=schedule.MIRROR_RTOL)


@pytest.mark.slow
def test_the_negative_optimum_is_reported_as_its_positive_mirror(testbed):
    p, _plain, reached, reported = testbed
    u_neg, u = _u(reached), _u(reported)
    assert np.all(u_neg[1] < 0)  # from there the solver reaches the negative optimum
    assert reported.success
    np.testing.assert_array_equal(u[1], -u_neg[1])
    np.testing.assert_array_equal(u[[0, 2]], u_neg[[0, 2]])
    assert reported.solver.exact_objective == pytest.approx(reached.solver.exact_objective, rel=schedule.MIRROR_RTOL)
    # the reported objective is the mirror's own, evaluated afresh
    assert reported.solver.exact_objective == schedule_objective(p, *u, exact=True)["objective"]


@pytest.mark.slow
def test_a_schedule_at_zero_slip_angle_at_some_stations_is_mirrored_whole():
    p = _problem("depth-ramp")  # beta_t 0 before the ramp, up to 5.7 deg along it
    neg = _negative_start(p, schedule.solve(p))
    with _as_reached():
        reached = schedule.solve(p, warm_start=neg)
    reported = schedule.solve(p, warm_start=neg)
    u_neg, u = _u(reached), _u(reported)
    assert np.sum(u_neg[1]) < 0 and np.min(np.abs(u_neg[1])) < 1e-9
    np.testing.assert_array_equal(u[1], -u_neg[1])
    assert reported.success
    assert reported.solver.exact_objective == pytest.approx(reached.solver.exact_objective, rel=schedule.MIRROR_RTOL)


def test_the_warm_start_of_a_mirrored_result_restarts_at_the_mirror(testbed):
    p, _plain, reached, reported = testbed
    lay = structure_key(p).layout
    np.testing.assert_array_equal(lay.schedule(np.array(reported.warm_start.x)), _u(reported))
    with _as_reached():  # IPOPT itself must stay at the mirror, not be mirrored back
        again = schedule.solve(p, warm_start=reported.warm_start)
        again_neg = schedule.solve(p, warm_start=reached.warm_start)
    assert again.success
    u, u_neg = _u(again), _u(again_neg)
    # the same IPOPT run mirrored: from the mirrored primal-dual point it takes the mirrored steps
    np.testing.assert_allclose(u[1], -u_neg[1], rtol=0, atol=1e-10)
    np.testing.assert_allclose(u[[0, 2]], u_neg[[0, 2]], rtol=0, atol=1e-10)
    # near the reported optimum (s_d, priced only by the energy tie-break here, drifts along its flat direction)
    np.testing.assert_allclose(u[:2], _u(reported)[:2], rtol=0, atol=1e-5)
    assert again.solver.exact_objective == pytest.approx(reported.solver.exact_objective, rel=1e-6)
    # and with the canonical sign the re-solve reports the same schedule
    np.testing.assert_allclose(_u(schedule.solve(p, warm_start=reported.warm_start)), u, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_an_asymmetric_problem_is_not_mirrored():
    p = _problem("polyline")  # a target asymmetric about the trench axis
    r = schedule.solve(p)
    u = _u(r)
    assert r.success and np.all(u[1] < 0)
    f_m = schedule_objective(p, u[0], -u[1], u[2], exact=True)["objective"]
    assert abs(f_m - r.solver.exact_objective) > 1.0 * r.solver.exact_objective  # 2.77 against 24.7
    best = {"x": np.zeros(3), "lam_x": np.zeros(3), "lam_g": np.zeros(0)}
    rep = verify(p, *u)
    assert schedule.canonical_sign(p, structure_key(p).layout, u, best, rep, r.solver.exact_objective)[0] is u


def _constant(p, beta):
    n = p.n_stations
    return np.vstack([np.full(n, 0.3), np.asarray(beta, dtype=float), np.full(n, 0.1)])


def _mirror(p, u):
    lay = structure_key(p).layout
    x = lay.x(u, [np.full(p.n_stations, 0.015)] * len(lay.sinkages))
    best = {"x": x, "lam_x": np.arange(len(x), dtype=float), "lam_g": np.arange(len(lay.rows) * p.n_stations
                                                                                + 3 * (p.n_stations - 1), dtype=float)}
    rep = verify(p, *u)
    return schedule.canonical_sign(p, lay, u, best, rep, schedule_objective(p, *u, exact=True)["objective"]), best


def test_the_sign_is_that_of_the_mean_and_stations_at_zero_do_not_sway_it():
    p = _problem("testbed")
    n = p.n_stations
    beta = np.radians(np.r_[np.zeros(4), np.full(n - 4, -10.0)])
    beta[0] = np.radians(3.0)  # the first station positive, the mean negative
    (u, best_m, rep, f), best = _mirror(p, _constant(p, beta))
    np.testing.assert_array_equal(u[1], -beta)
    assert rep.passed and f == schedule_objective(p, *u, exact=True)["objective"]
    # the beta_t entries of x and lam_x and the beta_t rate rows of lam_g negated, nothing else
    lay = structure_key(p).layout
    ix = lay.schedule(np.arange(len(best["x"])))[1]
    flip = np.ones(len(best["x"]))
    flip[ix] = -1
    np.testing.assert_array_equal(best_m["x"], flip * best["x"])
    np.testing.assert_array_equal(best_m["lam_x"], flip * best["lam_x"])
    g = np.ones(len(best["lam_g"]))
    g[len(lay.rows) * n + 1::3] = -1
    np.testing.assert_array_equal(best_m["lam_g"], g * best["lam_g"])


def test_a_schedule_at_zero_slip_angle_within_rounding_is_kept():
    p = _problem("testbed")
    n = p.n_stations
    u = _constant(p, np.where(np.arange(n) % 2, -3e-17, 1e-17) - 1e-16)  # mean negative, at rounding
    assert _mirror(p, u)[0][0] is u
    u = _constant(p, np.r_[0.0, -1e-3, np.full(n - 2, 0.0)])
    assert np.all(_mirror(p, u)[0][0][1] >= 0)  # the mean decides, beyond the noise


def test_a_mirror_outside_the_slip_angle_bounds_is_not_reported():
    p = _problem("testbed")
    c = p.constraints
    p = dataclasses.replace(p, constraints=dataclasses.replace(c, slip_angle_t=Interval(np.radians(-30.0),
                                                                                         np.radians(5.0))))
    u = _constant(p, np.full(p.n_stations, np.radians(-10.0)))
    assert _mirror(p, u)[0][0] is u
