"""`trenchplan calibrate`, the trials file, soil files (`soil: {file:}`, `--soil file.yaml`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dynamics.params import DEG
from dynamics.presets import soil, wheel
from planner.calibration import (FIT_RANGES, CalibrationInputError, FitSettings, Trials, fit, load_trials,
                               lowest_sinkage, predict, rms_rows, within_exponent_limit)
from planner.cli import main
from planner.spec.soil import SoilFileError, load_soil_file, soil_from_argument, write_soil_file

ROOT = Path(__file__).resolve().parents[1]
TRIALS = ROOT / "data" / "wheel_testbed_trials.csv"
WHEEL = wheel("k10-testbed")
HEADER = "slip_angle_deg,slip_ratio,load_N,Fx_N,Fy_N,sinkage_mm\n"


def synthetic(soil_, angles=(0, 45), slips=(-0.5, 0.0, 0.4, 0.8), load=15.0) -> Trials:
    """Trials measured on the exact reference model itself."""
    b, s = (a.ravel() for a in np.meshgrid(np.radians(angles), slips, indexing="ij"))
    t = Trials(slip_angle=b, slip_ratio=s, load=np.full(b.shape, load), Fx=0 * b, Fy=0 * b, sinkage=0 * b)
    p = predict(soil_, WHEEL, t)
    return Trials(slip_angle=b, slip_ratio=s, load=t.load, Fx=p["Fx"], Fy=p["Fy"], sinkage=p["sinkage"])


def write_csv(path: Path, t: Trials) -> Path:
    rows = "".join(f"{a / DEG:g},{s:.6f},{w:.6f},{fx:.6f},{fy:.6f},{z * 1e3:.6f}\n"
                   for a, s, w, fx, fy, z in zip(t.slip_angle, t.slip_ratio, t.load, t.Fx, t.Fy, t.sinkage))
    path.write_text("# synthetic trials\n" + HEADER + rows)
    return path


def test_shipped_trials_load():
    t = load_trials(str(TRIALS))
    assert len(t) == 108
    assert sorted(set(t.slip_angle_deg)) == [0, 30, 60, 90]
    assert "k = 8e3 kN/m^(n+2)" in t.header  # the authors' calibration travels with the data
    assert 0.01 < t.sinkage.min() < t.sinkage.max() < 0.1


@pytest.mark.parametrize("text, match", [
    ("a,b\n1,2\n", "first data line"),
    (HEADER + "0,0.1,x,1,1,1\n", "not numeric"),
    (HEADER + "120,0.1,10,1,1,1\n", "slip_angle_deg = 120"),
    (HEADER + "0,0.1,-3,1,1,1\n", "load_N"),
    (HEADER, "no trials"),
])
def test_bad_trials_files_are_one_line_errors(tmp_path, text, match):
    p = tmp_path / "t.csv"
    p.write_text(text)
    with pytest.raises(CalibrationInputError, match=match):
        load_trials(str(p))


@pytest.mark.slow
def test_lowest_sinkage_carries_the_load_and_is_the_lowest_root():
    t = synthetic(soil("testbed-sand"))
    z = lowest_sinkage(soil("testbed-sand"), WHEEL, t)
    p = predict(soil("testbed-sand"), WHEEL, t)
    assert p["carried"].all()
    np.testing.assert_allclose(p["Fz"], t.load, rtol=1e-9)
    # no shallower sinkage carries the load
    from dynamics.wheel import evaluate_wheel
    below = evaluate_wheel(soil("testbed-sand"), WHEEL, slip_ratio=t.slip_ratio[:, None],
                           slip_angle=t.slip_angle[:, None], sinkage=z[:, None] * np.linspace(0.05, 0.999, 30),
                           model="reference")["Fz"]
    assert np.all(below < t.load[:, None])


@pytest.mark.slow
def test_fit_recovers_the_parameters_that_made_the_trials():
    truth = soil("testbed-sand").replace(k_phi=5.0e6, friction_angle=34 * DEG)
    t = synthetic(truth)
    base = soil("testbed-sand")
    res = fit(t, WHEEL, base, ["k_phi", "friction_angle"], settings=FitSettings(starts=1))
    assert res.soil.k_phi == pytest.approx(5.0e6, rel=0.03)
    assert res.soil.friction_angle / DEG == pytest.approx(34.0, abs=0.3)
    before, after = rms_rows(t, predict(base, WHEEL, t))[-1], rms_rows(t, res.prediction)[-1]
    assert after["Fx"] < 0.1 * before["Fx"] and after["Fy"] < 0.1 * before["Fy"]
    assert all(FIT_RANGES[n].lo <= getattr(res.soil, n) <= FIT_RANGES[n].hi for n in res.names)


def test_a_solution_past_the_exponent_limit_is_pulled_back_onto_it():
    """IPOPT's constraint tolerance let 2.811 > 2.8 through, which Soil refused (the whole fit aborted)."""
    from dynamics.params import MAX_EXPONENT

    base = soil("testbed-sand")
    inside = {"sinkage_exponent": 1.5, "exponent_braking": 0.3, "exponent_lateral": 0.9}
    assert within_exponent_limit(base, inside) == (inside, 0.0)
    past = {"sinkage_exponent": 1.5, "exponent_driving": 0.2, "exponent_braking": 0.35, "exponent_lateral": 0.961}
    v, excess = within_exponent_limit(base, past)
    assert excess == pytest.approx(0.011, abs=1e-9)
    assert v["exponent_lateral"] == pytest.approx(0.95, abs=1e-8)  # the slip-angle term gives way first
    assert {k: v[k] for k in ("sinkage_exponent", "exponent_driving", "exponent_braking")} == \
        {"sinkage_exponent": 1.5, "exponent_driving": 0.2, "exponent_braking": 0.35}
    fitted = base.replace(**v)  # valid now
    assert fitted.largest_exponent <= MAX_EXPONENT
    # without the lateral term fitted, the larger slip term gives way, then n0
    v, _ = within_exponent_limit(base.replace(exponent_lateral=0.0), {"sinkage_exponent": 2.0, "exponent_braking": 0.9,
                                                                      "exponent_driving": 0.1})
    assert v["exponent_braking"] == pytest.approx(0.8, abs=1e-8) and v["exponent_driving"] == 0.1
    v, _ = within_exponent_limit(base, {"sinkage_exponent": 2.9})  # the base's n2 = 0.74 stays
    assert v["sinkage_exponent"] == pytest.approx(2.8 - 0.74, abs=1e-8)


