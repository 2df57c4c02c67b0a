"""f_A and f_E as epsilon-SVR with an RBF kernel on standardised features (learn-to-wipe Sec. III-D).

The paper trains with LIBSVM, C = 50 and gamma = 0.5 for f_A: (s, h) -> a and C = 10,
gamma = 0.33 for f_E: (s, h, a) -> d.  scikit-learn's `SVR` wraps the same LIBSVM.  Two
notes on the reading:

* The paper writes the RBF kernel as exp(-gamma ||x - x_i||); LIBSVM (and so the
  paper's models) use the squared distance, exp(-gamma ||x - x_i||^2), as we do.
* Features are standardised (`StandardScaler`) before the kernel, so gamma acts on
  unit-variance softness (m), height (mm) and amplitude alike.
* The paper gives no epsilon.  LIBSVM's default 0.1 is a tenth of the whole amplitude
  range and leaves in-sample re-estimates 0.1 off; Table I's re-estimates equal the
  measured amplitudes within 0.01 for most objects, so we use epsilon = 0.01.

Models are refit from the whole data set after every grounding, as the paper does,
and never pickled: a run log keeps the data and the models are refit from it.
With fewer than `MIN_SAMPLES` samples there is no prediction (the cycle then starts
from a0 = 1 and expects no effect).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR

from bootstrap.models.features import percept_features

MIN_SAMPLES = 2


@dataclass(frozen=True)
class SVRSettings:
    """Hyper-parameters of one epsilon-SVR (RBF kernel)."""

    C: float
    gamma: float
    epsilon: float = 0.01

    def __post_init__(self) -> None:
        for name in ("C", "gamma"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
        if not (math.isfinite(self.epsilon) and self.epsilon >= 0):
            raise ValueError(f"epsilon = {self.epsilon!r}: must be a finite number >= 0")


AMPLITUDE_MODEL = SVRSettings(C=50.0, gamma=0.5)
EFFECT_MODEL = SVRSettings(C=10.0, gamma=0.33)
"""The paper's settings (learn-to-wipe Sec. V) with epsilon = 0.01: the ``paper`` feature set's."""

PRESS_AMPLITUDE_MODEL = SVRSettings(C=3.0, gamma=0.05, epsilon=0.001)
PRESS_EFFECT_MODEL = SVRSettings(C=10.0, gamma=0.33)
"""The ``press`` feature set's settings (see docs/decisions.md, "Models")."""

MODEL_SETTINGS: dict[str, tuple[SVRSettings, SVRSettings]] = {
    "paper": (AMPLITUDE_MODEL, EFFECT_MODEL),
    "press": (PRESS_AMPLITUDE_MODEL, PRESS_EFFECT_MODEL),
}
"""(f_A, f_E) settings per feature set (`bootstrap.models.features.FEATURE_SETS`)."""


@dataclass
class InternalModel:
    """One internal model: named input features -> one output, refit on demand.

    Thin holder around a `Pipeline(StandardScaler(), SVR())`.
    """

    name: str
    features: tuple[str, ...]
    settings: SVRSettings
    _pipeline: Pipeline | None = field(default=None, init=False, repr=False)
    _n_samples: int = field(default=0, init=False)

    @property
    def n_samples(self) -> int:
        """Samples of the last fit."""
        return self._n_samples

    @property
    def ready(self) -> bool:
        """True when the model was fit on at least `MIN_SAMPLES` samples."""
        return self._pipeline is not None

    def fit(self, x: np.ndarray, y: np.ndarray) -> "InternalModel":
        """Refit from all data: ``x`` (N, F) in the order of `features`, ``y`` (N,)."""
        x = np.asarray(x, dtype=float).reshape(-1, len(self.features))
        y = np.asarray(y, dtype=float).reshape(-1)
        if x.shape[0] != y.shape[0]:
            raise ValueError(f"{self.name}: {x.shape[0]} inputs but {y.shape[0]} outputs")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError(f"{self.name}: training data contains non-finite values")
        self._n_samples = int(y.size)
        if y.size < MIN_SAMPLES:
            self._pipeline = None
            return self
        pipeline = make_pipeline(
            StandardScaler(), SVR(kernel="rbf", C=self.settings.C, gamma=self.settings.gamma, epsilon=self.settings.epsilon)
        )
        self._pipeline = pipeline.fit(x, y)
        return self

    def predict(self, x: np.ndarray) -> float | None:
        """Prediction for one input (F,), or None before `MIN_SAMPLES` samples."""
        if self._pipeline is None:
            return None
        row = np.asarray(x, dtype=float).reshape(1, len(self.features))
        return float(self._pipeline.predict(row)[0])

    def kernel_terms(self) -> tuple[StandardScaler, SVR]:
        """The fitted scaler and SVR (for inspection and oracle tests)."""
        if self._pipeline is None:
            raise ValueError(f"{self.name}: not fitted")
        return self._pipeline[0], self._pipeline[1]


def amplitude_model(settings: SVRSettings = AMPLITUDE_MODEL, features: str = "paper") -> InternalModel:
    """f_A: percept -> amplitude a; ``paper``: (softness s [m], height h [mm]) (`bootstrap.models.features`)."""
    return InternalModel("f_A", percept_features(features), settings)


def effect_model(settings: SVRSettings = EFFECT_MODEL, features: str = "paper") -> InternalModel:
    """f_E: (percept, amplitude a) -> dirt level d; ``paper``: (s [m], h [mm], a)."""
    return InternalModel("f_E", (*percept_features(features), "amplitude"), settings)
