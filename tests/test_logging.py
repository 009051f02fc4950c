"""Library diagnostics go through logging; the CLI shows warnings by default, INFO with -v / --progress, none with -q."""

from __future__ import annotations

import logging
import types
from pathlib import Path

import pytest

import planner.run as run
from planner.cli import main

SPEC = str(Path(__file__).parent / "data" / "tiny.yaml")


class _Done:
    success = True

    def summary_line(self) -> str:
        return "done"


def _fake_solve(seen: dict):
    def solve_file(spec, out, *, progress, **kw):
        seen["progress"] = progress
        log = logging.getLogger("planner.schedule.solver")
        log.warning("a fallback taken")
        log.info("  start 1: Solve_Succeeded f = 1")
        log.debug("a detail")
        logging.getLogger("dynamics.wheel").warning("a physics warning")
        return _Done(), {}

    return solve_file


@pytest.mark.parametrize("argv, lines, progress", [
    ([], ["trenchplan: warning: a fallback taken", "trenchplan: warning: a physics warning"], False),
    (["-q"], [], False),
    (["-v"], ["trenchplan: warning: a fallback taken", "  start 1: Solve_Succeeded f = 1",
              "trenchplan: warning: a physics warning"], True),
    (["-vv"], ["trenchplan: warning: a fallback taken", "  start 1: Solve_Succeeded f = 1", "a detail",
               "trenchplan: warning: a physics warning"], True),
])
def test_the_cli_shows_the_library_s_records_at_its_level(monkeypatch, capsys, tmp_path, argv, lines, progress):
    seen: dict = {}
    monkeypatch.setattr(run, "solve_file", _fake_solve(seen))
    assert main([*argv, "solve", SPEC, "--out", str(tmp_path)]) == 0
    cap = capsys.readouterr()
    assert cap.err.splitlines() == lines
    assert seen["progress"] is progress  # -v asks the solver for its progress lines
    assert cap.out.splitlines()[0] == "done"


def test_progress_enables_info_records_and_main_leaves_logging_as_it_found_it(monkeypatch, capsys, tmp_path):
    seen: dict = {}
    monkeypatch.setattr(run, "solve_file", _fake_solve(seen))
    logger = logging.getLogger("planner")
    before = (logger.level, list(logger.handlers), logger.propagate)
    assert main(["solve", SPEC, "--out", str(tmp_path), "--progress"]) == 0
    assert "  start 1: Solve_Succeeded f = 1" in capsys.readouterr().err.splitlines()
    assert seen["progress"] is True
    assert (logger.level, list(logger.handlers), logger.propagate) == before


def test_verbosity_is_given_before_the_command(capsys, tmp_path):
    assert main(["solve", SPEC, "--out", str(tmp_path), "-v"]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert main(["-v", "-q", "solve", SPEC, "--out", str(tmp_path)]) == 2


@pytest.mark.slow
def test_progress_lines_of_a_solve_are_info_records(caplog, tmp_path):
    from planner.schedule import solve
    from planner.spec import load_problem

    problem = load_problem(SPEC)
    with caplog.at_level(logging.INFO, logger="planner"):
        solve(problem, progress=True)
    names = {r.name for r in caplog.records if r.levelno == logging.INFO}
    assert {"planner.schedule.starts", "planner.schedule.solver"} <= names
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="planner"):
        solve(problem)  # not asked: no records at all
    assert not [r for r in caplog.records if r.name.startswith("planner")]


def test_no_module_of_the_library_prints():
    """dynamics/ and planner/ report through logging; only the command line (cli.py, commands/) prints."""
    import ast

    root = Path(__file__).resolve().parents[1]
    offenders = []
    for pkg in ("dynamics", "planner"):
        for f in sorted((root / pkg).rglob("*.py")):
            rel = f.relative_to(root).as_posix()
            if rel == "planner/cli.py" or rel.startswith("planner/commands/"):
                continue
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                    offenders.append(f"{rel}:{node.lineno}")
    assert offenders == []


def test_a_batch_worker_shows_warnings_as_its_command_line_does(monkeypatch):
    from planner import log

    handlers = list(logging.getLogger("planner").handlers)
    monkeypatch.setattr(log.multiprocessing, "parent_process", lambda: None)
    log.worker_to_stderr(logging.INFO)  # in the calling process (an in-process Dask worker): left alone
    assert logging.getLogger("planner").handlers == handlers
    monkeypatch.setattr(log.multiprocessing, "parent_process", lambda: types.SimpleNamespace())
    try:
        log.worker_to_stderr(logging.INFO)
        log.worker_to_stderr(logging.INFO)  # once only
        added = [h for h in logging.getLogger("planner").handlers if h not in handlers]
        assert len(added) == 1 and logging.getLogger("planner").level == logging.INFO
    finally:
        for name in log.LOGGERS:
            lg = logging.getLogger(name)
            lg.handlers = [h for h in lg.handlers if h in handlers]
            lg.setLevel(logging.NOTSET)
