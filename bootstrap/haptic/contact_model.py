"""The contact model of a tool-medium-surface: from measured force to the chance of an effect.

haptic-effect-inference Sec. IV, eqs. (3) and (6).

Normalized force, eq. (3)::

    f'_n = min(f_max, f_n) / f_norm

with f_n the normal contact force (N, >= 0 when pressing), f_max the controller's
saturation force and f_norm the desired contact force (25 N in this project), so that
f'_n = 1 is nominal contact and eq. (4) selects 0.9 <= f'_n <= 1.0.

Force to effect (our reading of the paper's rule)
-------------------------------------------------
The paper simulates a sample's effect "if f'_n >= |log L(theta | x_i)|" with the
log-normal density p of eq. (6) (mu, sigma per tool-medium-surface).  Read literally,
with x_i = f'_n, it is a deterministic force window in disguise and unusable with the
paper's own sponge values (mu = 1.0, sigma = 0.8: |log p| >= 1.38 everywhere, so no
sample with f'_n <= 1 would ever act).
We keep its two ideas -- a sample acts when its force clears a threshold, and the
threshold is not fixed but log-normally spread -- and make it a probability:

    a contact sample acts when G * f'_n >= 1,   G ~ LogNormal(mu, sigma),

where G is the (unknowable, per-sample) efficacy of the tool on the medium: the force
"counts" G times.  Equivalently the sample's threshold 1 / G ~ LogNormal(-mu, sigma)
is drawn per sample and the paper's comparison "f'_n >= threshold" is made with it::

    P(effect | f'_n) = P(G >= 1 / f'_n) = lognorm(s=sigma, scale=exp(mu)).sf(1 / f'_n)
                     = Phi((mu + ln f'_n) / sigma),         P = 0 for f'_n <= 0.

`estimate_effect` draws one uniform number per sample from the caller's seeded
``numpy.random.Generator`` and lets a contact sample act when it is below P.

Properties: P rises monotonically from 0 (no force) to 1; it is 1/2 at
f'_n = exp(-mu), the median threshold, and Phi(mu / sigma) at nominal force; sigma -> 0
gives the fixed threshold exp(-mu) the paper wants to avoid.  Fig. 6 reads: a steep,
narrow density (small sigma, a window wiper on water) makes P a steep step placed below
nominal force, so even path segments with a lower force have their effect; a flat,
wide density (large sigma, a broom on fine sand) makes P shallow, Phi(mu / sigma) stays
well below 1 and even high forces may have no effect.  With the paper's sponge
(mu = 1.0, sigma = 0.8): P = 0.89 at f'_n = 1, 0.65 at 0.5, 0.22 at 0.2, so a short
loss of force costs little, as the paper reports for Fig. 7.

Sampling rate: the draw is per telemetry sample, as the paper's rule is per
measurement, and the estimator never reads the rate.  But a particle stays under a
sliding footprint of length l for about l * rate / speed samples and survives an absorb
with probability (1 - P) to that power, so the same (mu, sigma) act more on 1 kHz
telemetry than on 60 Hz.  Calibrate at the rate you estimate at; to carry a per-sample
probability p from rate r1 to rate r2, use 1 - (1 - p) ** (r1 / r2).

Choosing mu and sigma: exp(-mu) is the normalized force at which half the samples act
and Phi(mu / sigma) the share that acts at nominal force.  Like the paper (which set
them empirically) we calibrate them per tool-medium-surface from trials whose effect
the camera can observe, never from the ground truth.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import MISSING, asdict, dataclass, fields
from typing import Any, Mapping

import numpy as np
from scipy.stats import lognorm


MU_LIMIT = 100.0
"""Largest |mu| of eq. (6) accepted: exp(mu), the median efficacy, must stay a float, and beyond
about 20 P(effect) is already 0 or 1 at every force the arm exerts (the calibrations fit -3.5 to 1.5)."""

HIGH_CONFIDENCE_BAND = (0.9, 1.0)
"""Eq. (4): normalized forces within 10 % below the desired contact force."""


@dataclass(frozen=True)
class ContactModel:
    """Contact model of one tool-medium-surface, eqs. (3), (4) and (6).

    Attributes
    ----------
    mu, sigma : mean and standard deviation of log G, eq. (6) (see the module's
        mapping); sigma > 0.
    f_max_n : saturation of the normal force in eq. (3) (N); at least 0.9 f_norm_n,
        or the band of eq. (4) could never be reached.
    f_norm_n : desired contact force, the denominator of eq. (3) (N).
    plane_eps_m : eps of eq. (5): largest distance (m) from the fitted surface plane
        for a sample to count as on the surface (RANSAC's residual threshold too).
    f_contact_n : smallest normal force (N) that counts as touching something; a
        sample below it is never in contact, on the plane or not.  Default 5 N, the
        wiping skill's contact threshold; at most 0.9 f_norm_n.
    """

    mu: float
    sigma: float
    f_max_n: float
    f_norm_n: float
    plane_eps_m: float = 0.01
    f_contact_n: float = 5.0

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise ValueError(f"contact model: {item.name} = {value!r}: must be a finite number")
            object.__setattr__(self, item.name, float(value))
        if abs(self.mu) > MU_LIMIT:
            raise ValueError(f"contact model: mu = {self.mu}: must be within [-{MU_LIMIT:g}, {MU_LIMIT:g}]")
        for name in ("sigma", "f_norm_n", "f_max_n", "plane_eps_m"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"contact model: {name} = {getattr(self, name)}: must be > 0")
        if not 0.0 <= self.f_contact_n <= HIGH_CONFIDENCE_BAND[0] * self.f_norm_n:
            raise ValueError(
                f"contact model: f_contact_n = {self.f_contact_n}: must be >= 0 and <= "
                f"{HIGH_CONFIDENCE_BAND[0]} * f_norm_n = {HIGH_CONFIDENCE_BAND[0] * self.f_norm_n}"
            )
        if self.f_max_n < HIGH_CONFIDENCE_BAND[0] * self.f_norm_n:
            raise ValueError(
                f"contact model: f_max_n = {self.f_max_n}: must be >= {HIGH_CONFIDENCE_BAND[0]} * f_norm_n "
                f"= {HIGH_CONFIDENCE_BAND[0] * self.f_norm_n} so that eq. (4) can select samples"
            )

    def normalized_force(self, normal_force_n: np.ndarray) -> np.ndarray:
        """Eq. (3): f'_n = min(f_max, f_n) / f_norm, same shape as ``normal_force_n`` (N)."""
        return np.minimum(self.f_max_n, np.asarray(normal_force_n, dtype=float)) / self.f_norm_n

    def effect_probability(self, f_prime: np.ndarray) -> np.ndarray:
        """P(effect | f'_n) = lognorm(sigma, scale=exp(mu)).sf(1 / f'_n), in [0, 1].

        ``f_prime`` is any array of normalized forces (eq. (3)); the result has its
        shape.  Non-positive forces give 0.  See the module docstring for why.
        """
        f_prime = np.asarray(f_prime, dtype=float)
        positive = f_prime > 0.0
        inverse = np.divide(1.0, f_prime, out=np.full(f_prime.shape, np.inf), where=positive)
        probability = lognorm.sf(inverse, self.sigma, scale=math.exp(self.mu))
        return np.where(positive, probability, 0.0)

    def to_dict(self) -> dict[str, float]:
        """JSON-ready parameters (for the run log)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ContactModel:
        """Inverse of `to_dict`; raises ValueError for unknown or missing keys."""
        names = [item.name for item in fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"contact model: unknown key(s) {', '.join(unknown)}: allowed are {', '.join(names)}")
        required = [item.name for item in fields(cls) if item.default is MISSING]
        missing = [name for name in required if name not in data]
        if missing:
            raise ValueError(f"contact model: missing key(s) {', '.join(missing)}")
        return cls(**data)


PAPER_SPONGE = ContactModel(mu=1.0, sigma=0.8, f_max_n=25.0, f_norm_n=25.0)
"""The paper's sponge collecting glass chippings (Fig. 7), with this project's 25 N."""
