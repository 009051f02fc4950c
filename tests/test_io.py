"""Atomic output: nothing is half-written and no temporary file is left behind."""

import json

import pytest

from planner.io import atomic_write, atomic_write_json


def test_write_then_rename(tmp_path):
    p = atomic_write_json(tmp_path / "sub" / "r.json", {"a": 1})
    assert json.loads(p.read_text()) == {"a": 1}
    assert [f.name for f in p.parent.iterdir()] == ["r.json"]
    assert p.stat().st_mode & 0o044, "outputs are readable by others, as a plain open() would make them"


def test_failure_keeps_old_file_and_leaves_no_temp(tmp_path):
    p = tmp_path / "r.json"
    p.write_text("old")

    def boom(f):
        f.write("partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(p, boom)
    assert p.read_text() == "old"
    assert [f.name for f in tmp_path.iterdir()] == ["r.json"]


def test_interrupt_inside_a_deferred_section_is_raised_when_it_ends(tmp_path):
    """The handler holds the signal back while a temporary file is created or removed, then raises."""
    import os
    import signal

    from planner.interrupts import Interrupted, deferred, handle_interrupts

    reached = []
    with handle_interrupts():
        with pytest.raises(Interrupted) as exc:
            with deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):  # the Python-level handler runs between bytecodes
                    pass
                reached.append("end of the section")
        assert exc.value.exit_status == 143
    assert reached == ["end of the section"]
