"""A run's results as pandas DataFrames, for analysis in notebooks and for sweep tables.

`run_frame` has one row per finished object: the results table's columns
(`bootstrap.cycle.engine.TABLE_COLUMNS`) and more of what the log holds (the sensors'
last readings of the main trial, the in-sample re-estimates, the learning curve's steps
to band, the main trial's grasp), with the run's settings as columns: ``seed``,
``sensor``, ``surface`` and every setting of its `ExperimentConfig` that differs from
the default, by its dotted name.  With ``per_period=True`` it has one row per period of
every trial instead.  Units as in `bootstrap.cycle.records`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.engine import experiment_config
from bootstrap.cycle.results import object_results
from bootstrap.cycle.records import ObjectResult, TrialSummary
from bootstrap.learned.keys import check_run_kind
from bootstrap.records import flatten
from bootstrap.runlog import RunLog

GRASP_COLUMNS = ("grasp_x_mm", "grasp_y_mm", "grasp_z_mm", "grasp_tilt_x_deg", "grasp_tilt_y_deg")
"""The main trial's grasp offset (`bootstrap.sim.grasp.GraspOffset`), NaN for the nominal grasp."""


def _hashable(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def run_settings(log: RunLog) -> dict[str, Any]:
    """A run's settings as columns: seed, sensor, surface, and every non-default setting by dotted name."""
    config = experiment_config(log)
    settings: dict[str, Any] = {"seed": log.config.seed, "sensor": config.sensor, "surface": config.surface}
    default = flatten(ExperimentConfig().to_dict())
    for key, value in flatten(config.to_dict()).items():
        if key not in ("sensor", "world.surface") and value != default.get(key):
            settings[key] = _hashable(value)
    return settings


def _object_row(result: ObjectResult) -> dict[str, Any]:
    row: dict[str, Any] = {"iteration": result.iteration, **result.table_row()}
    main = None if result.experiment is None else result.experiment.main
    last = main.per_period[-1] if main is not None and main.per_period else None
    row["d_camera"] = None if last is None else last.dirt_camera
    row["d_haptic"] = None if last is None else last.dirt_haptic
    row["a_reestimate"] = None if result.model is None else result.model.amplitude_reestimate
    row["d_reestimate"] = None if result.model is None else result.model.dirt_level_reestimate
    execution = result.execution
    row["a_execution"] = None if execution is None else execution.amplitude
    row["steps_to_band_execution"] = None if execution is None else execution.execution.steps_to_band
    row["steps_to_band_adaptation"] = None if execution is None else execution.baseline.steps_to_band
    grasp = None if main is None else main.grasp
    values = (None,) * len(GRASP_COLUMNS) if grasp is None else (grasp.x_mm, grasp.y_mm, grasp.z_mm, grasp.tilt_x_deg, grasp.tilt_y_deg)
    row.update(zip(GRASP_COLUMNS, values))
    return row


def _trials(result: ObjectResult) -> list[tuple[str, TrialSummary]]:
    trials: list[tuple[str, TrialSummary]] = []
    if result.experiment is not None:
        trials.append(("main", result.experiment.main))
        trials += [(f"explore_{k}", t) for k, t in enumerate(result.experiment.exploration)]
    if result.execution is not None:
        trials += [("execution", result.execution.execution), ("adaptation", result.execution.baseline)]
    return trials


def _period_rows(result: ObjectResult) -> list[dict[str, Any]]:
    return [
        {"object": result.object, "iteration": result.iteration, "trial": name, "period": index, **period.to_dict()}
        for name, trial in _trials(result)
        for index, period in enumerate(trial.per_period, start=1)
    ]


def run_frame(run_dir: Path | str, per_period: bool = False) -> pd.DataFrame:
    """The run's finished objects as a DataFrame (see the module docstring); `BadInput` for no run log or a paper-3 run."""
    log = RunLog.read(run_dir)
    try:
        check_run_kind(run_dir, log.config.sensor, paper3=False)
        settings = run_settings(log)
        results = object_results(log)
    finally:
        log.close()
    rows = [r for result in results for r in _period_rows(result)] if per_period else [_object_row(r) for r in results]
    frame = pd.DataFrame(rows)
    for key, value in reversed(settings.items()):
        frame.insert(0, key, [value] * len(frame))
    return frame
