"""The inputs of f_A and f_E: which percept features a feature set uses.

``paper`` is learn-to-wipe's (Sec. III-A): an object is (s, h), f_A(s, h) -> a and
f_E(s, h, a) -> d.  ``press`` adds the press probe's stiffness along the pressing axis
(`bootstrap.skills.press`), as its base-10 logarithm: f_A(s, h, log10 k) and
f_E(s, h, log10 k, a).  The logarithm because stiffnesses span a factor of ten between
a sponge and a wooden block and their effect on the press depth (25 N / k) is
multiplicative; the models standardise every input as they do s and h.  The values come
from the percept (`bootstrap.cycle.records.Percept.value`).
"""

from __future__ import annotations

FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "paper": ("softness_m", "height_mm"),
    "press": ("softness_m", "height_mm", "press_log10_stiffness"),
}
"""The percept features of each feature set, in model-input order."""

FEATURES: tuple[str, ...] = tuple(FEATURE_SETS)
"""The feature sets' names (``--features``)."""

DEFAULT_FEATURES = "paper"


def percept_features(features: str) -> tuple[str, ...]:
    """The percept features of the feature set ``features``; ValueError for an unknown one."""
    if features not in FEATURE_SETS:
        raise ValueError(f"features = {features!r}: must be one of {', '.join(FEATURES)}")
    return FEATURE_SETS[features]
