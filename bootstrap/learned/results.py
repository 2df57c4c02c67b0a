"""Tables IV and V from a run's log (no torch needed): success rates per side, ours beside the paper's.

Table IV: experiment 1, per untrained target and method (the learned policy with image,
tactile and joint input; the teacher; the nearest-demonstration replay), the share of
trials whose left, upper and right side were wiped.  Table V: experiment 2, per method
(the three input sets and the two baselines), the same per training target and side, and
the mean over the 12 sides.

Several runs of one study (the same targets and preset, different seeds) pool their
trials: each rate is over every run's trials, and Table V adds ``runs`` and ``mean sd``,
the standard deviation of the runs' own means (ddof 1).

The paired differences read the issue's two comparisons (does the learned policy beat the
replay on untrained targets; does touch add to image) where the methods met the same
placements: within each run, the full model's mean over the sides minus another method's,
then over the runs (the seeds: each its own demonstrations and training) their mean, sd
and 95 % t-interval.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from bootstrap.errors import BadInput
from bootstrap.intervals import mean_interval
from bootstrap.learned.keys import EXP2_METHODS, FULL_MODEL, TARGET_SETS, stage_kind
from bootstrap.runlog import RunLog
from bootstrap.targets import SIDES

PAPER_TABLE_IV: dict[str, tuple[float, float, float]] = {
    "untrained_1": (100.0, 100.0, 100.0),
    "untrained_2": (100.0, 0.0, 100.0),
    "untrained_3": (100.0, 100.0, 100.0),
    "untrained_4": (100.0, 100.0, 100.0),
}
"""The paper's Table IV (%, left, upper, right)."""

PAPER_TABLE_V: dict[str, dict[str, tuple[float, float, float]]] = {
    "image_tactile_joint": {"big_cube": (100, 100, 100), "small_cube": (50, 83.3, 100), "big_bowl": (100, 100, 50), "small_bowl": (100, 100, 100)},
    "image_joint": {"big_cube": (50, 16.7, 0), "small_cube": (50, 33.3, 33.3), "big_bowl": (100, 33.3, 16.7), "small_bowl": (100, 33.3, 0)},
    "tactile_joint": {"big_cube": (0, 0, 0), "small_cube": (0, 0, 0), "big_bowl": (100, 16.7, 100), "small_bowl": (100, 16.7, 0)},
}
"""The paper's Table V (%, left, upper, right per training object)."""

PAPER_TARGETS = ("big_cube", "small_cube", "big_bowl", "small_bowl")


def check_poolable(logs: Sequence[RunLog], names: Sequence[str]) -> None:
    """BadInput unless the runs (``names``: how the user gave them) are one study: distinct folders, same targets and settings, distinct seeds."""
    folders: dict[Path, str] = {}
    for log, name in zip(logs, names):
        folder = log.run_dir.resolve()
        if folder in folders:
            raise BadInput(f"--run {name}: given twice (--run {folders[folder]}); pool different runs (seeds)")
        folders[folder] = name
    first = logs[0].config
    seeds = {first.seed: names[0]}
    for log, name in zip(logs[1:], names[1:]):
        config = log.config
        if (config.sensor, config.catalog_hash, config.parameters) != (first.sensor, first.catalog_hash, first.parameters):
            raise BadInput(f"--run {name}: its targets or settings differ from --run {names[0]}'s; pool only runs of one study (seeds)")
        if config.seed in seeds:
            raise BadInput(f"--run {name}: seed {config.seed} again (--run {seeds[config.seed]}); pool runs of different seeds")
        seeds[config.seed] = name


def _logs(logs: RunLog | Sequence[RunLog]) -> list[RunLog]:
    return [logs] if isinstance(logs, RunLog) else list(logs)


