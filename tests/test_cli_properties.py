"""Property tests of the CLI contract (issue 11): whatever the arguments or the spec text,
exit 0, 1 or 2 only, never a traceback, never a NaN or Infinity token in JSON output.

Bounded: few examples, no deadline, and no heavy solves (the spec strategies are
validated, not solved; the CLI ``solve`` only sees specs that fail validation
or the 3-station spec below).
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynamics.branching import SHARPNESS_MAX, SHARPNESS_MIN
from dynamics.errors import InputError
from dynamics.params import MAX_LOAD, MIN_LOAD, MIN_SINKAGE
from planner.cli import main
from planner.spec import load_spec_text

#: Few examples by default (the suite stays fast); TRENCHPLAN_FUZZ_EXAMPLES=1000 for a longer hunt.
SETTINGS = settings(max_examples=int(os.environ.get("TRENCHPLAN_FUZZ_EXAMPLES", "30")), deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

TINY = (Path(__file__).parent / "data" / "tiny.yaml").read_text()

#: Numbers as a user (or the program itself) might write them.
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-2, 2), st.floats(1e-9, 1e6),
                   st.integers(-10**6, 10**6).map(float))
number_text = st.tuples(floats, st.sampled_from(["{!r}", "{:e}", "{:g}", "{:.3f}", "{:E}", "{:.0f}"])).map(
    lambda t: t[1].format(t[0]))
words = st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=12)

WHEEL_OPTIONS = ["--soil", "--wheel", "--load", "--sinkage", "--slip", "--slip-angle-deg", "--smooth",
                 "--sharpness", "--json", "--model", "--slip-sinkage"]
PROFILE_OPTIONS = ["--soil", "--wheel", "--load", "--sinkage", "--slip", "--slip-angle-deg", "--smooth",
                   "--sharpness", "--json"]
PRESETS = ["icra2019", "lunar", "toyoura", "k10-mini", "reference", "closed-form", "mars"]


def tokens(options):
    return st.lists(st.one_of(st.sampled_from(options), number_text, st.sampled_from(PRESETS), words), max_size=10)


def valued(options, numeric):
    """Mostly well-formed argument lists: each numeric option with a number in any notation."""
    return st.lists(st.one_of(st.tuples(st.sampled_from(numeric), number_text),
                              st.tuples(st.sampled_from(options)), st.tuples(st.just("--soil"),
                                                                               st.sampled_from(PRESETS))),
                    max_size=7).map(lambda groups: [t for g in groups for t in g])


def no_nan_json(text: str) -> None:
    def refuse(token):
        raise AssertionError(f"non-finite token {token} in JSON output")

    for line in text.splitlines():
        if line.startswith("{"):
            json.loads(line, parse_constant=refuse)


def run(capsys, argv) -> tuple[int, str, str]:
    try:
        status = main(argv)
    except SystemExit as exc:  # --help / -h print and exit 0
        status = exc.code
    cap = capsys.readouterr()
    assert status in (0, 1, 2), (argv, status, cap.err)
    assert "Traceback" not in cap.err, (argv, cap.err)
    if status == 2:
        assert len(cap.err.strip().splitlines()) == 1, (argv, cap.err)
    if "--json" in argv and status == 0:
        no_nan_json(cap.out)
    return status, cap.out, cap.err


@SETTINGS
@given(command=st.sampled_from(["wheel", "profile"]), data=st.data())
def test_one_wheel_commands_on_arbitrary_arguments(capsys, command, data):
    options = WHEEL_OPTIONS if command == "wheel" else PROFILE_OPTIONS
    numeric = ["--load", "--sinkage", "--slip", "--slip-angle-deg", "--sharpness"]
    argv = data.draw(st.one_of(tokens(options), valued(options, numeric)))
    run(capsys, [command] + argv)


@SETTINGS
@given(load=floats, slip=floats, angle=floats, smooth=st.booleans(), sharpness=floats,
       model=st.sampled_from(["closed-form", "reference"]))
def test_wheel_json_on_arbitrary_numbers(capsys, load, slip, angle, smooth, sharpness, model):
    argv = ["wheel", "--load", repr(load), "--slip", repr(slip), "--slip-angle-deg", repr(angle), "--json",
            "--model", model] + (["--smooth", "--sharpness", repr(sharpness)] if smooth else [])
    status, out, _ = run(capsys, argv)
    if status == 0:
        assert all(math.isfinite(v) for v in json.loads(out).values())


@SETTINGS
@given(sinkage=floats, load=floats, use_load=st.booleans(), slip=floats, angle=floats)
def test_profile_json_on_arbitrary_numbers(capsys, sinkage, load, use_load, slip, angle):
    given_ = ["--load", repr(load)] if use_load else ["--sinkage", repr(sinkage)]
    run(capsys, ["profile", *given_, "--slip", repr(slip), "--slip-angle-deg", repr(angle), "--json"])


def _replace_number(text: str, index: int, value: str) -> str:
    spans = [m.span() for m in re.finditer(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])", text)]
    a, b = spans[index % len(spans)]
    return text[:a] + value + text[b:]


@SETTINGS
@given(data=st.data())
def test_spec_loader_on_arbitrary_text_and_numbers(data):
    kind = data.draw(st.sampled_from(["number", "insert", "text"]))
    if kind == "number":
        text = _replace_number(TINY, data.draw(st.integers(0, 50)), data.draw(st.one_of(number_text, words)))
    elif kind == "insert":
        lines = TINY.splitlines()
        i = data.draw(st.integers(0, len(lines)))
        lines.insert(i, data.draw(words) + ": " + data.draw(st.one_of(number_text, words)))
        text = "\n".join(lines)
    else:
        text = data.draw(st.text(max_size=200))
    try:
        problem = load_spec_text(text, "fuzz.yaml").to_problem()
    except InputError as exc:
        assert "\n" not in str(exc)
    else:
        assert problem.n_stations <= 5000 and problem.target.depth <= problem.rover.wheel.radius


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=120))
def test_solve_on_arbitrary_spec_text_is_exit_2_with_one_line(capsys, tmp_path, text):
    spec = tmp_path / "fuzz.yaml"
    spec.write_text(text, encoding="utf-8")
    status, _, _ = run(capsys, ["solve", str(spec), "--out", str(tmp_path / "out"), "--no-plots"])
    assert status == 2 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("stations", ["a", "1e3", "0;1", "1.5", "9" * 30])
def test_plot_stations_text_that_is_not_indices(capsys, tmp_path, stations):
    result = Path(__file__).parent / "data" / "result_tiny.json"
    status, _, _ = run(capsys, ["plot", str(result), "--out", str(tmp_path), f"--stations={stations}"])
    assert status == 2 and list(tmp_path.iterdir()) == []


@pytest.mark.slow
@SETTINGS
@given(log_load=st.floats(math.log10(MIN_LOAD), math.log10(MAX_LOAD)), slip=st.floats(-1, 1, exclude_max=True),
       angle=st.floats(-90, 90), sharpness=st.sampled_from([None, SHARPNESS_MIN, 1.0, SHARPNESS_MAX]),
       model=st.sampled_from(["closed-form", "reference"]), sinkage=st.floats(MIN_SINKAGE, 0.048),
       use_load=st.booleans(), soil=st.sampled_from(["icra2019", "lunar", "sandy-loam", "dry-sand"]))
def test_json_is_finite_everywhere_in_the_allowed_ranges(capsys, log_load, slip, angle, sharpness, model, sinkage,
                                                          use_load, soil):
    """Valid inputs, including the ends of every range (a micronewton, a nanometre, the sharpness limits)."""
    given_ = ["--load", repr(10.0 ** log_load)] if use_load else ["--sinkage", repr(sinkage)]
    common = ["--soil", soil, *given_, "--slip", repr(slip), "--slip-angle-deg", repr(angle), "--json"]
    common += ["--smooth", "--sharpness", repr(sharpness)] if sharpness else []
    status, out, err = run(capsys, ["wheel", "--model", model, *common])
    state = json.loads(out)
    # a load the wheel cannot carry (Fz more than 5 % off) is printed and exits 1; any other state exits 0
    carried = not use_load or abs(state["Fz"] - 10.0 ** log_load) <= 0.05 * 10.0 ** log_load
    assert status == (0 if carried else 1), err
    assert carried or err.startswith("not carried: ")
    assert all(math.isfinite(v) for v in json.loads(out).values())
    status, out, err = run(capsys, ["profile", *common])
    assert status in (0, 2), err  # 2: a load that sinks the wheel past the trench model's limit


BATCH_OPTIONS = ["--out", "--workers", "--timeout", "--scheduler", "--dask-local", "--force", "--plots",
                 "--warm-start"]
CALIBRATE_OPTIONS = ["--wheel", "--soil", "--fit", "--out", "--name", "--starts", "--sigma-force",
                     "--sigma-sinkage-mm", "--cross-validate"]


@SETTINGS
@given(data=st.data())
def test_batch_and_calibrate_on_arbitrary_arguments(capsys, tmp_path, monkeypatch, data):
    """The argument checks of the newer commands. No solve or fit can start: the only spec input is an
    empty folder and the only trials file is empty, so every run ends at exit 2 with one line, writing nothing."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "empty").mkdir(exist_ok=True)
    (tmp_path / "trials.csv").write_text("")
    command = data.draw(st.sampled_from(["batch", "calibrate"]))
    if command == "batch":
        numeric = ["--workers", "--timeout"]
        argv = ["batch", "empty", *data.draw(st.one_of(tokens(BATCH_OPTIONS), valued(BATCH_OPTIONS, numeric)))]
    else:
        numeric = ["--starts", "--sigma-force", "--sigma-sinkage-mm"]
        required = ["--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "cohesion", "--out", "fit.yaml"]
        argv = ["calibrate", "trials.csv", *required,
                *data.draw(st.one_of(tokens(CALIBRATE_OPTIONS), valued(CALIBRATE_OPTIONS, numeric)))]
    status, _, _ = run(capsys, argv)
    assert status == 2, argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "trials.csv"]