def test_the_testbed_fit_list_is_the_one_the_preset_and_the_readme_name():
    from planner.calibration import TESTBED_FIT

    fit_list = ",".join(TESTBED_FIT)
    assert f"--fit {fit_list}" in soil("testbed-calibrated").source.replace(",\n", ",")
    readme = (Path(__file__).resolve().parents[1] / "docs" / "calibration.md").read_text()
    assert f"--fit {fit_list} " in readme


def test_fit_names_the_parameter_listed_twice():
    with pytest.raises(CalibrationInputError, match="fit lists k_phi twice: allowed each parameter once"):
        fit(synthetic(soil("testbed-sand")), WHEEL, soil("testbed-sand"), ["k_phi", "c1", "k_phi"])


def test_fit_rejects_unknown_parameter_names():
    with pytest.raises(CalibrationInputError, match="fit = 'colour' is unknown"):
        fit(synthetic(soil("testbed-sand")), WHEEL, soil("testbed-sand"), ["colour"])


def test_soil_file_round_trip_and_use(tmp_path):
    s = soil("testbed-calibrated")
    path = write_soil_file(tmp_path / "s.yaml", s, "a comment\nsecond line")
    assert path.read_text().startswith("# a comment\n# second line\n")
    back = load_soil_file(path)
    for k in s.__dataclass_fields__:
        a, b = getattr(s, k), getattr(back, k)
        assert a == pytest.approx(b, rel=1e-12) if isinstance(a, float) else a == b, k
    assert soil_from_argument(str(path)) == back
    assert soil_from_argument("lunar") == soil("lunar")


