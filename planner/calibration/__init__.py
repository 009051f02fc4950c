"""Calibration of soil (and wheel-model) parameters against measured single-wheel trials.

    from planner.calibration import calibrate_file, load_trials, fit
    out = calibrate_file("data/wheel_testbed_trials.csv", wheel, base_soil, ["k_phi", "c1"], "out/soil.yaml")

A weighted least-squares fit of chosen :class:`dynamics.params.Soil` fields to measured
forces and sinkage, solved by IPOPT through the CasADi wheel model the planner uses
(smooth variant), then judged on the exact reference model. Modules: :mod:`.trials`,
:mod:`.model` (the model at the trials), :mod:`.fit`, :mod:`.report`, :mod:`.job`
(``trenchplan calibrate``). The fit and the testbed's numbers: docs/calibration.md.
"""

from planner.calibration.fit import (FIT_RANGES, TESTBED_FIT, FitRange, FitResult, FitSettings, cross_validate, fit,
                                     objective_exact, soil_from_values, within_exponent_limit)
from planner.calibration.job import calibrate_file
from planner.calibration.model import SCAN_FRACTIONS, lowest_sinkage, predict, rms_rows
from planner.calibration.report import (not_carried_lines, not_improved_text, plot_force_slip, plot_parity,
                                        report_text, rms_table)
from planner.calibration.trials import TRIAL_COLUMNS, Trials, load_trials
from planner.errors import CalibrationInputError

__all__ = ["TRIAL_COLUMNS", "CalibrationInputError", "Trials", "load_trials", "SCAN_FRACTIONS",
           "lowest_sinkage", "predict", "rms_rows", "FitRange", "FIT_RANGES", "TESTBED_FIT", "FitSettings",
           "FitResult", "objective_exact", "soil_from_values", "within_exponent_limit", "fit",
           "cross_validate", "rms_table", "not_carried_lines", "not_improved_text", "report_text",
           "plot_parity", "plot_force_slip", "calibrate_file"]
