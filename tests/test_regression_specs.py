"""Every shipped spec solves to the recorded result (status, objectives, schedule).

The golden values in ``tests/data/regression_specs.json`` were first recorded
from main at a48d112 before the planner was split into modules (issue 7), and
re-recorded for the sharpness continuation and the exact grid search (issue
12: no spec's exact objective got worse; docs/solver.md has the table): a
refactor must not change what any spec gives. Re-record only for an intended
behaviour change:  ``python tests/test_regression_specs.py --record``.
Every spec's schedule must also be no worse on the exact models than the best
schedule of the exact grid search.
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

#: Relative tolerance on the objective; absolute on s_t, s_d [-] and beta_t [deg].
OBJECTIVE_RTOL = 1e-6
SCHEDULE_ATOL = 1e-5


def _solve(path: Path) -> dict:
    from planner.schedule import solve
    from planner.spec import load_problem

    r = solve(load_problem(path))
    return {"status": r.status, "objective": r.solver.objective, "exact_objective": r.solver.exact_objective,
            "grid_exact_objective": r.solver.grid_exact_objective,
            "s_t": [s.s_t for s in r.stations], "beta_t_deg": [s.beta_t_deg for s in r.stations],
            "s_d": [s.s_d for s in r.stations]}


def test_every_shipped_spec_has_a_golden_value():
    golden = json.loads(GOLDEN.read_text())
    assert sorted(golden) == sorted(p.stem for p in PROBLEMS)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_spec_gives_the_recorded_result(path):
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
        np.testing.assert_allclose(got[k], want[k], rtol=0, atol=SCHEDULE_ATOL, err_msg=k)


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
