"""scripts/reproduce_paper.py --quick: every figure written, the insight numbers in the doc block."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load_script():
    spec = importlib.util.spec_from_file_location("reproduce_paper", ROOT / "scripts" / "reproduce_paper.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_quick_run_writes_figures_and_doc(tmp_path, capsys):
    mod = load_script()
    doc = tmp_path / "trench.md"
    doc.write_text("# kept heading\n\nhand-written text\n")
    assert mod.main(["--out", str(tmp_path), "--quick"]) == 0
    for name in ("shapes", "fig6", "fig7", "fig8", "fig9a", "fig9b"):
        assert (tmp_path / "figures" / f"trench_{name}.png").read_bytes()[:4] == b"\x89PNG"
    text = doc.read_text()
    assert text.startswith("# kept heading\n\nhand-written text")  # only the marked block is replaced
    assert text.count(mod.BEGIN) == 1 and text.count(mod.END) == 1
    assert "Deepest sinkage near beta = 0" in text and "correlation of depth with effort" in text
    assert "| 1 | >= 3 deg |" in text
    mod.write_doc(doc, "regenerated")  # idempotent: the block is replaced, not appended
    again = doc.read_text()
    assert again.count(mod.BEGIN) == 1 and "regenerated" in again and "Deepest sinkage" not in again
    assert again.startswith("# kept heading\n\nhand-written text")
    capsys.readouterr()


def test_tractive_effort_is_the_resistance_along_travel():
    import numpy as np

    mod = load_script()
    w = {"Fx": np.array([1.0, 1.0]), "Fy": np.array([0.0, 2.0]), "bulldozing": np.array([0.5, 0.0])}
    beta = np.array([0.0, np.pi / 2])
    # beta = 0: pull 1 N minus 0.5 N bulldozing -> needs -0.5 N; beta = 90 deg: the axle force opposes travel
    assert np.allclose(mod.tractive_effort(w, beta), [-0.5, 2.0])
