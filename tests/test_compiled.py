"""Compiled station derivatives (solver.compile): the same numbers as the SX Functions, a safe fallback."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from planner.schedule import compiled as cmod
from planner.log import to_stderr
from planner.schedule.nlp import _compiled_derivatives, _stage_derivatives, structure_key
from planner.schedule import solve
from planner.spec import SolverSpec

from helpers import PROBLEMS, base_problem

needs_cc = pytest.mark.skipif(cmod.compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A cache directory of this module's tests (the process-wide default is never written)."""
    path = tmp_path_factory.mktemp("trenchplan-cache")
    mp = pytest.MonkeyPatch()
    mp.setenv(cmod.CACHE_ENV, str(path))
    yield path
    mp.undo()


@pytest.fixture(scope="module")
def problem():
    return base_problem()


@pytest.mark.slow
@needs_cc
def test_compiled_station_derivatives_equal_the_sx_functions(cache, problem):
    key = structure_key(problem)
    sx = _stage_derivatives(key.stage, key.layout.rows)
    cc = _compiled_derivatives(key.stage, key.layout.rows)
    assert sorted(p.suffix for p in cache.iterdir()) == [".so"] * 4  # nothing else left behind
    rng = np.random.default_rng(12)
    for name, f in sx.items():
        assert cc[name].class_name() == "External", name
        for _ in range(5):
            # physical range of the slips, sinkages 1-20 mm (scaled by Z_SCALE), targets and weights
            args = []
            for i in range(f.n_in()):
                lo, hi = {"x": (0.05, 1.0), "sharpness": (1.0, 8.0)}.get(f.name_in(i), (0.0, 1.0))
                args.append(rng.uniform(lo, hi, f.size1_in(i)))
            for a, b in zip(f.call(args), cc[name].call(args)):
                a, b = np.asarray(a), np.asarray(b)
                assert np.all(np.isfinite(a))
                np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(a).max()))


@pytest.mark.slow
@needs_cc
def test_a_solve_with_compile_on_verifies_to_the_same_objective(cache, problem):
    on = dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, compile=True))
    a, b = solve(problem), solve(on)
    assert a.success and b.success
    assert b.solver.exact_objective == pytest.approx(a.solver.exact_objective, rel=1e-9)
    assert b.solver.iterations == a.solver.iterations


def test_the_spec_takes_compile_as_a_boolean_only():
    assert SolverSpec().build().compile is False
    assert SolverSpec(compile=True).build().compile is True
    with pytest.raises(ValueError):
        SolverSpec(compile="yes")


def _two(name: str, scale: float) -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function(name, [x], [scale * ca.sin(x[0]) * x[1]])


@needs_cc
def test_functions_of_one_name_keep_their_own_libraries(tmp_path):
    f1, f2 = cmod.compiled(_two("tp_same", 1.0), tmp_path), cmod.compiled(_two("tp_same", 3.0), tmp_path)
    assert f1.class_name() == f2.class_name() == "External"
    assert float(f1([0.5, 2.0])) == pytest.approx(2 * np.sin(0.5), rel=1e-15)
    assert float(f2([0.5, 2.0])) == pytest.approx(6 * np.sin(0.5), rel=1e-15)
    assert len(list(tmp_path.glob("*.so"))) == 2
    # a reverse derivative on request: the loaded Function can be differentiated once
    g = cmod.compiled(_two("tp_rev", 1.0), tmp_path, reverse=True)
    x = ca.MX.sym("x", 2)
    grad = ca.Function("grad", [x], [ca.gradient(g(x), x)])
    np.testing.assert_allclose(grad([0.5, 2.0]).full().ravel(), [2 * np.cos(0.5), np.sin(0.5)], rtol=1e-15)


@pytest.mark.parametrize("cc", ["/nonexistent/cc", "false"])
def test_without_a_working_compiler_one_warning_and_the_sx_function(tmp_path, monkeypatch, capsys, cc):
    monkeypatch.setenv("CC", cc)
    monkeypatch.setattr(cmod, "_warned", set())
    if cc.startswith("/"):
        monkeypatch.setattr(cmod, "compiler", lambda: None)
    f = _two("tp_fallback", 2.0)
    with to_stderr():  # as the command line shows the library's warnings
        for _ in range(2):
            g = cmod.compiled(f, tmp_path)
            assert g is f
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("trenchplan: warning: solver.compile:")
    assert list(tmp_path.iterdir()) == []  # no half-written file left


class _Seen(Exception):
    """Raised by a stand-in solve to hand the problem it was given back to the test."""


@pytest.mark.parametrize("flag, expected", [(None, False), (True, True), (False, False)])
def test_solve_spec_file_compile_overrides_the_spec(tmp_path, flag, expected):
    from planner.output import solve_spec_file
    def seen(problem, progress=False):
        raise _Seen(problem)

    with pytest.raises(_Seen) as info:
        solve_spec_file(PROBLEMS / "depth-ramp.yaml", tmp_path, plots=False, solve=seen, compile=flag)
    assert info.value.args[0].solver.compile is expected


def test_the_solve_command_takes_compile_and_no_compile(monkeypatch, tmp_path):
    import planner.run as run
    from planner.cli import main
    got = []

    def fake(spec, out, **kw):
        got.append(kw["compile"])
        raise SystemExit(0)

    monkeypatch.setattr(run, "solve_file", fake)  # the solve command's one library call
    for extra, want in (([], None), (["--compile"], True), (["--no-compile"], False)):
        with pytest.raises(SystemExit):
            main(["solve", str(PROBLEMS / "depth-ramp.yaml"), "--out", str(tmp_path / "o"), *extra])
        assert got[-1] is want


def test_a_task_takes_the_compile_override(tmp_path, monkeypatch):
    import planner.tasks as tasks
    def seen(task, on_record=None):
        raise _Seen(task)

    monkeypatch.setattr(tasks, "plan_task", seen)
    with pytest.raises(_Seen) as info:
        tasks.solve_task_file(PROBLEMS / "ramp.yaml", tmp_path, plots=False, compile=True)
    assert info.value.args[0].solver.compile is True
