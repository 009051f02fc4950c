"""The files of a replan: ``replan.json`` and its figures, and the ``trenchplan replan`` job.

``replan.json`` is :meth:`planner.robust.replan.ReplanResult.to_dict` (SI; infinities and NaN as
null); ``replan_trench.png`` the final trench against the target, open and closed loop on the
truth soil; ``replan_estimate.png`` how the estimate and the errors evolve. Written atomically,
replan.json last.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from planner.errors import UsageError  # noqa: E402
from planner.io import atomic_savefig, atomic_write_json, check_output_dir, remove_file  # noqa: E402
from planner.plots import drawable  # noqa: E402
from planner.robust.replan import ESTIMATED, Noise, ReplanResult, replan  # noqa: E402
from planner.spec import load_problem  # noqa: E402
from planner.spec.robust import PERTURB_KEYS, parse_spread  # noqa: E402
from planner.spec.soil import soil_from_argument  # noqa: E402

REPLAN_JSON = "replan.json"
FIGURES = ("replan_trench.png", "replan_estimate.png")
MM = 1e3


def parse_noise(text: str | None) -> Noise:
    """``--noise``: ``sinkage=M,force=N,depth=M`` (SI, any of them; the others default), or ``0`` for none."""
    if text is None:
        return Noise()
    if text.strip() in ("0", "none"):
        return Noise(0.0, 0.0, 0.0)
    values = {}
    for part in text.split(","):
        key, _, value = part.partition("=")
        key = key.strip()
        if key not in ("sinkage", "force", "depth") or not value:
            raise UsageError(f"--noise {part!r}: allowed sinkage=M, force=N, depth=M (SI, comma-separated) or 0")
        try:
            v = float(value)
        except ValueError:
            raise UsageError(f"--noise {key} = {value!r}: allowed a number >= 0") from None
        if not (np.isfinite(v) and v >= 0):
            raise UsageError(f"--noise {key} = {value}: allowed a finite number >= 0")
        values[key] = v
    return Noise(**values)


def parse_estimate(text: str | None) -> dict[str, tuple[str, float]]:
    """``--estimate``: ``KEY=SPREAD,...`` (spec soil keys; spreads as ``robust.perturb``: ``30%`` or a number)."""
    if text is None:
        return dict(ESTIMATED)
    out = {}
    for part in text.split(","):
        key, _, value = part.partition("=")
        key = key.strip()
        if key not in PERTURB_KEYS:
            raise UsageError(f"--estimate {key!r}: allowed soil keys {', '.join(PERTURB_KEYS)}")
        try:
            out[key] = parse_spread(value if value.strip().endswith("%") else float(value))
        except ValueError:
            raise UsageError(f"--estimate {key} = {value!r}: allowed a number > 0 (absolute, in the key's unit) "
                             f"or 'P%' (relative, 0 < P < 100)") from None
        if out[key][1] <= 0:
            raise UsageError(f"--estimate {key} = {value!r}: allowed a spread > 0 (it is the prior's sigma)")
    return out


def plot_trench(result: ReplanResult):
    """Figure: the trench's depth along x, target, open and closed loop on the truth; errors per station; a section."""
    x = np.asarray(result.x)
    o, c = result.open_loop, result.closed_loop
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), gridspec_kw={"width_ratios": (1.3, 1, 1)})
    ax = axes[0]
    ax.plot(x, np.asarray(result.target_depth) * MM, "k--", lw=1.3, label="target")
    ax.plot(x, np.asarray(o["depth"]) * MM, "-", color="tab:red", lw=1.5, label=f"open loop ({o['status']})")
    ax.plot(x, np.asarray(c["depth"]) * MM, "-", color="tab:green", lw=1.8, label=f"closed loop ({c['status']})")
    for seg in result.segments[:-1]:
        ax.axvline(x[seg.stations[-1]], color="0.8", lw=0.8)
    ax.invert_yaxis()
    ax.set_xlabel("x [m]  (grey: where the rover re-estimated and re-planned)")
    ax.set_ylabel("trench depth on the truth soil [mm]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1]
    ax.plot(x, np.asarray(o["errors"]) * MM, "-o", ms=3, color="tab:red", label="open loop")
    ax.plot(x, np.asarray(c["errors"]) * MM, "-o", ms=3, color="tab:green", label="closed loop")
    ax.axhline(result.target_tolerance * MM, color="k", ls=":", label="target tolerance")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("RMS profile error [mm]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    k = len(x) - 1
    ax = axes[2]
    y = np.asarray(result.y) * MM
    ax.set_title(f"cross-sections at x = {x[k]:.3g} m", fontsize=9)
    ax.plot(y, np.asarray(o["achieved"][k]) * MM, color="tab:red", label="open loop")
    ax.plot(y, np.asarray(c["achieved"][k]) * MM, color="tab:green", label="closed loop")
    ax.plot(y, np.asarray(result.target[k]) * MM, "k--", lw=1.2, label="target")
    ax.set_xlabel("lateral position y [mm]")
    ax.set_ylabel("height z [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(drawable(f"{result.name}: the plan driven on the truth soil, open and closed loop"), fontsize=10)
    fig.tight_layout()
    return fig


def plot_estimate(result: ReplanResult):
    """Figure: each estimated soil key after every update (prior and truth marked), measured and predicted depth,
    and the RMS profile error: realised on the truth, open and closed loop, and predicted at each update."""
    keys = result.estimated
    x = np.asarray(result.x)
    fig, axes = plt.subplots(1, len(keys) + 2, figsize=(4 * (len(keys) + 2), 3.8), squeeze=False)
    after = [x[s.stations[-1]] for s in result.segments[:-1]]
    for ax, key in zip(axes[0], keys):
        values = [result.prior[key]] + [s.estimate[key] for s in result.segments[:-1]]
        ax.step([x[0]] + after, values, where="post", color="tab:blue", marker="o", ms=3, label="estimate")
        ax.axhline(result.truth[key], color="tab:green", ls="--", label="truth")
        ax.axhline(result.prior[key], color="0.5", ls=":", label="prior (the spec's soil)")
        ax.set_title(key, fontsize=9)
        ax.set_xlabel("x [m] (the estimate after the stations up to x)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    ax = axes[0][-1]
    ax.plot(x, np.asarray(result.open_loop["errors"]) * MM, "-", color="tab:red", label="open loop (truth)")
    ax.plot(x, np.asarray(result.closed_loop["errors"]) * MM, "-", color="tab:green", label="closed loop (truth)")
    ax.plot(after, [s.predicted_rms_error * MM for s in result.segments[:-1]], "s", color="tab:blue", ms=4,
            label="worst ahead, predicted at the update")
    ax.axhline(result.target_tolerance * MM, color="k", ls=":", label="tolerance")
    ax.set_title("RMS profile error [mm]", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax = axes[0][-2]
    for seg in result.segments:
        xs = x[seg.stations]
        ax.plot(xs, np.asarray(seg.measured["depth"]) * MM, "k.", ms=5)
        ax.plot(xs, np.asarray(seg.predicted["depth"]) * MM, "-", color="tab:blue", lw=1.2)
    ax.plot([], [], "k.", label="measured (with noise)")
    ax.plot([], [], "-", color="tab:blue", label="predicted when planned")
    ax.set_title("depth dug [mm]", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.suptitle(drawable(f"{result.name}: the estimate after every {result.every} stations"), fontsize=10)
    fig.tight_layout()
    return fig


def write_replan(result: ReplanResult, out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """replan.json and (``plots``) the figures into ``out_dir``; replan.json is written last."""
    out = check_output_dir(out_dir)
    remove_file(out / REPLAN_JSON)
    paths = {}
    if plots:
        for name, maker in zip(FIGURES, (plot_trench, plot_estimate)):
            fig = maker(result)
            try:
                paths[name] = atomic_savefig(fig, out / name)
            finally:
                plt.close(fig)
    paths[REPLAN_JSON] = atomic_write_json(out / REPLAN_JSON, result.to_dict())
    return {REPLAN_JSON: paths.pop(REPLAN_JSON), **paths}


def replan_file(spec_path: str | Path, truth_soil: str, out_dir: str | Path, *, every: int = 5,
                noise: Noise = Noise(), seed: int = 0, estimate: dict | None = None, plots: bool = True,
                progress: bool = False) -> tuple[ReplanResult, dict[str, Path]]:
    """The ``trenchplan replan`` job: read the spec and the truth soil, replan, write the files into ``out_dir``.

    Bad input (the spec, the soil, ``every``, the estimated keys) fails before any work, nothing written.
    """
    check_output_dir(out_dir)
    problem = load_problem(spec_path)
    truth = soil_from_argument(truth_soil)
    if not isinstance(every, int) or every < 1:
        raise UsageError(f"--every = {every}: allowed an integer >= 1")
    result = replan(problem, truth, every=every, noise=noise, seed=seed, estimate=estimate, progress=progress)
    return result, write_replan(result, out_dir, plots=plots)


__all__ = ["REPLAN_JSON", "FIGURES", "parse_noise", "parse_estimate", "plot_trench", "plot_estimate", "write_replan",
           "replan_file"]
