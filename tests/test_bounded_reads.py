"""Every file trenchplan reads is a regular file of bounded size, or one line and exit 2 (planner.io.read_input).

Each kind of input (spec, sweep, soil, result.json, terrain.npz, trials CSV) is fed each kind of bad
file (a FIFO, /dev/zero, a /proc file, a folder, a file over its kind's limit, an unreadable one):
exit 2, one line on stderr, nothing written, and no hang (an alarm ends a test that blocks).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import stat
import subprocess
import sys

import pytest

from helpers import PROBLEMS, ROOT
from planner.cli import main
from planner.errors import SoilFileError, SpecError
from planner.io import INPUT_KINDS, read_input, read_input_text

#: Seconds a bad file may take to be refused (it takes milliseconds; a read without end never ends).
LIMIT_S = 20


@contextlib.contextmanager
def no_hang(seconds: int = LIMIT_S):
    def alarm(signum, frame):
        raise TimeoutError(f"still reading after {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def bad_file(tmp_path, how: str, kind: str):
    """A path of the bad sort ``how`` for an input of ``kind`` (None: not possible here)."""
    p = tmp_path / "bad" / f"input.{'npz' if kind == 'terrain' else 'yaml'}"
    p.parent.mkdir(exist_ok=True)
    if how == "fifo":
        os.mkfifo(p)
    elif how == "folder":
        p.mkdir()
    elif how == "oversize":
        with open(p, "wb") as f:  # sparse: no disk used, the size is refused before any read
            f.truncate(INPUT_KINDS[kind].limit + 1)
    elif how == "unreadable":
        if os.geteuid() == 0:
            return None  # root reads a file whatever its mode (/proc/self/mem stands for it)
        p.write_text("cohesion: 1\n")
        p.chmod(0)
    elif how == "dev-zero":
        return "/dev/zero"
    elif how == "proc-mem":
        return "/proc/self/mem"
    return p


BAD = ["fifo", "dev-zero", "proc-mem", "folder", "oversize", "unreadable"]


def spec_with_soil(tmp_path, soil_file) -> str:
    text = (PROBLEMS / "depth-ramp.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("soil:")]
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"soil: {{file: {soil_file}}}\n" + "\n".join(lines) + "\n")
    return str(spec)


def task_result_beside(tmp_path, terrain) -> str:
    """A task result.json with ``terrain`` as its terrain.npz (a link to it, or the bad file itself)."""
    folder = tmp_path / "res"
    folder.mkdir()
    (folder / "result.json").write_text(json.dumps({"task": "ramp", "passes": []}))
    os.symlink(terrain, folder / "terrain.npz")
    return str(folder / "result.json")


def argv_for(kind: str, bad, tmp_path, out) -> list[str]:
    if kind == "spec":
        return ["solve", str(bad), "--out", str(out)]
    if kind == "sweep":
        return ["batch", str(bad), "--out", str(out)]
    if kind == "soil":
        return ["solve", spec_with_soil(tmp_path, bad), "--out", str(out)]
    if kind == "soil-option":
        return ["profile", "--soil", str(bad), "--sinkage", "0.01", "--slip", "0.2", "--slip-angle-deg", "30",
                "--out", str(out / "x.png")]
    if kind == "result":
        return ["plot", str(bad), "--out", str(out)]
    if kind == "terrain":
        return ["plot", task_result_beside(tmp_path, bad), "--out", str(out)]
    if kind == "trials":
        return ["calibrate", str(bad), "--wheel", "k10-testbed", "--soil", "testbed-sand", "--fit", "cohesion",
                "--out", str(out / "fit.yaml")]
    raise AssertionError(kind)


#: What the CLI reads as each kind (INPUT_KINDS key), for the size limit.
KIND = {"spec": "spec", "sweep": "spec", "soil": "soil", "soil-option": "soil", "result": "result",
        "terrain": "terrain", "trials": "trials"}


@pytest.mark.parametrize("how", BAD)
@pytest.mark.parametrize("kind", list(KIND))
def test_a_bad_input_file_is_one_line_exit_2_and_nothing_is_written(tmp_path, capsys, kind, how):
    bad = bad_file(tmp_path, how, KIND[kind])
    if bad is None:
        pytest.skip("root reads files whatever their mode")
    out = tmp_path / "out"
    with no_hang():
        status = main(argv_for(kind, bad, tmp_path, out))
    err = capsys.readouterr().err.strip()
    assert status == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert (str(bad) if kind != "terrain" else "terrain.npz") in err, err
    assert not out.exists(), sorted(p.name for p in out.iterdir())


def test_the_issue_cases_end_promptly_under_a_fresh_interpreter(tmp_path):
    """``soil: {file: /dev/zero}`` read without end (and ignored SIGTERM); ``/proc/self/mem`` raised OSError."""
    for bad in ("/dev/zero", "/proc/self/mem"):
        code = "import sys; from planner.cli import main; sys.exit(main())"
        res = subprocess.run([sys.executable, "-c", code, "solve", spec_with_soil(tmp_path, bad), "--out",
                              str(tmp_path / "out")], capture_output=True, text=True, cwd=ROOT, timeout=60,
                             env={**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"})
        assert res.returncode == 2, res.stderr
        assert res.stderr.count("\n") == 1 and f"{bad}: " in res.stderr and "soil file" in res.stderr
        assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("how, reason", [("fifo", "a FIFO"), ("folder", "a folder"), ("oversize", "at most 64 KiB"),
                                         ("dev-zero", "a character device"), ("proc-mem", "a /proc or /sys file")])
def test_the_message_says_what_the_file_is_and_what_is_allowed(tmp_path, how, reason):
    bad = bad_file(tmp_path, how, "soil")
    with no_hang(), pytest.raises(SoilFileError) as exc:
        read_input_text(bad, "soil")
    msg = str(exc.value)
    assert reason in msg and "allowed" in msg and "soil file" in msg and "\n" not in msg


def test_a_read_that_fails_is_one_line(tmp_path, monkeypatch):
    """An I/O error while reading (EIO, as /proc/self/mem gives) is the kind's error, not an OSError."""
    p = tmp_path / "s.yaml"
    p.write_text("name: x\n")

    class Failing:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def read(self, n=-1):
            raise OSError(5, "Input/output error")

    real = os.fdopen
    monkeypatch.setattr("planner.io.os.fdopen", lambda fd, mode="r": Failing(real(fd, mode)))
    with pytest.raises(SpecError, match="cannot read this spec file: Input/output error"):
        read_input(p, "spec")


