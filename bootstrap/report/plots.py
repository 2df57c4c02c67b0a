"""Figures of a run, from its log (matplotlib, Agg backend): `bootstrap plot --run DIR`.

* ``phases_<object>.png``: wrist force and dirt level over time in the learning
  (surface adaptation with the reference sponge), adaptation (the object's main trial)
  and execution (the refit model's a_hat, no adaptation) phases, on one time axis, with
  the force band f0 +- rho shaded: the paper's Fig. 5.
* ``predictions.png``: a_hat against a, and d_hat against d, per object (one colour per
  object in both panels, labels placed clear of each other).
* ``dirt_<object>.png``: the ground-truth dirt mass before and after the main trial, in mm,
  with a colour bar marking the visibility threshold and the dirt level of each.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from bootstrap.catalog import REFERENCE_OBJECT  # noqa: E402
from bootstrap.cycle.engine import experiment_config  # noqa: E402
from bootstrap.cycle.results import object_results  # noqa: E402
from bootstrap.cycle.records import ExecutionRecord, ExperimentRecord, GroundActionRecord, PeriodSummary  # noqa: E402
from bootstrap.errors import BadInput  # noqa: E402
from bootstrap.files import make_output_dir  # noqa: E402
from bootstrap.geometry import CELL_M  # noqa: E402
from bootstrap.report.figures import place_labels, save_figure, short_label  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.surfaces import VISIBLE_MASS  # noqa: E402

SENSOR_MARKERS = {"camera": "o-", "haptic": "s--"}
"""The effect sensors whose per-period readings the dirt panel draws (whichever a trial has): marker and line style."""

PHASE_COLOURS = {"learning": "C0", "adaptation": "C1", "execution": "C2"}
"""One colour per phase, the same in the force and the dirt panel (the sensors differ by marker and line style)."""

TRUTH_COLOUR = "grey"
"""The ground-truth dirt level's line, whatever the phase."""


def _phase(
    ax_force, ax_dirt, arrays: dict[str, np.ndarray], prefix: str, label: str, t0: float,
    periods: tuple[PeriodSummary, ...] | None,
) -> float:
    t = arrays[f"{prefix}_t_s"] + t0
    force = np.linalg.norm(arrays[f"{prefix}_force_n"], axis=1)
    colour = PHASE_COLOURS[label]
    ax_force.plot(t, force, lw=0.8, color=colour, label=label)
    if periods:
        period = arrays[f"{prefix}_period"]
        ends = [t[np.flatnonzero(period == i)[-1]] for i in range(len(periods)) if np.any(period == i)]
        for sensor, marker in SENSOR_MARKERS.items():
            readings = [p.reading(sensor) for p in periods][: len(ends)]
            if any(r is not None for r in readings):
                values = [np.nan if r is None else r for r in readings]
                ax_dirt.plot(ends, values, marker, color=colour, label=f"{label} ({sensor})")
        truth = [p.dirt_truth for p in periods][: len(ends)]
        ax_dirt.plot(ends, truth, "x--", color=TRUTH_COLOUR, lw=0.8, label=f"{label} (truth)")
    return float(t[-1]) + 1.0


def plot_run(run_dir: Path, out_dir: Path) -> list[Path]:
    """Write the run's figures into ``out_dir``; returns the files written."""
    written: list[Path] = []
    # Read (and verify) everything before writing anything: a damaged file stops
    # the command with nothing written.
    with RunLog.read(run_dir) as log, log.decoding():
        wipe = experiment_config(log).wipe
        results = object_results(log)
        if not results:
            raise BadInput(f"run {run_dir}: no object finished yet; nothing to plot")
        learning = log.load_telemetry(REFERENCE_OBJECT, 1, GroundActionRecord.STAGE) or {}
        data = []
        for result in results:
            arrays = log.load_telemetry(result.object, result.iteration, ExperimentRecord.STAGE) or {}
            arrays.update(log.load_telemetry(result.object, result.iteration, ExecutionRecord.STAGE) or {})
            data.append((result.object, arrays, result.experiment, result.execution))
    make_output_dir("--out", out_dir)
    for obj, arrays, experiment, execution in data:
        fig = phases_figure(obj, learning, arrays, experiment.main.per_period, execution.execution.per_period,
                            wipe.force_target_n, wipe.force_band_n)
        written.append(save_figure(fig, out_dir / f"phases_{obj}.png", dpi=110))
        if "main_dirt_before" in arrays:
            fig = dirt_figure(obj, arrays["main_dirt_before"], arrays["main_dirt_after"],
                              experiment.main.dirt_truth_start, experiment.main.dirt_truth)
            written.append(save_figure(fig, out_dir / f"dirt_{obj}.png", dpi=110))
    fig = predictions_figure([(obj, e.amplitude_hat, e.main.amplitude, e.dirt_level_hat, e.main.dirt_level) for obj, _, e, _ in data])
    written.append(save_figure(fig, out_dir / "predictions.png", dpi=110))
    return written


