"""What a batch did: :class:`BatchReport`, ``DIR/summary.csv`` and the summary PNGs."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from planner.batch.plots import write_summary_plots
from planner.io import atomic_write_text


SUMMARY_CSV = "summary.csv"

#: Summary columns before the sweep's grid values (units in the names).
COLUMNS = ("name", "status", "objective", "depth_error_mm", "min_traction_margin_N", "iterations",
           "wall_time_s", "solve_time_s", "target_depth_mm", "achieved_depth_mm", "solver_built", "message")



@dataclass
class BatchReport:
    """What a batch did: every problem's record (input order), how many were skipped, the summary files."""

    records: list[dict]
    skipped: int
    paths: dict[str, Path]
    interrupted: bool = False

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.records:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out

    @property
    def all_success(self) -> bool:
        return all(r["status"] == "success" for r in self.records)

    def summary_line(self) -> str:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(self.counts().items()))
        skipped = f" ({self.skipped} already solved, skipped)" if self.skipped else ""
        return f"{len(self.records)} problem(s): {counts}{skipped}"



def summary_csv(records: list[dict]) -> str:
    """CSV text of the records: :data:`COLUMNS` then one column per sweep grid path (empty: not a value)."""
    grid: list[str] = []
    for r in records:
        grid += [k for k in r.get("values", {}) if k not in grid]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*COLUMNS[:2], *grid, *COLUMNS[2:]])
    for r in records:
        row = [_cell(r.get(c)) for c in COLUMNS]
        w.writerow([*row[:2], *[_cell(r.get("values", {}).get(k)) for k in grid], *row[2:]])
    return buf.getvalue()



def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)



def write_summary(records: list[dict], out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """``DIR/summary.csv`` and (``plots``) the summary PNGs; their paths by name."""
    out = Path(out_dir)
    paths = {SUMMARY_CSV: atomic_write_text(out / SUMMARY_CSV, summary_csv(records))}
    if plots and records:
        paths.update(write_summary_plots(records, out))
    return paths


__all__ = ["SUMMARY_CSV", "COLUMNS", "BatchReport", "summary_csv", "write_summary"]
