"""SIGINT and SIGTERM against a real ``trenchplan`` process (issue 11, item 10).

Before: SIGINT inside IPOPT became a CasADi warning and the solve went on to
"success"; SIGINT elsewhere printed a KeyboardInterrupt traceback; SIGTERM
while a PNG was written left ``.NAME.XXXX.tmp`` files. Now: one line, exit 130
/ 143, no temporary file, and no result.json unless the folder is complete.
Each test is bounded (a timeout on every wait) and takes a few seconds.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RAMP = (ROOT / "problems" / "depth-ramp.yaml").read_text()
TINY = (ROOT / "tests" / "data" / "tiny.yaml").read_text()
TIMEOUT = 120  # s, a bound on every wait (each test takes a few seconds)

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def trenchplan(*args: str) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-c", "import sys; from planner.cli import main; sys.exit(main())",
                             *args], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp"))


@pytest.mark.slow
def test_sigint_while_ipopt_runs_stops_with_one_line_and_130(tmp_path):
    spec = tmp_path / "ramp.yaml"
    spec.write_text(RAMP.replace("stations: 21", "stations: 120"))  # the full NLP runs for seconds
    out = tmp_path / "out"
    proc = trenchplan("solve", str(spec), "--out", str(out), "--progress")
    lines = []
    for line in proc.stderr:  # the one-station anchor runs are done: the full NLP starts now
        lines.append(line)
        if "anchors" in line:
            break
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    sent = time.monotonic()
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130, (stdout, stderr)
    assert time.monotonic() - sent < 20  # promptly: not after the rest of the multi-start
    assert stderr.strip() == "trenchplan: interrupted by SIGINT; stopped", stderr
    assert "success" not in stdout and not out.exists()


@pytest.mark.slow
def test_sigterm_while_files_are_written_leaves_no_temporary_file_and_no_result_json(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.json").write_text((ROOT / "tests" / "data" / "result_tiny.json").read_text())  # a stale run
    proc = trenchplan("solve", str(spec), "--out", str(out))
    deadline = time.monotonic() + TIMEOUT
    while not leftovers(out) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.001)  # until a file is being written
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 143, (stdout, stderr)
    assert stderr.strip() == "trenchplan: interrupted by SIGTERM; stopped", stderr
    assert leftovers(out) == []
    assert not (out / "result.json").exists()  # neither the stale one nor a new one beside partial files
    # and the folder reads as not done
    plot = trenchplan("plot", str(out / "result.json"))
    _, err = plot.communicate(timeout=TIMEOUT)
    assert plot.returncode == 2 and "no such result file" in err


def test_a_closed_output_pipe_is_exit_141_without_a_traceback():
    proc = trenchplan("wheel", "--load", "10", "--slip", "0.5")
    proc.stdout.close()  # as `trenchplan wheel ... | head -0` would, before the table is printed
    _, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 141 and stderr == "", stderr


# A signal that arrives inside a CasADi call can surface as that call's own error: SWIG turns the
# handler's exception into "Wrong number or type of arguments for overloaded function". Seen under
# load: a batch worker stopped by SIGTERM recorded its problem as an "error" with that message, and
# the rerun test found a record without its result.json. The pending signal must win.
def _swig_error_after_a_signal(signum):
    import planner.interrupts as interrupts

    def fake(*args, **kwargs):
        interrupts._pending = signum  # what the handler records before its exception is swallowed
        raise NotImplementedError("Wrong number or type of arguments for function 'Function_call'.")

    return fake


def test_an_error_raised_while_a_signal_is_pending_is_the_interrupt_in_the_cli(monkeypatch, capsys):
    import planner.commands.wheel as wheel_command
    from planner.cli import main

    monkeypatch.setattr(wheel_command, "run", _swig_error_after_a_signal(signal.SIGINT))
    assert main(["wheel", "--load", "10", "--slip", "0.2"]) == 130
    err = capsys.readouterr().err
    assert err == "trenchplan: interrupted by SIGINT; stopped\n"


def test_an_error_raised_while_a_signal_is_pending_is_not_recorded_as_the_problems_error(tmp_path, monkeypatch):
    import planner.batch as batch
    import planner.batch.worker as worker  # where solve_job looks solve_spec up
    from planner.interrupts import Interrupted, handle_interrupts

    job = batch.Job(name="tiny", spec=str(tmp_path / "tiny.yaml"), out=str(tmp_path / "out"), sha="x")
    (tmp_path / "out").mkdir()
    monkeypatch.setattr(worker, "solve_spec", _swig_error_after_a_signal(signal.SIGTERM))
    with handle_interrupts((signal.SIGTERM,)), pytest.raises(Interrupted) as info:
        batch.solve_job(job)
    assert info.value.exit_status == 143
    assert not (tmp_path / "out" / batch.RECORD).exists()
    monkeypatch.setattr(worker, "solve_spec", lambda *a, **k: (_ for _ in ()).throw(ValueError("bad spec")))
    assert batch.solve_job(job)["status"] == "error"  # without a signal an error is the problem's