def phases_figure(
    obj: str, learning: dict[str, np.ndarray], arrays: dict[str, np.ndarray],
    main_periods: tuple[PeriodSummary, ...], execution_periods: tuple[PeriodSummary, ...],
    force_target_n: float, force_band_n: float,
):
    """``phases_<object>.png``: |f| and the dirt level per period over the three phases (Fig. 5), on one time axis.

    One legend below both panels, outside the data: a colour per phase, a marker and line
    style per dirt sensor, the truth, and the force band f0 +- rho of eq. (5).
    """
    shown = short_label(obj)
    fig, (ax_force, ax_dirt) = plt.subplots(1, 2, figsize=(11, 4.3), sharex=True)
    t0 = 0.0
    if learning:
        t0 = _phase(ax_force, ax_dirt, learning, "learning", "learning", t0, None)
    t0 = _phase(ax_force, ax_dirt, arrays, "main", "adaptation", t0, main_periods)
    _phase(ax_force, ax_dirt, arrays, "execution", "execution", t0, execution_periods)
    ax_force.axhspan(force_target_n - force_band_n, force_target_n + force_band_n, color="k", alpha=0.08, lw=0)
    ax_force.axhline(force_target_n, color="k", lw=0.6, ls=":")
    ax_force.set(xlabel="time (s)", ylabel="wrist force |f| (N)", title=f"{shown}: force")
    ax_dirt.set(xlabel="time (s)", ylabel="dirt level (end of each period)", title=f"{shown}: dirt level per period", ylim=(0, 1))
    ax_dirt.tick_params(labelbottom=True)
    sensors = {sensor for line in ax_dirt.lines for sensor in SENSOR_MARKERS if line.get_label().endswith(f"({sensor})")}
    handles = [Line2D([], [], color=PHASE_COLOURS[phase], lw=1.5, label=phase) for phase in PHASE_COLOURS
               if any(line.get_label().startswith(phase) for line in ax_force.lines)]
    handles.append(Patch(facecolor="k", alpha=0.15, edgecolor="k", ls=":",
                         label=f"f0 \u00b1 \u03c1 = {force_target_n:g} \u00b1 {force_band_n:g} N"))
    handles += [Line2D([], [], color="k", ls=SENSOR_MARKERS[s][1:], marker=SENSOR_MARKERS[s][0], label=s)
                for s in SENSOR_MARKERS if s in sensors]
    if any(line.get_label().endswith("(truth)") for line in ax_dirt.lines):
        handles.append(Line2D([], [], color=TRUTH_COLOUR, ls="--", lw=0.8, marker="x", label="truth"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def dirt_figure(obj: str, before: np.ndarray, after: np.ndarray, level_before: float, level_after: float):
    """``dirt_<object>.png``: the ground-truth dirt mass per 2 mm cell before and after the adaptation trial.

    Axes in mm from the field's corner; one colour bar with the visibility threshold, above
    which a cell counts as dirty in the dirt level of the titles.
    """
    shown = short_label(obj)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True, layout="constrained")
    for ax, field, when, level in zip(axes, (before, after), ("before", "after"), (level_before, level_after)):
        rows, cols = field.shape
        image = ax.imshow(field, origin="lower", cmap="RdPu", vmin=0, vmax=1,
                          extent=(0, cols * CELL_M * 1000, 0, rows * CELL_M * 1000))
        ax.set(title=f"{shown}: {when} the adaptation trial\ndirt level (truth) {level:.3f}", xlabel="x (mm)")
        ax.title.set_fontsize(10)
    axes[0].set_ylabel("y (mm)")
    bar = fig.colorbar(image, ax=list(axes), shrink=0.9)
    bar.set_label(f"dirt mass per cell (1 = full); dirty above the line ({VISIBLE_MASS:g})", fontsize=8)
    bar.ax.axhline(VISIBLE_MASS, color="k", lw=1.2)
    return fig


def predictions_figure(rows: list[tuple[str, float | None, float, float | None, float | None]]):
    """``predictions.png`` from (object, a_hat, a, d_hat, d) per object: a colour per object, the same in both panels,
    each point's label placed where it covers no other label or point."""
    fig, (ax_a, ax_d) = plt.subplots(1, 2, figsize=(10, 4.2))
    colours = {obj: f"C{k % 10}" for k, (obj, *_) in enumerate(rows)}
    _prediction_panel(ax_a, [(a_hat, a, obj) for obj, a_hat, a, _, _ in rows], "a_hat", "a", "amplitude", colours)
    _prediction_panel(ax_d, [(d_hat, d, obj) for obj, _, _, d_hat, d in rows], "d_hat", "d", "dirt level", colours)
    fig.tight_layout()
    place_labels(ax_a)
    place_labels(ax_d)
    return fig


def _prediction_panel(
    ax, pairs: list[tuple[float | None, float | None, str]], hat: str, actual: str, name: str,
    colours: dict[str, str] | None = None,
) -> None:
    """Predicted against measured (x, y, object) with the diagonal, on equal padded limits; says so when nothing was predicted.

    The first objects of a run have no prediction (the models need two samples), so a run
    of one or two objects draws no point: the panel then says why instead of an empty
    diagonal.
    """
    points = [(x, y, label) for x, y, label in pairs if x is not None and y is not None]
    ax.set(xlabel=f"predicted {name} ({hat})", ylabel=f"measured {name} ({actual})", title=f"{hat} against {actual}")
    if not points:
        ax.text(0.5, 0.5, f"no {hat} yet: the models predict\nfrom the third object on", transform=ax.transAxes,
                ha="center", va="center", fontsize=9, color="grey")
        ax.set(xticks=[], yticks=[])
        return
    for k, (x, y, label) in enumerate(points):
        ax.scatter(x, y, color=(colours or {}).get(label, f"C{k % 10}"))
        ax.annotate(short_label(label), (x, y), xytext=(4, 4), textcoords="offset points", fontsize=7)
    values = [v for p in points for v in p[:2]]
    lo, hi = min(values), max(values)
    margin = 0.08 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1.0)
    lo, hi = lo - margin, hi + margin
    ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
    ax.set(xlim=(lo, hi), ylim=(lo, hi))
