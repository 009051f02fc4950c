"""``trenchplan profile``: JSON contract, smooth and load options, PNG output, one-line errors."""

from __future__ import annotations

import json

import pytest

from dynamics.params import DEG
from dynamics.presets import soil, wheel
from dynamics.trench import PROFILE_JSON_KEYS, trench_profile
from planner.cli import main

BASE = ["profile", "--soil", "icra2019", "--wheel", "k10-mini", "--slip", "0.5", "--slip-angle-deg", "45"]


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_profile_in_si(capsys):
    code, out, err = run(capsys, *BASE, "--sinkage", "0.015", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert list(data) == list(PROFILE_JSON_KEYS)
    ref = trench_profile(soil("icra2019"), wheel("k10-mini"), 0.015, 0.5, 45 * DEG)
    assert data["depth"] == pytest.approx(ref.depth) and data["shape"] == ref.shape
    assert data["y"] == pytest.approx(list(ref.y)) and len(data["y"]) == len(data["z"])
    assert 0 < data["depth"] <= 0.015 and abs(data["net_area"]) < 1e-12


def test_smooth_flag_is_close_to_exact(capsys):
    _, out, _ = run(capsys, *BASE, "--sinkage", "0.015", "--json")
    _, out_s, _ = run(capsys, *BASE, "--sinkage", "0.015", "--json", "--smooth")
    ex, sm = json.loads(out), json.loads(out_s)
    assert sm["depth"] == pytest.approx(ex["depth"], abs=3e-4)
    assert sm["width"] == pytest.approx(ex["width"], abs=1e-3)


def test_load_takes_sinkage_from_the_wheel_model(capsys):
    from dynamics.wheel import evaluate_wheel

    code, out, _ = run(capsys, *BASE, "--load", "10", "--json")
    assert code == 0
    h0 = float(evaluate_wheel(soil("icra2019"), wheel("k10-mini"), slip_ratio=0.5, slip_angle=45 * DEG,
                              load=10.0)["sinkage"])
    ref = trench_profile(soil("icra2019"), wheel("k10-mini"), h0, 0.5, 45 * DEG)
    assert json.loads(out)["depth"] == pytest.approx(ref.depth)


def test_text_output_and_png(capsys, tmp_path):
    png = tmp_path / "section.png"
    code, out, err = run(capsys, *BASE, "--sinkage", "0.015", "--out", str(png))
    assert code == 0 and err == ""
    assert "depth" in out and "shape" in out and "mm" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp"))  # atomic write left no temporary file


@pytest.mark.parametrize("args,field", [
    (["--sinkage", "-0.01"], "sinkage"),
    (["--sinkage", "0.2"], "sinkage"),
    (["--sinkage", "0.01", "--slip-angle-deg", "120"], "slip_angle"),
    (["--sinkage", "0.01", "--slip", "1.5"], "slip_ratio"),
    (["--sinkage", "0.01", "--soil", "mud"], "soil"),
    (["--load", "-3"], "load"),
    (["--sinkage", "0.01", "--load", "10"], "not allowed with"),
    (["--sinkage", "0.01", "--smooth", "--sharpness", "0"], "sharpness"),
    (["--sinkage", "0.01", "--trench-model", "text"], "--trench-model"),
])
def test_bad_input_is_one_line_exit_2(capsys, args, field):
    argv = BASE + args
    # later flags override the base ones (argparse keeps the last value)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert field in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_trench_model_flag_selects_the_reading(capsys):
    """Default reference; --trench-model paper gives the paper reading's profile (they differ here)."""
    args = ["profile", "--sinkage", "0.015", "--slip", "0.5", "--slip-angle-deg", "22.5", "--json"]
    outs = {}
    for flag in ([], ["--trench-model", "reference"], ["--trench-model", "paper"]):
        code, out, _ = run(capsys, *args, *flag)
        assert code == 0
        outs[tuple(flag)] = json.loads(out)
    assert outs[()] == outs[("--trench-model", "reference")]
    for model in ("reference", "paper"):
        ref = trench_profile(soil("icra2019"), wheel("k10-mini"), 0.015, 0.5, 22.5 * DEG, trench_model=model)
        assert outs[("--trench-model", model)]["depth"] == pytest.approx(ref.depth, abs=1e-15)
    assert abs(outs[()]["depth"] - outs[("--trench-model", "paper")]["depth"]) > 1e-3