def _trials(logs: RunLog | Sequence[RunLog], experiment: str) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Logged trial payloads by (target, method), over every run."""
    out: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for log in _logs(logs):
        for record in log.stages():
            if record.stage.startswith(f"{experiment}_"):
                method = record.stage.split("_", 1)[1]
                out.setdefault((record.object, method), []).append(record.payload)
    return out


def side_rates(trials: list[dict[str, Any]]) -> dict[str, float | None]:
    """Percentage of trials whose side succeeded (None for a side the target lacks)."""
    rates: dict[str, float | None] = {}
    for side in SIDES:
        values = [t["success"][side] for t in trials if t["success"][side] is not None]
        rates[side] = 100.0 * sum(values) / len(values) if values else None
    return rates


def table_iv_rows(logs: RunLog | Sequence[RunLog]) -> list[dict[str, Any]]:
    """Rows ``object, method, trials, left, upper, right`` (%), then the paper's (when the run's objects are its)."""
    rows = []
    trials = _trials(logs, "exp1")
    for (target, method), payloads in trials.items():
        rows.append({"object": target, "method": method, "trials": len(payloads), **side_rates(payloads)})
    rows.sort(key=lambda row: (row["object"], _method_order(row["method"])))
    if rows and {row["object"] for row in rows} <= set(PAPER_TABLE_IV):
        for target, (left, upper, right) in PAPER_TABLE_IV.items():
            rows.append({"object": target, "method": "paper", "trials": 3, "left": left, "upper": upper, "right": right})
    return rows


TABLE_IV_COLUMNS = ("object", "method", "trials", "left", "upper", "right")


def table_v_columns(targets: list[str]) -> tuple[str, ...]:
    """``method, trials``, then ``<target> L|U|R`` per target, then ``mean``."""
    sides = [f"{t} {side[0].upper()}" for t in targets for side in SIDES]
    return ("method", "trials", *sides, "mean")


def table_v_rows(logs: RunLog | Sequence[RunLog]) -> tuple[list[dict[str, Any]], tuple[str, ...]]:
    """Rows per method of experiment 2 (%), then the paper's (when the runs' targets are its); and the columns.

    With several runs the columns end with ``runs`` and ``mean sd`` (the runs' means' sd).
    """
    runs = _logs(logs)
    per_run = [_trials(log, "exp2") for log in runs]
    trials: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for run_trials in per_run:
        for key, payloads in run_trials.items():
            trials.setdefault(key, []).extend(payloads)
    targets = sorted({target for target, _ in trials}, key=_target_order)
    methods = sorted({method for _, method in trials}, key=_method_order)
    run_means = _run_means(per_run, targets, methods)
    rows = []
    for method in methods:
        row: dict[str, Any] = {"method": method, "trials": min(len(trials.get((t, method), [])) for t in targets)}
        row.update(_side_rates(trials, targets, method))
        if len(runs) > 1:
            means = [one[method] for one in run_means]
            row["runs"] = len(runs)
            row["mean sd"] = float(np.std(means, ddof=1)) if None not in means else None
        rows.append(row)
    if set(targets) == set(PAPER_TARGETS):
        for method, per_target in PAPER_TABLE_V.items():
            row = {"method": f"paper {method}", "trials": 6}
            values = []
            for target in targets:
                for side, rate in zip(SIDES, per_target[target]):
                    row[f"{target} {side[0].upper()}"] = float(rate)
                    values.append(float(rate))
            row["mean"] = sum(values) / len(values)
            rows.append(row)
    columns = table_v_columns(targets)
    return rows, (*columns, "runs", "mean sd") if len(runs) > 1 else columns


def _run_means(
    per_run: Sequence[dict[tuple[str, str], list[dict[str, Any]]]], targets: list[str], methods: Sequence[str]
) -> list[dict[str, float | None]]:
    """Per run, each method's mean over the targets' sides (Table V's ``mean`` of that run alone)."""
    return [{method: _side_rates(run_trials, targets, method)["mean"] for method in methods} for run_trials in per_run]


DIFFERENCE_COLUMNS: tuple[str, ...] = ("targets", "minus", "runs", "difference", "sd", "ci low", "ci high")
"""The paired differences' table: the full model minus ``minus`` (percentage points of the sides' success)."""


def difference_rows(per_run: Sequence[dict[str, float | None]], targets: str) -> list[dict[str, Any]]:
    """The full model minus each other method, paired within runs, over the runs (`DIFFERENCE_COLUMNS`).

    ``per_run`` holds per run each method's mean success (%) over the same sides and
    placements (of the ``targets`` the rows name).  ``difference`` is the mean over the
    runs that have both methods; ``sd`` (ddof 1) and ``ci low`` / ``ci high`` (95 %,
    Student's t) are None with one run.  Each run's difference and the figures over the
    runs are rounded to 1e-9 points, so that equal rates reached by other sums give
    exactly 0.  No rows without the full model.
    """
    methods = sorted({method for run in per_run for method in run}, key=_method_order)
    if FULL_MODEL not in methods:
        return []
    rows = []
    for method in methods:
        if method == FULL_MODEL:
            continue
        differences = [
            round(run[FULL_MODEL] - run[method], 9) for run in per_run
            if run.get(FULL_MODEL) is not None and run.get(method) is not None
        ]
        mean, sd, low, high = mean_interval(differences)
        rows.append({
            "targets": targets, "minus": method, "runs": len(differences),
            **{key: None if np.isnan(value) else round(value, 9) for key, value in
               (("difference", mean), ("sd", sd), ("ci low", low), ("ci high", high))},
        })
    return rows


def table_difference_rows(logs: RunLog | Sequence[RunLog]) -> list[dict[str, Any]]:
    """Paired differences of experiment 1 (untrained targets) and experiment 2 (training targets): `difference_rows`.

    Each pair (the full model and another method) is compared within a run on the targets
    both met there: in a finished run every target, in one stopped part-way those logged
    for both, so that the difference stays paired on the same placements.
    """
    rows = []
    for experiment, label in (("exp1", "untrained (experiment 1)"), ("exp2", "training (experiment 2)")):
        per_run = [_trials(log, experiment) for log in _logs(logs)]
        targets = sorted({target for run in per_run for target, _ in run}, key=_target_order)
        methods = sorted({method for run in per_run for _, method in run}, key=_method_order)
        if FULL_MODEL not in methods:
            continue
        for method in methods:
            if method == FULL_MODEL:
                continue
            pairs = []
            for run_trials in per_run:
                met = [t for t in targets if (t, FULL_MODEL) in run_trials and (t, method) in run_trials]
                pairs.append(_run_means([run_trials], met, (FULL_MODEL, method))[0] if met else {})
            rows += difference_rows(pairs, label) if any(pairs) else []
    return rows


def missing_trials(log: RunLog) -> list[str]:
    """What a run's experiments lack for its tables to be whole, one phrase per experiment (empty when nothing is missing).

    Experiment 2 should have every method on every training target (those demonstrated);
    experiment 1 every method on every untrained target it started.  A run stopped
    part-way lacks some: its rates and means are then over what was logged.
    """
    demonstrated = {record.object for record in log.stages(stage="demonstration")}
    found = []
    for experiment, label, expected in (("exp1", "experiment 1", set()), ("exp2", "experiment 2", demonstrated)):
        trials = _trials(log, experiment)
        if not trials:
            continue
        targets = sorted(expected | {target for target, _ in trials}, key=_target_order)
        methods = sorted({method for _, method in trials}, key=_method_order)
        gaps = []
        for target in targets:
            absent = [method for method in methods if (target, method) not in trials]
            if len(absent) == len(methods):
                gaps.append(f"{target}: no trial")
            elif absent:
                gaps.append(f"{target}: no {', '.join(absent)} trial")
        if gaps:
            found.append(f"{label} unfinished ({'; '.join(gaps)})")
    return found


def _side_rates(trials: dict[tuple[str, str], list[dict[str, Any]]], targets: list[str], method: str) -> dict[str, Any]:
    """``<target> L|U|R`` (%) of one method and their ``mean`` over the sides the targets have."""
    row: dict[str, Any] = {}
    for target in targets:
        for side, rate in side_rates(trials.get((target, method), [])).items():
            row[f"{target} {side[0].upper()}"] = rate
    row["mean"] = mean_rate(row.values())
    return row


def mean_rate(rates: Iterable[float | None]) -> float | None:
    """The mean of the rates that exist (a side a target lacks is None); None when none does."""
    values = [rate for rate in rates if rate is not None]
    return sum(values) / len(values) if values else None


def _target_order(target: str) -> tuple[int, str]:
    """The paper's training objects in its order, then the others by name."""
    return (PAPER_TARGETS.index(target) if target in PAPER_TARGETS else len(PAPER_TARGETS), target)


def evaluation_rows(results: dict[str, Any] | Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], tuple[str, ...]]:
    """Rows per method of one or more `bootstrap.learned.run.evaluate_run` results, and the columns.

    ``training`` and ``untrained`` are the mean success (%) over the sides of those targets
    (each side's rate over its trials, as Table V's ``mean``; a set the evaluation did not
    meet, or without targets, has no column), then one column per target:
    the mean over its own sides.  Several runs of one study (same targets, preset and
    trials) pool their trials: every rate is the mean of the runs' rates, and the columns
    end with ``runs`` and the sd (ddof 1) of the runs' ``training`` and ``untrained``.
    """
    runs = _results(results)
    ordered, per_method = _evaluation_means(runs)
    groups = _met_groups(runs)
    rows = []
    for method, per_run in per_method.items():
        row: dict[str, Any] = {"method": method}
        for column in (*groups, *ordered):
            values = [one[column] for one in per_run]
            row[column] = None if None in values else sum(values) / len(values)
        if len(runs) > 1:
            row["runs"] = len(runs)
            for group in groups:
                values = [one[group] for one in per_run]
                row[f"{group} sd"] = None if None in values else float(np.std(values, ddof=1))
        rows.append(row)
    columns = ("method", *groups, *ordered)
    return rows, (*columns, "runs", *(f"{group} sd" for group in groups)) if len(runs) > 1 else columns


