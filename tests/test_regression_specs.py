"""Every shipped spec solves to the recorded result (status, objectives, schedule).

The golden values in ``tests/data/regression_specs.json`` were first recorded
from main at a48d112 before the planner was split into modules (issue 7), and
re-recorded for the sharpness continuation and the exact grid search (issue
12: no spec's exact objective got worse; docs/solver.md has the table): a
refactor must not change what any spec gives. Re-record only for an intended
behaviour change:  ``python tests/test_regression_specs.py --record``.
Every spec's schedule must also be no worse on the exact models than the best
schedule of the exact grid search. A symmetric problem's schedule is compared
as recorded: the solver reports the mirror optimum of non-negative slip angle
whichever one rounding lets it reach (planner.schedule.canonical_sign).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "regression_specs.json"
#: The single-pass specs (``task:`` specs are multi-pass tasks: tests/test_tasks.py).
PROBLEMS = sorted(p for p in (ROOT / "problems").glob("*.yaml") if not p.read_text().count("\ntask:"))

#: Relative tolerance on the objective; absolute on s_t [-] and beta_t [deg].
OBJECTIVE_RTOL = 1e-6
SCHEDULE_ATOL = 1e-5
#: Absolute tolerance on s_d [-]. The driving wheels' slip enters the objective only through the energy
#: tie-break (planner.schedule.nlp.ENERGY_TIE_BREAK, 1e-7) and, where traction is enforced, the traction rows:
#: IPOPT's tolerance pins it to about 1e-4 (6e-5 apart on two machines for depth-ramp). Where traction
#: is not enforced s_d prices nothing but the tie-break and is not compared (0.019 against 0.114 on
#: two machines for testbed, the same objective to 1e-12).
DRIVING_SLIP_ATOL = 1e-3


def _solve(path: Path) -> dict:
    from planner import robust, schedule
    from planner.spec import load_problem

    problem = load_problem(path)
    r = (schedule.solve if problem.robust is None else robust.solve)(problem)  # a robust: spec on all its soils
    return {"status": r.status, "objective": r.solver.objective, "exact_objective": r.solver.exact_objective,
            "grid_exact_objective": r.solver.grid_exact_objective,
            "s_t": [s.s_t for s in r.stations], "beta_t_deg": [s.beta_t_deg for s in r.stations],
            "s_d": [s.s_d for s in r.stations]}


def test_every_shipped_spec_has_a_golden_value():
    golden = json.loads(GOLDEN.read_text())
    assert sorted(golden) == sorted(p.stem for p in PROBLEMS)


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_spec_gives_the_recorded_result(path):
    from planner.spec import load_problem

    want = json.loads(GOLDEN.read_text())[path.stem]
    got = _solve(path)
    assert got["status"] == want["status"]
    if want["objective"] is None:
        assert not math.isfinite(got["objective"])
    else:
        assert got["objective"] == pytest.approx(want["objective"], rel=OBJECTIVE_RTOL, abs=1e-12)
    # J on the exact models of the returned schedule, and never worse than the exact grid search's best
    assert got["exact_objective"] == pytest.approx(want["exact_objective"], rel=OBJECTIVE_RTOL)
    if math.isfinite(got["grid_exact_objective"]):
        assert got["grid_exact_objective"] == pytest.approx(want["grid_exact_objective"], rel=OBJECTIVE_RTOL)
        assert got["exact_objective"] <= got["grid_exact_objective"]
    for k in ("s_t", "beta_t_deg", "s_d"):
        assert len(got[k]) == len(want[k])
    np.testing.assert_allclose(got["s_t"], want["s_t"], rtol=0, atol=SCHEDULE_ATOL, err_msg="s_t")
    np.testing.assert_allclose(got["beta_t_deg"], want["beta_t_deg"], rtol=0, atol=SCHEDULE_ATOL, err_msg="beta_t_deg")
    problem = load_problem(path)
    if problem.constraints.enforce_traction:
        np.testing.assert_allclose(got["s_d"], want["s_d"], rtol=0, atol=DRIVING_SLIP_ATOL, err_msg="s_d")
    else:
        c = problem.constraints.slip_ratio_d
        assert all(c.lo - 1e-9 <= v <= c.hi + 1e-9 for v in got["s_d"])


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    sys.path.insert(0, str(ROOT))
    out = {}
    for p in PROBLEMS:
        g = _solve(p)
        for k in ("objective", "exact_objective", "grid_exact_objective"):
            if not math.isfinite(g[k]):
                g[k] = None
        out[p.stem] = g
    GOLDEN.write_text(json.dumps(out, indent=1) + "\n")
