"""The ``trenchplan calibrate`` job: fit, then the fitted soil file, the report and the figures beside it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from dynamics.params import Soil, Wheel
from planner.calibration.fit import FitSettings, check_names, cross_validate, fit
from planner.calibration.report import plot_force_slip, plot_parity, report_text
from planner.calibration.trials import load_trials
from planner.io import atomic_savefig, atomic_write_text, check_output_file
from planner.spec.soil import write_soil_file


def calibrate_file(trials_path: str, wheel: Wheel, base: Soil, names, out: str, *,
                   settings: FitSettings = FitSettings(), cross_validation: bool = False,
                   name: str | None = None, progress: bool | None = None, base_label: str | None = None) -> dict:
    """The ``trenchplan calibrate`` job: fit, write the soil file, the report and the plots.

    ``base_label``: what the report, the plots and the fitted soil's source call the base soil
    (default its name). The CLI gives its ``--soil`` argument: a soil file named after the
    preset it modifies would otherwise be called by the preset's name, and the recorded command
    would not reproduce the fit.

    ``progress``: a progress bar over the fits (starts, and per left-out angle) on
    stderr with a line per start and per left-out angle; None: when stderr is a
    terminal.

    Files (atomically): ``out`` (the fitted soil, :mod:`planner.spec.soil`),
    ``<out stem>_report.md``, ``<out stem>_parity.png``,
    ``<out stem>_force_slip.png``. Every place is checked before the fit, and
    the soil file is written last (an interrupted run leaves no fitted soil
    without its report). Returns {"result", "report", "paths"}.
    """
    outp = Path(out)
    stem = outp.with_suffix("")
    places = {"report": Path(f"{stem}_report.md"), "parity": Path(f"{stem}_parity.png"),
              "force_slip": Path(f"{stem}_force_slip.png")}
    check_output_file(outp, "--out", (".yaml", ".yml"))
    for key, place in places.items():  # before: a folder named like the report failed after the whole fit
        check_output_file(place, f"--out's {key}", (place.suffix,))
    trials = load_trials(trials_path)
    names = check_names(base, names)
    name = name or outp.stem
    base_label = base_label or base.name
    source = (f"trenchplan calibrate {trials_path} --wheel {wheel.name} --soil {base_label} "
              f"--fit {','.join(names)}")
    show = sys.stderr.isatty() if progress is None else progress
    folds = len(np.unique(trials.slip_angle_deg)) if cross_validation else 0
    with tqdm(total=settings.starts * (1 + folds), disable=not show, unit="fit", file=sys.stderr,
              dynamic_ncols=True) as bar:
        def on_step(line: str, advance: int) -> None:
            bar.update(advance)
            if show:
                bar.write(line, file=sys.stderr)

        result = fit(trials, wheel, base, names, settings=settings, name=name, source=source, on_step=on_step)
        cv = (cross_validate(trials, wheel, base, names, settings=settings, on_step=on_step)
              if cross_validation else None)
    report = report_text(trials, wheel, base, result, settings, cv, base_label)
    paths = {"report": atomic_write_text(places["report"], report)}
    fig = plot_parity(trials, result.base_prediction, result.prediction, (base_label, name))
    paths["parity"] = atomic_savefig(fig, places["parity"])
    plt.close(fig)
    fig = plot_force_slip(trials, wheel, {base_label: base, name: result.soil})
    paths["force_slip"] = atomic_savefig(fig, places["force_slip"])
    plt.close(fig)
    paths["soil"] = write_soil_file(outp, result.soil, f"Soil fitted by {source}\n"
                                                       f"(exact-model objective {result.objective:.6g}; report "
                                                       f"{stem.name}_report.md)")
    return {"result": result, "report": report, "paths": paths, "cross_validation": cv}


__all__ = ["calibrate_file"]
