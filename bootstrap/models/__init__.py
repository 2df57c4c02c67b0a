"""Internal models of the learning cycle: f_A (s, h) -> a and f_E (s, h, a) -> d."""

from bootstrap.models.svr import (
    AMPLITUDE_MODEL,
    EFFECT_MODEL,
    MIN_SAMPLES,
    InternalModel,
    SVRSettings,
    amplitude_model,
    effect_model,
)

__all__ = [
    "AMPLITUDE_MODEL",
    "EFFECT_MODEL",
    "MIN_SAMPLES",
    "InternalModel",
    "SVRSettings",
    "amplitude_model",
    "effect_model",
]
