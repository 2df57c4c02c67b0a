"""A sweep's results over seeds: one frame of every point's objects, then statistics per condition.

`sweep_frame` concatenates the points' run frames (`bootstrap.report.frames.run_frame`,
finished objects only) with the point's name and its spec settings as columns.  A
*condition* is a combination of the ``by`` settings (default: the grid's keys other than
``seed``).  `object_stats` gives per condition and object the number of runs n and, for
a, a_hat, d, d_hat and d_truth, the mean, the standard deviation, a 95 % confidence
interval of the mean (Student's t over the runs that have the value, scipy.stats) and,
for a, the coefficient of variation sd / mean.  `condition_summary` gives per condition
the median relative amplitude prediction error |a_hat - a| / a of the soft objects
(s >= `SOFT_SOFTNESS_M`), the median camera and haptic effect error |d_sensor - d_truth|
of the main trials, the median steps to band of the execution (learned a_hat) and of
adaptation from a0 = 1, and the mean CV of a of the hard (s < `HARD_SOFTNESS_M`) and the
soft objects with their ratio.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from bootstrap.cycle.records import SOFT_SOFTNESS_M
from bootstrap.errors import BadInput
from bootstrap.intervals import CONFIDENCE, mean_interval
from bootstrap.report.frames import run_frame
from bootstrap.runlog import DATABASE_NAME
from bootstrap.sweep.manifest import read_manifest

METRICS: tuple[str, ...] = ("a", "a_hat", "d", "d_hat", "d_truth")
"""The columns `object_stats` summarises over seeds."""

HARD_SOFTNESS_M = 0.01
"""Objects with s below this are "hard" in the CV comparison (the cubes, the ball, the can)."""


def sweep_frame(sweep_dir: Path | str, per_period: bool = False) -> pd.DataFrame:
    """Every point's finished objects (or periods), with ``point`` and the point's settings as columns."""
    manifest = read_manifest(sweep_dir)
    frames = []
    for entry in manifest.points:
        run_dir = Path(sweep_dir) / entry["run"]
        if not (run_dir / DATABASE_NAME).is_file():
            continue
        frame = run_frame(run_dir, per_period)
        for key, value in entry["settings"].items():
            frame[key] = [value] * len(frame)
        frame.insert(0, "point", entry["name"])
        frames.append(frame)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def condition_keys(sweep_dir: Path | str) -> list[str]:
    """The default ``by``: the grid's keys other than seed."""
    return [key for key in read_manifest(sweep_dir).spec["grid"] if key != "seed"]


def check_by(by: Sequence[str], sweep_dir: Path | str) -> list[str]:
    """``by`` if every key is a setting of the sweep's spec (grid or fixed), each once; `BadInput` listing them otherwise."""
    spec = read_manifest(sweep_dir).spec
    settings = [*spec["grid"], *spec["fixed"]]
    for i, key in enumerate(by):
        if key in by[:i]:
            raise BadInput(f"--by {','.join(by)}: names {key!r} twice")
        if key not in settings:
            raise BadInput(f"--by {','.join(by)}: {key!r} is not a setting of this sweep (settings: {', '.join(settings)})")
    return list(by)


def _interval(values: pd.Series) -> tuple[float, float, float, float]:
    """Mean, sd and the t-interval of the mean of the non-null values (NaN where too few)."""
    return mean_interval(values.dropna().astype(float).to_numpy(), CONFIDENCE)


def _groups(frame: pd.DataFrame, keys: list[str]):
    """(key values, sub-frame) in order of first appearance (the run order of objects, the grid's order)."""
    if not keys:
        yield (), frame
        return
    for values, group in frame.groupby(keys, sort=False, dropna=False):
        yield (values if isinstance(values, tuple) else (values,)), group