def test_a_file_that_is_not_utf8_or_missing_is_one_line(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(SpecError, match="not UTF-8 text"):
        read_input_text(p, "spec")
    with pytest.raises(SpecError, match="no such spec file"):
        read_input_text(tmp_path / "none.yaml", "spec")
    with pytest.raises(SpecError, match="no such spec file"):
        read_input_text(p / "under-a-file.yaml", "spec")


def test_a_link_to_a_regular_file_reads_and_a_file_at_the_limit_reads(tmp_path):
    target = tmp_path / "t.yaml"
    target.write_bytes(b"a" * INPUT_KINDS["soil"].limit)
    os.symlink(target, tmp_path / "link.yaml")
    assert len(read_input(tmp_path / "link.yaml", "soil")) == INPUT_KINDS["soil"].limit
    assert stat.S_ISLNK(os.lstat(tmp_path / "link.yaml").st_mode)


def test_the_terrain_limit_holds_the_largest_terrain_a_task_writes():
    """z and z0 and a snapshot per working pass, float64 on the largest site: a cable burial's passes are
    at most 100 dig and 100 backfill, a ramp's 100 (planner/tasks/spec.py)."""
    from planner.tasks.spec import MAX_SITE_NODES

    assert INPUT_KINDS["terrain"].limit >= 8 * MAX_SITE_NODES * (2 + 100 + 100)


def test_the_shipped_inputs_are_within_their_limits():
    for spec in [*PROBLEMS.glob("*.yaml"), *PROBLEMS.glob("*/*.yaml")]:
        read_input_text(spec, "spec")
    read_input_text(ROOT / "data" / "wheel_testbed_trials.csv", "trials")
