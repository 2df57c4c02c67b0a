"""The stopping rule, eq. (1) of learn-to-wipe, shared by every effect sensor."""

from __future__ import annotations

import math
from typing import Sequence


def levels_converged(period_values: Sequence[float | None], d_eps: float) -> bool:
    """Eq. (1): |d_i - d_(i-1)| <= d_eps over the last two periods' dirt levels.

    False with fewer than two periods or when either has no value; any effect sensor's
    per-period levels (camera, haptic) go through this one rule.
    """
    if not (d_eps >= 0.0 and math.isfinite(d_eps)):
        raise ValueError(f"d_eps = {d_eps}: must be a finite number >= 0")
    if len(period_values) < 2:
        return False
    previous, last = period_values[-2], period_values[-1]
    if previous is None or last is None:
        return False
    return abs(last - previous) <= d_eps
