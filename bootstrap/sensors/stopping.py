"""When an effect sensor's dirt level has converged: eq. (1) of learn-to-wipe, the one rule every sensor uses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from bootstrap.perception import levels_converged
from bootstrap.records import check_range
from bootstrap.skills.limits import MAX_PERIODS


@dataclass(frozen=True)
class StopRule:
    """Eq. (1): |d_i - d_(i-1)| <= ``d_eps`` over the last two periods, checked from period ``min_periods`` on.

    The first periods of a slow cleaner can look unchanged to a sensor, hence the
    minimum number of periods before the rule may end a trial.
    """

    d_eps: float = 0.01
    min_periods: int = 3

    def __post_init__(self) -> None:
        check_range("d_eps", self.d_eps, 0.0)
        check_range("min_periods", self.min_periods, 1, MAX_PERIODS, integer=True)

    def converged(self, period_values: Sequence[float | None]) -> bool:
        """Whether a sensor's per-period dirt levels (None: a period without a reading) have converged."""
        return len(period_values) >= self.min_periods and levels_converged(period_values, self.d_eps)
