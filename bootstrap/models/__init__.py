"""Internal models of the learning cycle: f_A (s, h) -> a and f_E (s, h, a) -> d, and their feature sets."""

from bootstrap.models.features import DEFAULT_FEATURES, FEATURE_SETS, FEATURES, percept_features
from bootstrap.models.svr import (
    AMPLITUDE_MODEL,
    EFFECT_MODEL,
    MIN_SAMPLES,
    MODEL_SETTINGS,
    InternalModel,
    SVRSettings,
    amplitude_model,
    effect_model,
)

__all__ = [
    "AMPLITUDE_MODEL",
    "DEFAULT_FEATURES",
    "FEATURES",
    "FEATURE_SETS",
    "EFFECT_MODEL",
    "MIN_SAMPLES",
    "MODEL_SETTINGS",
    "InternalModel",
    "SVRSettings",
    "amplitude_model",
    "effect_model",
    "percept_features",
]