def object_stats(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per condition and object: n and each metric's mean, sd, ci_low, ci_high; a_cv (module docstring)."""
    keys = [*by, "object"]
    rows = []
    if frame.empty:
        return pd.DataFrame(columns=keys)
    for values, group in _groups(frame, keys):
        row: dict[str, Any] = dict(zip(keys, values))
        row["s"] = float(group["s"].mean())
        row["n"] = len(group)
        for metric in METRICS:
            mean, sd, low, high = _interval(group[metric])
            row.update({f"{metric}_mean": mean, f"{metric}_sd": sd, f"{metric}_ci_low": low, f"{metric}_ci_high": high})
        row["a_cv"] = row["a_sd"] / row["a_mean"] if row["a_mean"] else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def _median(values: pd.Series) -> float:
    data = values.dropna().astype(float)
    return float(data.median()) if len(data) else math.nan


def condition_summary(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per condition: runs and the summary figures of the module docstring."""
    keys = list(by)
    if frame.empty:
        return pd.DataFrame(columns=keys)
    per_object = object_stats(frame, keys)
    rows = []
    for values, group in _groups(frame, keys):
        row: dict[str, Any] = dict(zip(keys, values))
        row["runs"] = group["point"].nunique()
        soft = group[(group["s"] >= SOFT_SOFTNESS_M) & group["a_hat"].notna()]
        row["soft_a_error_median"] = _median((soft["a_hat"] - soft["a"]).abs() / soft["a"])
        row["camera_error_median"] = _median((group["d_camera"] - group["d_truth"]).abs())
        row["haptic_error_median"] = _median((group["d_haptic"] - group["d_truth"]).abs())
        row["steps_to_band_execution_median"] = _median(group["steps_to_band_execution"])
        row["steps_to_band_adaptation_median"] = _median(group["steps_to_band_adaptation"])
        mine = per_object
        for key, value in zip(keys, values):
            mine = mine[mine[key] == value]
        hard_cv = mine.loc[mine["s"] < HARD_SOFTNESS_M, "a_cv"].mean()
        soft_cv = mine.loc[mine["s"] >= SOFT_SOFTNESS_M, "a_cv"].mean()
        row["a_cv_hard"], row["a_cv_soft"] = float(hard_cv), float(soft_cv)
        row["a_cv_ratio"] = float(hard_cv / soft_cv) if soft_cv else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def learning_curve(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per condition and object index (iteration): steps to band of execution and adaptation, mean and t-interval."""
    keys = [*by, "iteration"]
    rows = []
    for values, group in _groups(frame.sort_values("iteration", kind="stable"), keys):
        row: dict[str, Any] = dict(zip(keys, values))
        row["n"] = len(group)
        for trial in ("execution", "adaptation"):
            mean, sd, low, high = _interval(group[f"steps_to_band_{trial}"])
            row.update({f"{trial}_mean": mean, f"{trial}_ci_low": low, f"{trial}_ci_high": high})
        rows.append(row)
    return pd.DataFrame(rows)


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows as JSON-ready dicts: NaN as None, numpy scalars as Python numbers."""
    out = []
    for row in frame.to_dict(orient="records"):
        clean = {}
        for key, value in row.items():
            if isinstance(value, np.generic):
                value = value.item()
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            clean[key] = value
        out.append(clean)
    return out


def _compact(objects: pd.DataFrame) -> pd.DataFrame:
    """The per-object table for reading: each metric as "mean ± half-width of its interval", and a's sd and CV."""
    def cell(mean: float, low: float, high: float) -> str:
        if not math.isfinite(mean):
            return ""
        return f"{mean:.3f}" if not math.isfinite(low) else f"{mean:.3f} ± {(high - low) / 2:.3f}"

    shown = objects[[c for c in objects.columns if not any(c.startswith(f"{m}_") for m in METRICS)]].copy()
    for metric in METRICS:
        shown[metric] = [cell(*values) for values in objects[[f"{metric}_mean", f"{metric}_ci_low", f"{metric}_ci_high"]].to_numpy()]
    shown["a_sd"], shown["a_cv"] = objects["a_sd"], objects["a_cv"]
    return shown


def format_sweep_table(objects: pd.DataFrame, conditions: pd.DataFrame, fmt: str) -> str:
    """Both tables in one text: JSON ``{"objects": [...], "conditions": [...]}``, or two Markdown/CSV/LaTeX tables.

    Markdown shows each metric as its mean ± the half-width of its 95 % interval; the
    other formats have every column.
    """
    if fmt == "json":
        return json.dumps({"objects": _records(objects), "conditions": _records(conditions)})
    parts = []
    for title, frame in (("per condition and object", objects), ("per condition", conditions)):
        if fmt == "markdown":
            frame = _compact(frame) if frame is objects and not frame.empty else frame
            cells = frame.astype(object).where(frame.notna(), "")
            parts.append(f"### {title}\n\n{cells.to_markdown(index=False, floatfmt='.4g')}")
        elif fmt == "csv":
            parts.append(f"# {title}\n{frame.to_csv(index=False).rstrip()}")
        else:
            parts.append(f"% {title}\n{frame.to_latex(index=False, float_format='%.4g', na_rep='').rstrip()}")
    return "\n\n".join(parts)