def evaluation_difference_rows(results: dict[str, Any] | Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The paired differences (`difference_rows`) of an evaluation, on its training and its untrained targets.

    Every method of a run met the same placements, so each run's difference is paired.
    """
    runs = _results(results)
    _, per_method = _evaluation_means(runs)
    rows = []
    for group in _met_groups(runs):
        per_run = [{method: means[k][group] for method, means in per_method.items()} for k in range(len(runs))]
        rows += difference_rows(per_run, group)
    return rows


def _results(results: dict[str, Any] | Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [results] if isinstance(results, dict) else list(results)


def _met_groups(runs: list[dict[str, Any]]) -> tuple[str, ...]:
    """The target sets the evaluation met, of ``training`` and ``untrained`` (a set left out has no targets)."""
    return tuple(group for group in TARGET_SETS if runs[0]["targets"][group])


def _evaluation_means(runs: list[dict[str, Any]]) -> tuple[list[str], dict[str, list[dict[str, float | None]]]]:
    """The targets (training, then untrained, each in Table V's order) and, per method, each run's means (%).

    A run's means are ``training``, ``untrained`` and one per target, each over the sides
    of those targets.
    """
    groups = {group: sorted(ids, key=_target_order) for group, ids in runs[0]["targets"].items()}
    ordered = [*groups["training"], *groups["untrained"]]

    def means(by_target: dict[str, dict[str, float | None]], targets: list[str]) -> float | None:
        return mean_rate(rate for t in targets for rate in by_target.get(t, {}).values())

    per_method = {
        method: [
            {"training": means(r["success"][method], groups["training"]), "untrained": means(r["success"][method], groups["untrained"]),
             **{t: means(r["success"][method], [t]) for t in ordered}}
            for r in runs
        ]
        for method in sorted(runs[0]["success"], key=_method_order)
    }
    return ordered, per_method


def stage_times(log: RunLog) -> dict[str, float]:
    """Wall time (s) the logged stages took, summed per kind (demonstration, cae, mtrnn, exp1, exp2)."""
    times: dict[str, float] = {}
    for record in log.stages():
        kind = stage_kind(record.stage)
        times[kind] = times.get(kind, 0.0) + float(record.payload.get("wall_s", 0.0))
    return times


def _method_order(method: str) -> int:
    return EXP2_METHODS.index(method) if method in EXP2_METHODS else len(EXP2_METHODS)
