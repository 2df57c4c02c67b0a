"""Figures of a sweep over seeds (matplotlib, Agg backend), from its aggregated DataFrames.

* ``amplitude.png``: a (and a_hat) per object, one series per condition, error bars the
  95 % t-interval over seeds;
* ``dirt.png``: d, d_hat and d_truth per object likewise;
* ``learning_curve.png``: steps until the force stays in its band against the object
  index (iteration), execution with the learned a_hat and adaptation from a0 = 1.

A condition has one colour in all three figures; the metric is the bar's hatch (plain a
or d, hatched prediction, dotted d_truth) and the trial the curve's marker and line.
Legends sit beside the axes, never over a bar or an error bar.

Each PNG is written atomically (`bootstrap.report.figures.save_figure`).  The frames are
those of `bootstrap.sweep.aggregate` (`object_stats`, `learning_curve`):
columns ``<metric>_mean``, ``<metric>_ci_low``, ``<metric>_ci_high`` per row, and the
condition's settings.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
import pandas as pd  # noqa: E402

from bootstrap.report.figures import save_figure, short_label  # noqa: E402


def _conditions(frame: pd.DataFrame, by: Sequence[str]) -> list[tuple[str, pd.DataFrame]]:
    """(label, rows) per condition, in order of first appearance."""
    if not by:
        return [("all", frame)]
    groups = frame.groupby(list(by), sort=False, dropna=False)
    return [(", ".join(f"{k}={v}" for k, v in zip(by, key if isinstance(key, tuple) else (key,))), rows) for key, rows in groups]


METRIC_HATCHES = ("", "///", "...")
"""A bar's hatch by the metric's place in its figure (a or d plain, the prediction hatched, d_truth dotted); the colour is the condition's."""

TRIAL_STYLES = {"execution": "o-", "adaptation": "s--"}
"""The learning curve's trials by marker and line style; the colour is the condition's."""


def _condition_colours(labels: Sequence[str]) -> dict[str, str]:
    """One colour per condition label, in order, the same in every figure of a sweep."""
    return {label: f"C{k % 10}" for k, label in enumerate(dict.fromkeys(labels))}


def _runs_label(frame: pd.DataFrame) -> str:
    """How many runs each mean is over (the frame's ``n``): "3 seeds", or "2-3 seeds" where they differ.

    With few seeds the t-interval is wide and may run below zero; the count says why.
    """
    counts = frame["n"].dropna().astype(int) if "n" in frame else pd.Series(dtype=int)
    if counts.empty:
        return "seeds"
    low, high = int(counts.min()), int(counts.max())
    return f"{low} seed{'s' if high > 1 else ''}" if low == high else f"{low}-{high} seeds"


def _outside_legend(ax) -> None:
    """The legend beside the axes, on the right, where it covers no bar, line or error bar."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _bars(ax, frame: pd.DataFrame, by: Sequence[str], metrics: Sequence[str], objects: list[str]) -> None:
    conditions = _conditions(frame, by)
    colours = _condition_colours([label for label, _ in conditions])
    # A metric no run of a condition has (a_hat of a sweep of two objects) gets no bar and no legend entry.
    series = [(label, rows, metric) for label, rows in conditions for metric in metrics if rows[f"{metric}_mean"].notna().any()]
    width = 0.8 / max(1, len(series))
    x = np.arange(len(objects))
    for k, (label, rows, metric) in enumerate(series):
        rows = rows.set_index("object").reindex(objects)
        mean = rows[f"{metric}_mean"].to_numpy(float)
        error = np.vstack([mean - rows[f"{metric}_ci_low"].to_numpy(float), rows[f"{metric}_ci_high"].to_numpy(float) - mean])
        hatch = METRIC_HATCHES[list(metrics).index(metric) % len(METRIC_HATCHES)]
        colour = colours[label]
        ax.bar(x + (k - (len(series) - 1) / 2) * width, mean, width, yerr=np.nan_to_num(error), capsize=2,
               color=colour if not hatch else "white", edgecolor=colour, hatch=hatch, lw=0.8,
               label=f"{metric} ({label})")
    ax.set_xticks(x, [short_label(o) for o in objects], rotation=45, ha="right", fontsize=8)
    _outside_legend(ax)


def plot_object_stats(stats: pd.DataFrame, by: Sequence[str], out_dir: Path) -> list[Path]:
    """``amplitude.png`` and ``dirt.png`` from `object_stats`; returns the files written."""
    objects = list(dict.fromkeys(stats["object"]))
    written = []
    for name, metrics, label in (("amplitude", ("a", "a_hat"), "amplitude"), ("dirt", ("d", "d_hat", "d_truth"), "dirt level")):
        fig, ax = plt.subplots(figsize=(max(8, 0.9 * len(objects)) + 2, 4.2))
        _bars(ax, stats, by, metrics, objects)
        ax.set(ylabel=label, title=f"{label} per object, mean and 95 % interval over {_runs_label(stats)}")
        fig.tight_layout()
        written.append(save_figure(fig, out_dir / f"{name}.png", 110))
    return written


def plot_learning_curve(curve: pd.DataFrame, by: Sequence[str], out_dir: Path) -> Path:
    """``learning_curve.png`` from `learning_curve`: steps to band against the object index."""
    fig, ax = plt.subplots(figsize=(9, 4))
    _draw_learning_curve(ax, curve, by)
    fig.tight_layout()
    return save_figure(fig, out_dir / "learning_curve.png", 110)


def _draw_learning_curve(ax, curve: pd.DataFrame, by: Sequence[str]) -> None:
    """Steps to band per object index, one line per condition and trial; the index axis in whole objects.

    The series are set a little apart along x (within +-0.15 of the index), so conditions
    with equal values (the camera and the haptic sensor learn the same amplitudes) stay visible.
    """
    conditions = _conditions(curve, by)
    colours = _condition_colours([label for label, _ in conditions])
    count = len(conditions) * len(TRIAL_STYLES)
    step = 0.3 / max(1, count - 1)
    k = 0
    for label, rows in conditions:
        for trial, style in TRIAL_STYLES.items():
            mean = rows[f"{trial}_mean"].to_numpy(float)
            error = np.vstack([mean - rows[f"{trial}_ci_low"].to_numpy(float), rows[f"{trial}_ci_high"].to_numpy(float) - mean])
            shift = (k - (count - 1) / 2) * step
            ax.errorbar(rows["iteration"] + shift, mean, yerr=np.nan_to_num(error), fmt=style, capsize=2,
                        color=colours[label], label=f"{trial} ({label})")
            k += 1
    ax.set(xlabel="object index (iteration)", ylabel="control steps to the force band",
           title=f"learning curve: execution with a_hat against adaptation from a0 = 1, over {_runs_label(curve)}")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    _outside_legend(ax)