@pytest.mark.parametrize("text, match", [
    ("cohesion: [1]\n", "cohesion"),
    ("preset: lunar\ncohesion: -5\n", "cohesion"),
    ("friction_angle_deg: 30\n", "missing"),
    ("file: other.yaml\n", "cannot name another file"),
    ("- 1\n", "mapping"),
])
def test_bad_soil_files_are_one_line_errors(tmp_path, text, match):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(SoilFileError, match=match):
        load_soil_file(p)


def test_spec_takes_a_soil_file_relative_to_the_spec(tmp_path):
    from planner.spec import load_problem

    write_soil_file(tmp_path / "fitted.yaml", soil("testbed-calibrated"))
    spec = (ROOT / "problems" / "k10-rear.yaml").read_text()
    lines = [ln for ln in spec.splitlines() if not ln.startswith("soil:")]
    (tmp_path / "p.yaml").write_text("soil: {file: fitted.yaml, cohesion: 123}\n" + "\n".join(lines) + "\n")
    problem = load_problem(tmp_path / "p.yaml")
    assert problem.soil.k_phi == soil("testbed-calibrated").k_phi
    assert problem.soil.cohesion == 123
    (tmp_path / "q.yaml").write_text("soil: {file: missing.yaml}\n" + "\n".join(lines) + "\n")
    assert main(["solve", str(tmp_path / "q.yaml"), "--out", str(tmp_path / "o")]) == 2


def test_cli_wheel_takes_a_soil_file(tmp_path, capsys):
    write_soil_file(tmp_path / "s.yaml", soil("lunar"))
    assert main(["wheel", "--soil", str(tmp_path / "s.yaml"), "--load", "10", "--slip", "0.2", "--json"]) == 0
    from_file = capsys.readouterr().out
    assert main(["wheel", "--soil", "lunar", "--load", "10", "--slip", "0.2", "--json"]) == 0
    assert capsys.readouterr().out == from_file
    assert main(["wheel", "--soil", str(tmp_path / "none.yaml"), "--load", "10", "--slip", "0.2"]) == 2
    assert "no such soil file" in capsys.readouterr().err
    assert main(["wheel", "--soil", str(tmp_path), "--load", "10", "--slip", "0.2"]) == 2  # a folder, not a preset
    err = capsys.readouterr().err
    assert "is a folder: allowed a preset name or a soil file" in err and err.count("\n") == 1


@pytest.mark.slow
def test_cli_calibrate_writes_soil_report_and_plots(tmp_path, capsys):
    truth = soil("testbed-sand").replace(k_phi=5.0e6)
    csv = write_csv(tmp_path / "t.csv", synthetic(truth, angles=(30,), slips=(-0.3, 0.2, 0.6)))
    out = tmp_path / "fit" / "soil.yaml"
    code = main(["calibrate", str(csv), "--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "k_phi",
                 "--out", str(out), "--starts", "1"])
    assert code == 0
    text = capsys.readouterr().out
    assert "| 30 deg |" in text and "not carried" in text
    fitted = load_soil_file(out)
    assert fitted.k_phi == pytest.approx(5.0e6, rel=0.03) and fitted.name == "soil"
    for suffix in ("_report.md", "_parity.png", "_force_slip.png"):
        assert (out.parent / f"soil{suffix}").stat().st_size > 0
    assert main(["calibrate", str(csv), "--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "k_phi,nope",
                 "--out", str(out)]) == 2
    assert "fit = 'nope' is unknown" in capsys.readouterr().err
    assert not math.isnan(fitted.k_phi)


