"""``trenchplan wheel``: JSON and table output, and one-line errors with exit status 2 on bad input."""

from __future__ import annotations

import json
import math

import pytest

from dynamics.branching import Ops
from dynamics.presets import soil, wheel
from dynamics.wheel import WHEEL_OUTPUTS, evaluate_wheel
from planner.cli import main

BASE = ["wheel", "--soil", "icra2019", "--wheel", "k10-mini", "--slip", "0.5", "--slip-angle-deg", "30"]


def run_json(capsys, *extra):
    assert main(BASE + list(extra) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_from_load_matches_the_library(capsys):
    out = run_json(capsys, "--load", "10")
    assert list(out) == list(WHEEL_OUTPUTS)
    lib = evaluate_wheel(soil("icra2019"), wheel("k10-mini"), slip_ratio=0.5, slip_angle=math.radians(30), load=10.0)
    for k in WHEEL_OUTPUTS:
        assert out[k] == pytest.approx(float(lib[k]), rel=1e-12, abs=1e-15)
    assert out["Fz"] == pytest.approx(10.0, rel=1e-6)
    assert out["Fy"] > 0


def test_json_fixed_sinkage_reports_the_load_it_carries(capsys):
    out = run_json(capsys, "--sinkage", "0.015", "--model", "reference", "--smooth", "--sharpness", "3")
    assert out["sinkage"] == 0.015
    lib = evaluate_wheel(soil("icra2019"), wheel("k10-mini"), slip_ratio=0.5, slip_angle=math.radians(30),
                         sinkage=0.015, model="reference", ops=Ops.smooth(3.0))
    assert out["Fz"] == pytest.approx(float(lib["Fz"]), rel=1e-12)
    assert out["Fz"] > 10.0  # deeper than the 10 N sinkage (about 9.7 mm)


def test_slip_sinkage_flag(capsys):
    base = run_json(capsys, "--soil", "lunar", "--sinkage", "0.01")
    dyn = run_json(capsys, "--soil", "lunar", "--sinkage", "0.01", "--slip-sinkage")
    assert dyn["sinkage"] == pytest.approx(0.01 + 0.5 * soil("lunar").slip_sinkage)
    assert base["sinkage"] == 0.01


def test_table_has_units(capsys):
    assert main(BASE + ["--load", "10"]) == 0
    text = capsys.readouterr().out
    for label in ("sinkage", "drawbar pull Fx", "lateral force Fy", "driving torque T", "frontal bulldozing"):
        assert label in text
    assert " mm" in text and " N m" in text and " deg" in text


@pytest.mark.parametrize("argv, field", [
    (["wheel", "--load", "10", "--slip", "1.5"], "slip_ratio"),
    (["wheel", "--load", "10", "--slip", "0", "--slip-angle-deg", "95"], "slip_angle"),
    (["wheel", "--load", "-1", "--slip", "0"], "load"),
    (["wheel", "--sinkage", "0.2", "--slip", "0"], "sinkage"),
    (["wheel", "--load", "10", "--sinkage", "0.01", "--slip", "0"], "--sinkage"),
    (["wheel", "--slip", "0"], "--load"),
    (["wheel", "--soil", "mud", "--load", "10", "--slip", "0"], "soil"),
    (["wheel", "--wheel", "tank", "--load", "10", "--slip", "0"], "wheel"),
    (["wheel", "--load", "10", "--slip", "0", "--model", "fem"], "--model"),
    (["wheel", "--load", "10", "--slip", "0", "--sharpness", "2"], "--smooth"),
    (["wheel", "--load", "10", "--slip", "0", "--smooth", "--sharpness", "0"], "--sharpness"),
    (["wheel", "--load", "10", "--slip", "nan"], "slip_ratio"),
    (["wheel", "--load", "ten", "--slip", "0"], "--load"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, field):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and field in err
    assert "Traceback" not in err


def test_unbalanced_load_is_not_carried(capsys):
    """A locked wheel in toyoura sand cannot carry 50 N below its axle: the CLI says so and exits 1."""
    assert main(["wheel", "--soil", "toyoura", "--load", "50", "--slip", "-1", "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.err.startswith("not carried: ") and "50 N" in captured.err
    json.loads(captured.out)
