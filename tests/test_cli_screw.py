"""``trenchplan screw`` and ``trenchplan drill``: JSON equal to the library call, tables with units, and one-line
errors with exit status 2 on bad input."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynamics.branching import Ops
from dynamics.params import DEG
from dynamics.presets import soil
from dynamics.screw.drill import DRILL_OUTPUTS, evaluate_drill
from dynamics.screw.presets import cavity_soil, drill_screw, screw_unit
from dynamics.screw.rover import SCREW_OUTPUTS, evaluate_screw
from planner.cli import COMMANDS, main


def run_json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    out = capsys.readouterr().out
    return json.loads(out, parse_constant=lambda token: pytest.fail(f"non-finite {token} in JSON"))


def test_both_commands_are_registered():
    assert {"screw", "drill"} <= set(COMMANDS)


@pytest.mark.parametrize("model", ["conventional", "synthetic"])
def test_screw_json_is_the_library_call(capsys, model):
    out = run_json(capsys, ["screw", "--eta-deg", "16", "--slip", "0.3", "--model", model])
    assert list(out) == list(SCREW_OUTPUTS)
    lib = evaluate_screw(soil("lunar"), screw_unit("nagaoka-eta16"), sinkage=0.01, slip=0.3, model=model)
    for k in SCREW_OUTPUTS:
        assert out[k] == pytest.approx(float(lib[k]), rel=1e-12, abs=1e-15)


def test_screw_options_reach_the_model(capsys):
    out = run_json(capsys, ["screw", "--eta-deg", "5", "--slip", "0.5", "--sinkage", "0.02", "--slip-angle-deg",
                            "-10", "--c3", "0.8", "--single", "--smooth", "--sharpness", "3"])
    unit = screw_unit("nagaoka-eta16").replace(slope_angle=5 * DEG, rear_angle_ratio=0.8)
    lib = evaluate_screw(soil("lunar"), unit, sinkage=0.02, slip=0.5, slip_angle=-10 * DEG, single=True,
                         ops=Ops.smooth(3.0))
    for k in SCREW_OUTPUTS:
        assert out[k] == pytest.approx(float(lib[k]), rel=1e-12, abs=1e-15)
    assert out["sinkage"] == pytest.approx(0.02 + 0.5 * soil("lunar").slip_sinkage)


def test_screw_table_has_units(capsys):
    assert main(["screw", "--slip", "0.3"]) == 0
    text = capsys.readouterr().out
    for label in ("drawbar pull Fx", "lateral force Fy", "driving torque T", " N m", " mm", " deg", "dual-unit rover"):
        assert label in text


def test_drill_json_is_the_library_call(capsys):
    out = run_json(capsys, ["drill", "--depth", "0.3", "--rpm", "120", "--speed", "0.01"])
    assert list(out) == list(DRILL_OUTPUTS)
    lib = evaluate_drill(cavity_soil("quartz-sand"), drill_screw("ssd"), depth=0.3, rotation_speed=2.0,
                         penetration_speed=0.01)
    for k in DRILL_OUTPUTS:
        assert out[k] == pytest.approx(float(lib[k]), rel=1e-12, abs=1e-15)
    assert out["power"] == pytest.approx(2 * math.pi * 2.0 * out["torque"])


def test_drill_table_has_units_and_takes_a_wheel_soil(capsys):
    assert main(["drill", "--depth", "0.5", "--soil", "lunar"]) == 0
    text = capsys.readouterr().out
    for label in ("torque M_T", " N m", "thrust", " W", "kPa", "soil lunar"):
        assert label in text


@pytest.mark.parametrize("argv, field", [
    (["screw", "--slip", "1.5"], "slip"),
    (["screw", "--slip", "-0.2"], "slip"),
    (["screw", "--slip", "0.3", "--eta-deg", "95"], "--eta-deg"),
    (["screw", "--slip", "0.3", "--eta-deg", "nan"], "--eta-deg"),
    (["screw", "--slip", "0.3", "--c3", "2"], "--c3"),
    (["screw", "--slip", "0.3", "--sinkage", "0.1"], "sinkage"),
    (["screw", "--slip", "1", "--sinkage", "0.07"], "sinkage h0 + c4 s"),
    (["screw", "--slip", "0.3", "--slip-angle-deg", "60"], "slip_angle"),
    (["screw", "--slip", "0.3", "--model", "fem"], "--model"),
    (["screw", "--slip", "0.3", "--unit", "auger"], "unit"),
    (["screw", "--slip", "0.3", "--soil", "mud"], "soil"),
    (["screw", "--slip", "0.3", "--sharpness", "2"], "--smooth"),
    (["screw", "--slip", "0.3", "--eta-deg", "70", "--model", "synthetic"], "unit.slope_angle"),
    (["screw"], "--slip"),
    (["drill"], "--depth"),
    (["drill", "--depth", "-1"], "depth"),
    (["drill", "--depth", "0.3", "--rpm", "0"], "--rpm"),
    (["drill", "--depth", "0.3", "--speed", "inf"], "--speed"),
    (["drill", "--depth", "0.3", "--screw", "auger"], "screw"),
    (["drill", "--depth", "0.3", "--soil", "mud"], "soil"),
    (["drill", "--depth", "0.3", "--smooth", "--sharpness", "0"], "--sharpness"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, field):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and field in err, err
    assert "Traceback" not in err


NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-0.1, 1.1), st.floats(1e-9, 1e3))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(slip=NUMBERS, sinkage=NUMBERS, eta=NUMBERS, angle=NUMBERS, model=st.sampled_from(["conventional", "synthetic"]))
def test_screw_on_arbitrary_numbers_is_exit_0_or_2_and_finite(capsys, slip, sinkage, eta, angle, model):
    argv = ["screw", "--slip", repr(slip), "--sinkage", repr(sinkage), "--eta-deg", repr(eta), "--slip-angle-deg",
            repr(angle), "--model", model, "--json"]
    status = main(argv)
    cap = capsys.readouterr()
    assert status in (0, 2) and "Traceback" not in cap.err, (argv, cap.err)
    if status == 0:
        assert all(math.isfinite(v) for v in json.loads(cap.out).values()), argv
    else:
        assert cap.err.count("\n") == 1 and not cap.out


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(depth=NUMBERS, rpm=NUMBERS, speed=NUMBERS)
def test_drill_on_arbitrary_numbers_is_exit_0_or_2_and_finite(capsys, depth, rpm, speed):
    argv = ["drill", "--depth", repr(depth), "--rpm", repr(rpm), "--speed", repr(speed), "--json"]
    status = main(argv)
    cap = capsys.readouterr()
    assert status in (0, 2) and "Traceback" not in cap.err, (argv, cap.err)
    if status == 0:
        assert all(math.isfinite(v) for v in json.loads(cap.out).values()), argv
    else:
        assert cap.err.count("\n") == 1 and not cap.out
