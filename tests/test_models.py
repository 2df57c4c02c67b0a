"""The internal models f_A and f_E: paper settings, no prediction before two samples, kernel oracle."""

from __future__ import annotations

import numpy as np
import pytest

from bootstrap.models import AMPLITUDE_MODEL, EFFECT_MODEL, SVRSettings, amplitude_model, effect_model

# (s, h) of Table I's first objects and their amplitudes.
X = np.array([[0.0343, 79.0], [0.0384, 91.0], [0.0358, 102.0], [0.00474, 87.0], [0.00774, 91.0]])
A = np.array([1.0, 0.948, 1.139, 0.696, 1.0])


def test_paper_hyper_parameters():
    """f_A uses C = 50, gamma = 0.5 and f_E C = 10, gamma = 0.33, as in the paper."""
    assert (AMPLITUDE_MODEL.C, AMPLITUDE_MODEL.gamma) == (50.0, 0.5)
    assert (EFFECT_MODEL.C, EFFECT_MODEL.gamma) == (10.0, 0.33)
    assert amplitude_model().features == ("softness_m", "height_mm")
    assert effect_model().features == ("softness_m", "height_mm", "amplitude")


@pytest.mark.parametrize("n", [0, 1])
def test_no_prediction_before_two_samples(n):
    """With fewer than two samples the model predicts nothing (the cycle starts from a0 = 1)."""
    model = amplitude_model().fit(X[:n], A[:n])
    assert not model.ready
    assert model.predict(X[0]) is None


def test_prediction_equals_hand_computed_kernel_sum():
    """predict() equals b + sum_i alpha_i exp(-gamma ||z - z_i||^2) on standardised inputs."""
    model = amplitude_model().fit(X, A)
    scaler, svr = model.kernel_terms()
    query = np.array([0.02, 95.0])
    z = (query - scaler.mean_) / scaler.scale_
    distances = np.sum((svr.support_vectors_ - z) ** 2, axis=1)
    expected = float(svr.intercept_[0] + svr.dual_coef_[0] @ np.exp(-AMPLITUDE_MODEL.gamma * distances))
    assert model.predict(query) == pytest.approx(expected, rel=1e-12)


def test_refit_uses_all_data():
    """Refitting on more data changes the prediction and counts the samples."""
    model = amplitude_model().fit(X[:2], A[:2])
    first = model.predict(np.array([0.006, 88.0]))
    model.fit(X, A)
    assert model.n_samples == 5
    assert model.predict(np.array([0.006, 88.0])) != pytest.approx(first)


def test_fits_within_epsilon_tube_on_training_data():
    """With C = 50 the amplitude model reproduces its training data within about epsilon."""
    model = amplitude_model().fit(X, A)
    errors = [abs(model.predict(x) - a) for x, a in zip(X, A)]
    assert max(errors) <= AMPLITUDE_MODEL.epsilon + 2e-3  # LIBSVM stops at tolerance 1e-3


def test_bad_settings_and_data_are_rejected():
    """Non-positive hyper-parameters and non-finite training data are refused with a clear message."""
    with pytest.raises(ValueError, match="C = 0"):
        SVRSettings(C=0, gamma=0.5)
    with pytest.raises(ValueError, match="non-finite"):
        amplitude_model().fit(np.array([[np.nan, 1.0], [0.1, 2.0]]), np.array([1.0, 2.0]))
