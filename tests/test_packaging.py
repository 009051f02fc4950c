"""The package as a user installs it: every subpackage found, one version, --version and --help."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import planner
from planner.cli import EXIT_STATUSES, main

ROOT = Path(__file__).resolve().parents[1]


def test_every_folder_of_python_code_is_a_package():
    """``packages.find`` only finds folders with an ``__init__.py``: a folder without one is left out of the wheel."""
    for top in ("dynamics", "planner"):
        for folder in {p.parent for p in (ROOT / top).rglob("*.py")}:
            if "__pycache__" not in folder.parts:
                assert (folder / "__init__.py").is_file(), f"{folder.relative_to(ROOT)} has no __init__.py"


def test_the_version_is_written_once_and_agrees_with_the_citation():
    text = (ROOT / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in text and "planner._version.__version__" in text
    assert not re.search(r'^version\s*=\s*"', text, re.M), "pyproject.toml writes the version itself"
    assert re.match(r"^\d+\.\d+\.\d+", planner.__version__)
    cff = (ROOT / "CITATION.cff").read_text()
    assert f'version: "{planner.__version__}"' in cff
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def test_version_flag_prints_the_package_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"trenchplan {planner.__version__}"


def test_top_level_help_gives_two_examples_and_every_exit_status(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert out.count("trenchplan solve problems/") >= 2
    for code in EXIT_STATUSES:
        assert re.search(rf"^\s+{code}\s+\S", out, re.M), f"exit status {code} missing from --help"


def test_the_console_script_runs_as_a_module():
    out = subprocess.run([sys.executable, "-m", "planner.cli", "--version"], capture_output=True, text=True,
                         cwd="/", check=True)
    assert out.stdout.strip() == f"trenchplan {planner.__version__}"


def test_the_readme_is_a_first_page_that_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    blocks = re.findall(r"```bash\n(.*?)\n```", text, re.S)
    install_run, install_test = blocks[0], blocks[1]
    assert "pip install ." in install_run and "trenchplan solve problems/" in install_run
    spec = re.search(r"trenchplan solve (problems/\S+\.yaml)", install_run).group(1)
    assert (ROOT / spec).is_file()
    assert "pip install -e '.[test]'" in install_test and "pytest" in install_test
    assert not re.search(r"\bissue \d+|\(issue|20\d\d-\d\d-\d\d", text), "issue numbers or dated notes in the README"
    for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if "://" not in link:
            assert (ROOT / link).exists(), f"the README links to {link}, which does not exist"


def test_the_docs_link_only_to_files_that_exist():
    for doc in (ROOT / "docs").glob("*.md"):
        for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", doc.read_text()):
            if "://" not in link:
                assert (doc.parent / link).exists(), f"{doc.name} links to {link}, which does not exist"


@pytest.mark.slow
def test_the_readme_python_example_runs(monkeypatch):
    """The README's Python block, run as written from the repository root (it solves problems/k10-rear.yaml)."""
    code = re.search(r"```python\n(.*?)\n```", (ROOT / "README.md").read_text(), re.S).group(1)
    assert len(code.splitlines()) <= 12
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["result"].status == "success" and scope["again"].status == "success"
