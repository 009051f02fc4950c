"""Robust schedules over soil scenarios (planner.robust, the spec's robust: key)."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from dynamics import presets
from dynamics.params import DEG
from helpers import PROBLEMS, base_problem, run_cli
from planner.errors import SpecError
from planner.problem import Robust, Scenario
from planner.robust import RobustSolver, robust_key, scenario_problem, solve
from planner.robust.nlp import build_robust_nlp
from planner.schedule import solve as plain_solve
from planner.schedule.nlp import nlp_options
from planner.schedule.verify import verify
from planner.spec import load_problem, load_spec_text
from planner.spec.robust import latin_hypercube, sample_soils, spread_interval

SPEC = """\
name: r
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.2, stations: 3, speed: 0.03}
target: {kind: depth-width, depth: 0.010, width: 0.05, bottom_width: 0.015}
constraints: {traction_margin: 0.5}
"""


def _spec(robust: str):
    return load_spec_text(SPEC + robust, "r.yaml").to_problem()


def _scenarios(problem, soils, objective="worst"):
    return dataclasses.replace(problem, robust=Robust(tuple(Scenario(n, s) for n, s in soils), objective))


# -- the spec -------------------------------------------------------------------------------------

def test_a_list_of_soils_is_the_spec_soil_and_the_listed_ones():
    p = _spec("robust: [lunar, {preset: toyoura, k_phi: 2.0e6}]\n")
    names = [sc.name for sc in p.robust.scenarios]
    assert names == ["nominal", "lunar", "soils[1]"]
    assert p.robust.scenarios[0].soil == p.soil and p.robust.objective == "worst"
    assert p.robust.scenarios[2].soil.k_phi == 2.0e6 and dict(p.robust.scenarios[2].changes) == {"k_phi": 2.0e6}
    q = _spec("robust: {soils: [lunar], nominal: false, objective: mean}\n")
    assert [sc.name for sc in q.robust.scenarios] == ["lunar"] and q.robust.objective == "mean"


def test_a_single_soil_spec_has_no_robust_key_in_its_problem_dict():
    p = load_spec_text(SPEC, "r.yaml").to_problem()
    assert p.robust is None and "robust" not in p.to_dict()


def test_perturb_samples_are_seeded_within_the_spreads_and_one_per_stratum():
    text = "robust: {perturb: {k_phi: 30%, sinkage_exponent: 0.1, friction_angle_deg: 2}, samples: 8, seed: 3}\n"
    p, again = _spec(text), _spec(text)
    other = _spec(text.replace("seed: 3", "seed: 4"))
    assert p.robust == again.robust and p.robust != other.robust
    base = p.soil
    samples = p.robust.scenarios[1:]
    assert len(samples) == 8 and p.robust.scenarios[0].name == "nominal"
    k = np.array([s.soil.k_phi for s in samples])
    n = np.array([s.soil.sinkage_exponent for s in samples])
    phi = np.array([s.soil.friction_angle for s in samples]) / DEG
    for values, lo, hi in ((k, 0.7 * base.k_phi, 1.3 * base.k_phi),
                           (n, base.sinkage_exponent - 0.1, base.sinkage_exponent + 0.1),
                           (phi, base.friction_angle / DEG - 2, base.friction_angle / DEG + 2)):
        assert np.all((values >= lo) & (values <= hi))
        strata = np.floor((values - lo) / (hi - lo) * 8).astype(int)
        assert sorted(strata) == list(range(8))       # a Latin hypercube: one sample per eighth
    # every other field is the spec soil's
    assert all(s.soil.cohesion == base.cohesion and s.soil.shear_modulus_x == base.shear_modulus_x for s in samples)
    assert dict(samples[0].changes)["friction_angle_deg"] == pytest.approx(samples[0].soil.friction_angle / DEG)


def test_latin_hypercube_columns_are_permutations_of_the_strata():
    u = latin_hypercube(10, 3, seed=0)
    assert u.shape == (10, 3) and np.all((u >= 0) & (u < 1))
    for col in u.T:
        assert sorted(np.floor(col * 10).astype(int)) == list(range(10))
    assert spread_interval(presets.soil("toyoura"), "k_phi", ("rel", 0.5))[0] == pytest.approx(
        0.5 * presets.soil("toyoura").k_phi)


@pytest.mark.parametrize("robust, where, says", [
    ("robust: {perturb: {k_phii: 30%}, samples: 2}", "robust.perturb.k_phii", "unknown key; allowed: friction_angle_deg"),
    ("robust: {perturb: {k_phi: 130%}, samples: 2}", "robust.perturb.k_phi = '130%'", "'P%' (relative, 0 <= P < 100)"),
    ("robust: {perturb: {k_phi: -1}, samples: 2}", "robust.perturb.k_phi = -1", "a number >= 0"),
    ("robust: {perturb: {k_phi: 30%}}", "robust:", "perturb needs samples"),
    ("robust: {perturb: {k_phi: 30%}, samples: 0}", "robust.samples = 0", "allowed integers in [1, 32]"),
    ("robust: {perturb: {k_phi: 30%}, samples: 40}", "robust.samples = 40", "allowed integers in [1, 32]"),
    ("robust: {perturb: {}, samples: 2}", "robust:", "perturb names no soil key"),
    ("robust: {soils: [lunar], perturb: {k_phi: 1}, samples: 2}", "robust:", "give soils"),
    ("robust: {soils: [lunar], samples: 2}", "robust:", "samples goes with perturb"),
    ("robust: {soils: []}", "robust:", "soils is empty"),
    ("robust: {soils: [lunar], objective: best}", "robust.objective = 'best'", "allowed worst or mean"),
    ("robust: {soils: [lunar], wrong: 1}", "robust.wrong", "unknown key; allowed: soils, perturb"),
    ("robust: [moon]", "robust.soils[0].preset = 'moon'", "unknown preset"),
    ("robust: {perturb: {k_phi: 1.0e9}, samples: 2}", "robust.perturb.k_phi", "outside the soil's range"),
    ("robust: {perturb: {friction_angle_deg: 60}, samples: 2}", "robust.perturb.friction_angle_deg", "allowed (0, 90) deg"),
])
def test_bad_robust_keys_are_one_line_errors(robust, where, says):
    with pytest.raises(SpecError) as err:
        _spec(robust + "\n")
    msg = str(err.value)
    assert "\n" not in msg and where in msg and says in msg, msg


def test_bad_robust_key_on_the_command_line_exits_2_and_writes_nothing(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text(SPEC + "robust: {perturb: {k_phi: 130%}, samples: 2}\n")
    out = tmp_path / "out"
    r = run_cli("solve", spec, "--out", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "robust.perturb.k_phi" in lines[0]
    assert not out.exists() or not any(out.iterdir())


# -- the NLP --------------------------------------------------------------------------------------

def _robust_small(n_scenarios: int, objective: str = "worst"):
    base = base_problem()
    soils = [("nominal", base.soil)] + [(f"s{i}", base.soil.replace(k_phi=base.soil.k_phi * (1 + 0.1 * i),
                                                                      friction_angle=base.soil.friction_angle + 0.01 * i))
                                        for i in range(1, n_scenarios)]
    return _scenarios(base, soils, objective)


def test_the_robust_nlp_grows_linearly_with_the_scenarios():
    sizes = {}
    for n in (1, 2, 4):
        p = _robust_small(n)
        nlp = build_robust_nlp(robust_key(p), nlp_options(p))
        jac = nlp.functions["jac_g"].sparsity_out(1).nnz()
        hess = nlp.functions["hess_lag"].sparsity_out(0).nnz()
        sizes[n] = (nlp.layout.nx, nlp.layout.ng, jac, hess)
    (x1, g1, j1, h1), (x2, g2, j2, h2), (x4, g4, j4, h4) = sizes[1], sizes[2], sizes[4]
    for a1, a2, a4 in ((x1, x2, x4), (g1, g2, g4), (j1, j2, j4), (h1, h2, h4)):
        assert a4 - a2 == 2 * (a2 - a1)      # every added scenario adds the same


@pytest.mark.parametrize("objective", ["worst", "mean"])
def test_assembled_derivatives_equal_casadis_of_the_graph(objective):
    p = _robust_small(3, objective)
    nlp = build_robust_nlp(robust_key(p), nlp_options(p))
    x, pp, f, g = (nlp.graph[k] for k in ("x", "p", "f", "g"))
    lam_f, lam_g = ca.MX.sym("lf"), ca.MX.sym("lg", g.numel())
    auto = ca.Function("auto", [x, pp, lam_f, lam_g],
                       [ca.gradient(f, x), ca.jacobian(g, x), ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])])
    rng = np.random.default_rng(0)
    u = np.vstack([rng.uniform(0.2, 0.6, 4), rng.uniform(-0.3, 0.3, 4), rng.uniform(0.2, 0.5, 4)])
    solver = RobustSolver(p)
    x0 = solver.initial_x(p, u) * (1 + 0.01 * rng.standard_normal(nlp.layout.nx))
    p0 = nlp.params(p)
    lf, lg = 0.7, rng.standard_normal(nlp.layout.ng)
    grad, jac, hess = (np.asarray(ca.densify(v)) for v in auto(x0, p0, lf, lg))
    _f, grad_a = nlp.functions["grad_f"](x0, p0)
    _g, jac_a = nlp.functions["jac_g"](x0, p0)
    hess_a = nlp.functions["hess_lag"](x0, p0, lf, lg)
    np.testing.assert_allclose(np.asarray(grad_a).ravel(), grad.ravel(), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(np.asarray(ca.densify(jac_a)), jac, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(np.asarray(ca.densify(hess_a)), hess, rtol=1e-7, atol=1e-7)


# -- solves ---------------------------------------------------------------------------------------

@pytest.mark.slow
def test_one_scenario_of_the_spec_soil_solves_as_the_plain_solver():
    p = load_problem(PROBLEMS / "depth-ramp.yaml")
    plain = plain_solve(p)
    one = solve(_scenarios(p, [("only", p.soil)], "mean"))
    assert one.status == plain.status == "success"
    assert one.solver.exact_objective == pytest.approx(plain.solver.exact_objective, rel=1e-6)
    for k in ("s_t", "beta_t_deg"):
        np.testing.assert_allclose(one.column(k), plain.column(k), atol=1e-5)
    worst = solve(_scenarios(p, [("only", p.soil)], "worst"))
    assert worst.status == "success"
    # the epigraph form of the same problem: no worse than the schedule it starts from
    assert worst.solver.exact_objective <= plain.solver.exact_objective * (1 + 1e-6)


@pytest.fixture(scope="module")
def shipped():
    """problems/robust-traction.yaml solved (the robust schedule and the nominal one on every soil)."""
    p = load_problem(PROBLEMS / "robust-traction.yaml")
    return p, solve(p)


@pytest.mark.slow
def test_shipped_robust_spec_keeps_the_margin_the_nominal_schedule_loses(shipped):
    p, r = shipped
    assert r.status == "success" and r.robust.all_success
    margins = [sc.least_traction_margin for sc in r.robust.scenarios]
    nominal = [sc.nominal_least_traction_margin for sc in r.robust.scenarios]
    assert min(margins) >= -p.solver.verify_tol
    assert min(nominal) < -10 * p.solver.verify_tol          # the single-soil schedule loses it somewhere
    assert any(sc.nominal_status == "verification-failed" for sc in r.robust.scenarios)


@pytest.mark.slow
def test_robust_schedule_holds_every_constraint_on_every_soil_independently_verified(shipped):
    p, r = shipped
    u = np.vstack([r.column("s_t"), r.column("beta_t_deg") * DEG, r.column("s_d")])
    for j, sc in enumerate(p.robust.scenarios):
        rep = verify(scenario_problem(p, j), *u)     # the baked (single-soil) exact evaluation
        assert rep.passed, (sc.name, rep.message())
        out = r.robust.scenarios[j]
        assert out.least_traction_margin == pytest.approx(
            float(np.min(rep.evaluation["net_traction"])) - p.constraints.traction_margin, abs=1e-9)
        assert out.depth == pytest.approx(rep.evaluation["depth"].tolist(), abs=1e-12)


@pytest.mark.slow
def test_robust_result_round_trips_and_draws_the_spread(shipped, tmp_path):
    from planner.output import read_result, write_result

    _p, r = shipped
    paths = write_result(r, tmp_path, plots=True)
    assert "robust.png" in paths and paths["robust.png"].stat().st_size > 10_000
    data = json.loads(paths["result.json"].read_text())
    assert [s["name"] for s in data["robust"]["scenarios"]][0] == "nominal"
    back = read_result(paths["result.json"])
    assert back.robust == r.robust


@pytest.mark.slow
def test_worst_objective_is_at_least_the_mean_objective():
    p = _spec("robust: {perturb: {k_phi: 30%, friction_angle_deg: 2}, samples: 3, seed: 2}\n")
    worst = solve(p)
    mean = solve(dataclasses.replace(p, robust=dataclasses.replace(p.robust, objective="mean")))
    assert worst.status == mean.status == "success"
    jw = np.array([s.exact_objective for s in worst.robust.scenarios])
    jm = np.array([s.exact_objective for s in mean.robust.scenarios])
    assert worst.solver.exact_objective == pytest.approx(jw.max())
    assert mean.solver.exact_objective == pytest.approx(jm.mean())
    assert worst.solver.exact_objective >= mean.solver.exact_objective
    # each schedule is the better one by its own measure
    assert jw.max() <= jm.max() * (1 + 1e-6) and jm.mean() <= jw.mean() * (1 + 1e-6)


@pytest.mark.parametrize("spec", ["k10-rear", "depth-ramp", "testbed"])
def test_soil_fields_as_stage_inputs_evaluate_as_the_baked_soil(spec):
    """The parametric stage (free pivots, static loads, fixed sinkage) gives the baked stage's numbers."""
    from planner.schedule.evaluation import evaluate

    p = load_problem(PROBLEMS / f"{spec}.yaml")
    n = p.n_stations
    rng = np.random.default_rng(1)
    u = np.vstack([rng.uniform(0.1, 0.7, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.1, 0.5, n)])
    names = ("friction_angle", "cohesion", "sinkage_exponent", "k_phi", "shear_modulus_x")
    for exact in (True, False):
        a = evaluate(p, *u, exact=exact)
        b = evaluate(p, *u, exact=exact, soil_inputs=names)
        for k in ("net_traction", "lateral_margin", "z_t", "z_df", "depth", "profile_cost", "torque_t", "load_t"):
            np.testing.assert_allclose(b[k], a[k], rtol=1e-9, atol=1e-12, err_msg=k)