@pytest.mark.slow
def test_cli_calibrate_from_a_soil_file_calls_the_base_by_the_file_and_records_a_command_that_reproduces(
        tmp_path, capsys):
    truth = soil("testbed-sand").replace(k_phi=5.0e6)
    csv = write_csv(tmp_path / "t.csv", synthetic(truth, angles=(30,), slips=(-0.3, 0.6)))
    base = tmp_path / "modified.yaml"
    base.write_text("preset: testbed-sand\nk_phi: 4.0e6\n")  # keeps the preset's name
    out = tmp_path / "fit.yaml"
    assert main(["calibrate", str(csv), "--wheel", "k10-testbed", "--soil", str(base), "--fit", "k_phi",
                 "--out", str(out), "--starts", "1"]) == 0
    report = capsys.readouterr().out
    assert f"base soil {base};" in report and "testbed-sand" not in report.split("| parameter |")[0]
    assert f"--soil {base} --fit k_phi" in load_soil_file(out).source


@pytest.mark.slow
def test_cli_calibrate_progress_is_a_line_per_start_and_per_left_out_angle_on_stderr(tmp_path, capsys):
    truth = soil("testbed-sand").replace(k_phi=5.0e6)
    csv = write_csv(tmp_path / "t.csv", synthetic(truth, angles=(30, 60), slips=(-0.3, 0.6)))
    args = ["calibrate", str(csv), "--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "k_phi",
            "--out", str(tmp_path / "s.yaml"), "--starts", "2", "--cross-validate"]
    assert main(args + ["--progress"]) == 0
    captured = capsys.readouterr()
    lines = [ln for ln in captured.err.replace("\r", "\n").splitlines() if ln.startswith(("start", "30", "60"))]
    assert [ln.split(":")[0] for ln in lines] == [
        "start 1/2", "start 2/2", "30 deg left out, start 1/2", "30 deg left out, start 2/2", "30 deg left out",
        "60 deg left out, start 1/2", "60 deg left out, start 2/2", "60 deg left out"]
    assert "exact objective" in lines[0] and "RMS Fx" in lines[4]
    assert "start 1/2" not in captured.out  # the report on stdout is unchanged
    assert main(args + ["--no-progress"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_a_fit_worse_than_its_base_soil_on_the_exact_model_says_so_and_exits_1(tmp_path, capsys):
    # Two parameters from the authors' calibration: IPOPT's optimum on the smooth closed form (sinkages
    # free) scores worse on the exact reference model than the base soil it started from (75232 against
    # 67141 when this was written); the files are written, the report and stderr say so, exit 1.
    out = tmp_path / "s.yaml"
    code = main(["calibrate", str(ROOT / "data" / "wheel_testbed_trials.csv"), "--wheel", "k10-testbed",
                 "--soil", "testbed-sand", "--fit", "k_phi,shear_modulus_x", "--out", str(out), "--starts", "1"])
    captured = capsys.readouterr()
    report = (tmp_path / "s_report.md").read_text()
    fitted, base = (float(v) for v in report.split("fitted soil scores ")[1].split(" (the same")[0]
                    .split(" against the base soil's "))
    assert code == 1 and fitted > base
    assert "**Not an improvement:" in report.split("| parameter |")[0]
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("trenchplan calibrate: not an improvement: ")
    assert out.is_file()


@pytest.mark.slow
def test_the_slip_angle_figure_script_draws_the_model_between_the_measured_angles(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("plot_sa", ROOT / "scripts" / "plot_testbed_slip_angle.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / "wheel_testbed_slip_angle.png").stat().st_size > 10_000
    trials = load_trials(ROOT / "data" / "wheel_testbed_trials.csv")
    curves = mod.model_curves(trials)
    for slip, c in curves.items():
        near = np.abs(trials.slip_ratio - slip) < 0.02
        for a in (0.0, 30.0, 60.0, 90.0):  # the line's load is the trials' mean load at each measured angle
            i = int(np.flatnonzero(mod.BETAS_DEG == a)[0])
            assert c["load"][i] == pytest.approx(trials.load[near & (trials.slip_angle_deg == a)].mean())
        assert abs(c["Fy"][0]) < 1e-6 and np.all(c["carried"])  # no lateral force at 0 deg; every state carried
    # the locked wheel resists sideways more than the rolling one at every slip angle between
    assert np.all(curves[-1.0]["Fy"][5:86] > curves[0.0]["Fy"][5:86])
