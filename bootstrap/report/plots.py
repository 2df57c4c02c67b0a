"""Figures of a run, from its log (matplotlib, Agg backend): `bootstrap plot --run DIR`.

* ``phases_<object>.png``: wrist force and dirt level over time in the learning
  (surface adaptation with the reference sponge), adaptation (the object's main trial)
  and execution (the refit model's a_hat, no adaptation) phases: the paper's Fig. 5.
* ``predictions.png``: a_hat against a, and d_hat against d, per object.
* ``dirt_<object>.png``: the ground-truth dirt field before and after the main trial.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bootstrap.catalog import REFERENCE_OBJECT  # noqa: E402
from bootstrap.cycle.engine import experiment_config  # noqa: E402
from bootstrap.cycle.results import object_results  # noqa: E402
from bootstrap.cycle.records import ExecutionRecord, ExperimentRecord, GroundActionRecord, PeriodSummary  # noqa: E402
from bootstrap.errors import BadInput  # noqa: E402
from bootstrap.files import make_output_dir  # noqa: E402
from bootstrap.report.figures import save_figure, short_label  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402

SENSOR_MARKERS = {"camera": "o-", "haptic": "s--"}
"""The effect sensors whose per-period readings the dirt panel draws (whichever a trial has): marker and line style."""

PHASE_COLOURS = {"learning": "C0", "adaptation": "C1", "execution": "C2"}
"""One colour per phase, the same in the force and the dirt panel (the sensors differ by marker and line style)."""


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
        ax_dirt.plot(ends, truth, "x--", color="grey", lw=0.8, label=f"{label} (truth)")
    return float(t[-1]) + 1.0


def plot_run(run_dir: Path, out_dir: Path) -> list[Path]:
    """Write the run's figures into ``out_dir``; returns the files written."""
    written: list[Path] = []
    # Read (and verify) everything before writing anything: a damaged file stops
    # the command with nothing written.
    with RunLog.read(run_dir) as log, log.decoding():
        force_target_n = experiment_config(log).wipe.force_target_n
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
        shown = short_label(obj)
        fig, (ax_force, ax_dirt) = plt.subplots(1, 2, figsize=(11, 3.8))
        t0 = 0.0
        if learning:
            t0 = _phase(ax_force, ax_dirt, learning, "learning", "learning", t0, None)
        t0 = _phase(ax_force, ax_dirt, arrays, "main", "adaptation", t0, experiment.main.per_period)
        _phase(ax_force, ax_dirt, arrays, "execution", "execution", t0, execution.execution.per_period)
        ax_force.axhline(force_target_n, color="k", lw=0.6, ls=":")
        ax_force.set(xlabel="time (s)", ylabel="|f| (N)", title=f"{shown}: force")
        ax_dirt.set(xlabel="time (s)", ylabel="dirt level", title=f"{shown}: dirt level per period", ylim=(0, 1))
        ax_force.legend(fontsize=7)
        ax_dirt.legend(fontsize=7)
        fig.tight_layout()
        written.append(save_figure(fig, out_dir / f"phases_{obj}.png", dpi=110))
        if "main_dirt_before" in arrays:
            fig, axes = plt.subplots(1, 2, figsize=(8, 3.8))
            for ax, key, title in zip(axes, ("main_dirt_before", "main_dirt_after"), ("before", "after")):
                ax.imshow(arrays[key], origin="lower", cmap="RdPu", vmin=0, vmax=1)
                ax.set(title=f"{shown}: dirt {title}", xticks=[], yticks=[])
            fig.tight_layout()
            written.append(save_figure(fig, out_dir / f"dirt_{obj}.png", dpi=110))
    fig, (ax_a, ax_d) = plt.subplots(1, 2, figsize=(10, 4.2))
    _prediction_panel(ax_a, [(e.amplitude_hat, e.main.amplitude, obj) for obj, _, e, _ in data], "a_hat", "a", "amplitude")
    _prediction_panel(ax_d, [(e.dirt_level_hat, e.main.dirt_level, obj) for obj, _, e, _ in data], "d_hat", "d", "dirt level")
    fig.tight_layout()
    written.append(save_figure(fig, out_dir / "predictions.png", dpi=110))
    return written


def _prediction_panel(ax, pairs: list[tuple[float | None, float | None, str]], hat: str, actual: str, name: str) -> None:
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
    for x, y, label in points:
        ax.scatter(x, y)
        ax.annotate(short_label(label), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7)
    values = [v for p in points for v in p[:2]]
    lo, hi = min(values), max(values)
    margin = 0.08 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1.0)
    lo, hi = lo - margin, hi + margin
    ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
    ax.set(xlim=(lo, hi), ylim=(lo, hi))
