"""Figures of a sweep over seeds (matplotlib, Agg backend), from its aggregated DataFrames.

* ``amplitude.png``: a (and a_hat) per object, one series per condition, error bars the
  95 % t-interval over seeds;
* ``dirt.png``: d, d_hat and d_truth per object likewise;
* ``learning_curve.png``: steps until the force stays in its band against the object
  index (iteration), execution with the learned a_hat and adaptation from a0 = 1.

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


def _bars(ax, frame: pd.DataFrame, by: Sequence[str], metrics: Sequence[str], objects: list[str]) -> None:
    conditions = _conditions(frame, by)
    # A metric no run of a condition has (a_hat of a sweep of two objects) gets no bar and no legend entry.
    series = [(label, rows, metric) for label, rows in conditions for metric in metrics if rows[f"{metric}_mean"].notna().any()]
    width = 0.8 / max(1, len(series))
    x = np.arange(len(objects))
    for k, (label, rows, metric) in enumerate(series):
        rows = rows.set_index("object").reindex(objects)
        mean = rows[f"{metric}_mean"].to_numpy(float)
        error = np.vstack([mean - rows[f"{metric}_ci_low"].to_numpy(float), rows[f"{metric}_ci_high"].to_numpy(float) - mean])
        ax.bar(x + (k - (len(series) - 1) / 2) * width, mean, width, yerr=np.nan_to_num(error), capsize=2,
               label=f"{metric} ({label})")
    ax.set_xticks(x, [short_label(o) for o in objects], rotation=45, ha="right", fontsize=8)
    ax.legend(fontsize=7)


def plot_object_stats(stats: pd.DataFrame, by: Sequence[str], out_dir: Path) -> list[Path]:
    """``amplitude.png`` and ``dirt.png`` from `object_stats`; returns the files written."""
    objects = list(dict.fromkeys(stats["object"]))
    written = []
    for name, metrics, label in (("amplitude", ("a", "a_hat"), "amplitude"), ("dirt", ("d", "d_hat", "d_truth"), "dirt level")):
        fig, ax = plt.subplots(figsize=(max(8, 0.9 * len(objects)), 4.2))
        _bars(ax, stats, by, metrics, objects)
        ax.set(ylabel=label, title=f"{label} per object, mean and 95 % interval over seeds")
        fig.tight_layout()
        written.append(save_figure(fig, out_dir / f"{name}.png", 110))
    return written


def plot_learning_curve(curve: pd.DataFrame, by: Sequence[str], out_dir: Path) -> Path:
    """``learning_curve.png`` from `learning_curve`: steps to band against the object index."""
    fig, ax = plt.subplots(figsize=(7, 4))
    _draw_learning_curve(ax, curve, by)
    fig.tight_layout()
    return save_figure(fig, out_dir / "learning_curve.png", 110)


def _draw_learning_curve(ax, curve: pd.DataFrame, by: Sequence[str]) -> None:
    """Steps to band per object index, one line per condition and trial; the index axis in whole objects."""
    for label, rows in _conditions(curve, by):
        for trial, style in (("execution", "o-"), ("adaptation", "s--")):
            mean = rows[f"{trial}_mean"].to_numpy(float)
            error = np.vstack([mean - rows[f"{trial}_ci_low"].to_numpy(float), rows[f"{trial}_ci_high"].to_numpy(float) - mean])
            ax.errorbar(rows["iteration"], mean, yerr=np.nan_to_num(error), fmt=style, capsize=2, label=f"{trial} ({label})")
    ax.set(xlabel="object index (iteration)", ylabel="control steps to band",
           title="learning curve: execution with a_hat against adaptation from a0 = 1")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(fontsize=7)
