"""Out-of-sample evaluation (issue 11): sequential, leave-one-object-out and in-sample predictions, no simulation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from bootstrap.cycle.config import ModelSettings
from bootstrap.cycle.evaluation import ROW_KEYS, evaluate_results
from bootstrap.cycle.records import GroundRecord, GroundSample, Percept
from bootstrap.cycle.stages import fit_models

SETTINGS = ModelSettings()
RNG = np.random.default_rng(11)
PERCEPTS = [Percept(float(s), float(h), float(k)) for s, h, k in zip(RNG.uniform(0.004, 0.04, 8), RNG.uniform(80, 102, 8), RNG.uniform(600, 4000, 8))]


def _objects(features_of_a=lambda p: 1.2 - 6.0 * p.softness_m - 0.004 * (p.height_mm - 80.0)):
    """Eight objects with one experiment sample each (a from the percept), as run results and ground records."""
    results, grounds = [], []
    for index, percept in enumerate(PERCEPTS):
        a = float(features_of_a(percept))
        d = 0.5 - a / 3.0
        main = SimpleNamespace(amplitude=a, dirt_level=d)
        results.append(SimpleNamespace(object=f"o{index}", explore=SimpleNamespace(percept=percept), experiment=SimpleNamespace(main=main)))
        grounds.append(GroundRecord((GroundSample("experiment", percept.softness_m, percept.height_mm, a, d, percept.press_stiffness_n_per_m),)))
    return results, grounds


def test_rows_have_the_issue_keys_and_sequential_starts_with_nothing():
    """Rows carry exactly object, a, a_pred, a_loo, a_re, d, d_pred, d_loo, d_re; no prediction before two samples."""
    results, grounds = _objects()
    evaluation = evaluate_results(results, grounds, "paper", SETTINGS)
    rows = evaluation.to_dict()["rows"]
    assert [tuple(row) for row in rows] == [ROW_KEYS] * len(rows)
    assert rows[0]["a_pred"] is None and rows[1]["a_pred"] is None and rows[2]["a_pred"] is not None
    assert rows[0]["a_re"] is None and rows[1]["a_re"] is not None


@pytest.mark.parametrize("features", ["paper", "press"])
def test_each_prediction_is_fit_on_the_samples_it_claims(features):
    """a_pred from the objects before, a_loo from all others, a_re from those before and the object itself (oracle fits)."""
    results, grounds = _objects()
    evaluation = evaluate_results(results, grounds, features, SETTINGS)
    samples = [g.samples[0] for g in grounds]
    for index, row in enumerate(evaluation.rows):
        x = PERCEPTS[index]
        for key, subset in (
            ("a_pred", samples[:index]),
            ("a_loo", samples[:index] + samples[index + 1 :]),
            ("a_re", samples[: index + 1]),
        ):
            f_a, _ = fit_models(subset, features, SETTINGS.amplitude, SETTINGS.effect)
            assert getattr(row, key) == f_a.predict(x.vector(f_a.features)), (key, index)


def test_leave_one_out_never_sees_the_object():
    """Changing one object's measured amplitude leaves its own a_loo unchanged and moves its a_re."""
    results, grounds = _objects()
    before = evaluate_results(results, grounds, "paper", SETTINGS).rows[4]
    results[4].experiment.main.amplitude = 2.0
    grounds[4] = GroundRecord((GroundSample("experiment", PERCEPTS[4].softness_m, PERCEPTS[4].height_mm, 2.0, 0.1, None),))
    after = evaluate_results(results, grounds, "paper", SETTINGS).rows[4]
    assert after.a_loo == before.a_loo
    assert after.a_re != before.a_re


def test_summary_medians_follow_the_rows():
    """The summary's soft and all-object medians are the medians of the rows' relative errors."""
    results, grounds = _objects()
    evaluation = evaluate_results(results, grounds, "press", SETTINGS)
    rows, s = evaluation.rows, evaluation.softness_m
    soft = [abs(r.a_loo - r.a) / r.a for r, si in zip(rows, s) if si >= 0.02]
    every = [abs(r.a_loo - r.a) / r.a for r in rows]
    assert evaluation.summary.a_loo_median_rel == pytest.approx(float(np.median(soft)))
    assert evaluation.summary.a_loo_median_rel_all == pytest.approx(float(np.median(every)))
    assert evaluation.summary.d_loo_median_abs == pytest.approx(float(np.median([abs(r.d_loo - r.d) for r in rows])))


def test_press_features_need_a_press_measurement():
    """A percept without a press stiffness cannot feed the press feature set (ValueError naming the feature)."""
    with pytest.raises(ValueError, match="press_log10_stiffness"):
        Percept(0.02, 90.0, None).vector(("softness_m", "height_mm", "press_log10_stiffness"))


def test_the_summary_lines_say_how_many_objects_each_median_is_over():
    """`evaluate`'s text: each median names its object count (rows with that prediction, soft ones where it says so), so a median of one object reads as one."""
    from bootstrap.report.evaluation import SUMMARY_LABELS, evaluation_text

    results, grounds = _objects()
    evaluation = evaluate_results(results, grounds, "paper", SETTINGS)
    rows, s = evaluation.rows, evaluation.softness_m
    expected = {
        "a_pred_median_rel": sum(1 for r, si in zip(rows, s) if r.a_pred is not None and si >= 0.02),
        "a_pred_median_rel_all": sum(1 for r in rows if r.a_pred is not None),
        "a_re_median_rel_all": sum(1 for r in rows if r.a_re is not None),
        "d_loo_median_abs": len(rows),
    }
    assert expected["a_pred_median_rel_all"] == len(rows) - 2
    lines = evaluation_text(evaluation).splitlines()
    for key, n in expected.items():
        line = next(line for line in lines if line.startswith(SUMMARY_LABELS[key] + ":"))
        assert line.endswith(f" ({n} object{'' if n == 1 else 's'})"), line
