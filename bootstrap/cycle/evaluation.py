"""Out-of-sample evaluation of a run's internal models: sequential, leave-one-object-out and in-sample.

For every finished object of a run, from its logged records alone (`bootstrap evaluate`):

* ``a_pred``, ``d_pred``: the sequential prediction, made before the object's
  experiment from the samples of the objects before it (run order): f_A(P), and f_E
  at the amplitude the experiment started from (a_pred, or a0 = 1 without a
  prediction), as `bootstrap.cycle.stages.ExperimentStage` makes it.  With the run's own
  feature set and model settings this is the logged a_hat and d_hat; with another it is
  what that feature set would have predicted from the same samples.
* ``a_loo``, ``d_loo``: leave one object out: f_A and f_E refit on every other
  object's samples; d_loo = f_E(P, a_loo), so neither number has seen the object.
* ``a_re``, ``d_re``: the in-sample re-estimate by the models that include the object
  (the samples up to and including it, as `bootstrap.cycle.stages.ModelStage`
  records it), with d_re at the measured a: what Table I's a_hat and d_hat appear to be.

``a`` and ``d`` are the experiment's measured amplitude and learning-sensor dirt level.
The summary holds medians of |x - a| / a over soft objects (s >= 0.02,
`bootstrap.cycle.records.SOFT_SOFTNESS_M`) and over all objects, and the median
|d_loo - d|.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from bootstrap.cycle.config import ModelSettings
from bootstrap.cycle.engine import experiment_config
from bootstrap.cycle.records import SOFT_SOFTNESS_M, GroundRecord, GroundSample, ObjectResult, Percept
from bootstrap.cycle.results import object_results
from bootstrap.cycle.stages import fit_models
from bootstrap.errors import BadInput
from bootstrap.models import SVRSettings, percept_features
from bootstrap.records import Record
from bootstrap.runlog import RunLog

ROW_KEYS = ("object", "a", "a_pred", "a_loo", "a_re", "d", "d_pred", "d_loo", "d_re")
"""The keys of an evaluation row (`bootstrap evaluate --json`'s ``rows``)."""


@dataclass(frozen=True)
class EvaluationRow(Record):
    """One object's predictions next to its measured a and d (see the module docstring); None: no model yet."""

    object: str
    a: float
    a_pred: float | None
    a_loo: float | None
    a_re: float | None
    d: float | None
    d_pred: float | None
    d_loo: float | None
    d_re: float | None


@dataclass(frozen=True)
class EvaluationSummary(Record):
    """Medians of the row errors (None where no object has the figure)."""

    a_pred_median_rel: float | None
    a_loo_median_rel: float | None
    a_re_median_rel: float | None
    a_pred_median_rel_all: float | None
    a_loo_median_rel_all: float | None
    a_re_median_rel_all: float | None
    d_loo_median_abs: float | None


@dataclass(frozen=True)
class Evaluation:
    """The evaluation of one run with one feature set."""

    features: str
    rows: tuple[EvaluationRow, ...]
    summary: EvaluationSummary
    softness_m: tuple[float, ...]
    """Each row's s (m), for the soft-object summaries."""

    def to_dict(self) -> dict[str, Any]:
        """`bootstrap evaluate --json`: ``rows`` (keys `ROW_KEYS`) and ``summary``."""
        return {"rows": [row.to_dict() for row in self.rows], "summary": self.summary.to_dict()}


@dataclass(frozen=True)
class _Object:
    """What the evaluation needs of one finished object."""

    name: str
    percept: Percept
    amplitude: float
    dirt_level: float | None
    samples: tuple[GroundSample, ...]


def _predict(
    samples: Sequence[GroundSample],
    target: _Object,
    features: str,
    amplitude_settings: SVRSettings,
    effect_settings: SVRSettings,
    effect_at: str,
) -> tuple[float | None, float | None]:
    """(a, d) predicted for ``target`` by models fit on ``samples``; d at a_hat (or 1 without one), or at the measured a."""
    f_a, f_e = fit_models(samples, features, amplitude_settings, effect_settings)
    x = target.percept.vector(f_a.features)
    a_hat = f_a.predict(x)
    if a_hat is None:
        return None, None
    if effect_at == "measured":
        amplitude = target.amplitude
    else:
        amplitude = 1.0 if a_hat <= 0 else a_hat
    return a_hat, f_e.predict(np.array([*x, amplitude]))


def _median(values: list[float]) -> float | None:
    return float(statistics.median(values)) if values else None


def evaluate_results(
    results: Sequence[ObjectResult], grounds: Sequence[GroundRecord], features: str, models: ModelSettings
) -> Evaluation:
    """Evaluate finished objects (run order) with their ground records (module docstring).

    ``features`` and ``models`` are the feature set and SVR settings to evaluate with
    (the run's own, or another set's to compare).
    """
    objects = [
        _Object(result.object, result.explore.percept, result.experiment.main.amplitude, result.experiment.main.dirt_level, ground.samples)
        for result, ground in zip(results, grounds)
    ]
    settings = (models.amplitude, models.effect)
    rows = []
    for index, target in enumerate(objects):
        before = [s for o in objects[:index] for s in o.samples]
        others = [s for k, o in enumerate(objects) if k != index for s in o.samples]
        a_pred, d_pred = _predict(before, target, features, *settings, effect_at="prediction")
        a_loo, d_loo = _predict(others, target, features, *settings, effect_at="prediction")
        a_re, d_re = _predict([*before, *target.samples], target, features, *settings, effect_at="measured")
        rows.append(EvaluationRow(target.name, target.amplitude, a_pred, a_loo, a_re, target.dirt_level, d_pred, d_loo, d_re))
    softness = tuple(o.percept.softness_m for o in objects)

    def relative(key: str, soft_only: bool) -> float | None:
        return _median([
            abs(getattr(row, key) - row.a) / row.a
            for row, s in zip(rows, softness)
            if getattr(row, key) is not None and (s >= SOFT_SOFTNESS_M or not soft_only)
        ])

    summary = EvaluationSummary(
        a_pred_median_rel=relative("a_pred", True),
        a_loo_median_rel=relative("a_loo", True),
        a_re_median_rel=relative("a_re", True),
        a_pred_median_rel_all=relative("a_pred", False),
        a_loo_median_rel_all=relative("a_loo", False),
        a_re_median_rel_all=relative("a_re", False),
        d_loo_median_abs=_median([abs(row.d_loo - row.d) for row in rows if row.d_loo is not None and row.d is not None]),
    )
    return Evaluation(features, tuple(rows), summary, softness)


def evaluate_run(log: RunLog, features: str | None = None) -> Evaluation:
    """Evaluate a run's finished objects with ``features`` (default: the run's own feature set and settings).

    Raises `BadInput` for a run without its whole configuration (`experiment_config`) and
    for the ``press`` features on a run made before the press probe existed.
    """
    config = experiment_config(log)
    features = config.features if features is None else features
    models = config.models if features == config.features else ModelSettings.for_features(features)
    results = object_results(log)
    grounds = []
    for result in results:
        ground = GroundRecord.load(log, result.object, result.iteration)
        if ground is None:
            raise BadInput(f"--run {log.run_dir}: {result.object} has no ground stage")
        if "press_log10_stiffness" in percept_features(features) and result.explore.press is None:
            raise BadInput(
                f"--features {features}: the run {log.run_dir} has no press probe of {result.object} (made before it existed)"
            )
        grounds.append(ground)
    return evaluate_results(results, grounds, features, models)
