"""The mean of a few repeated measurements (runs, seeds) with its Student's t interval.

Used wherever results are summarised over runs: a sweep's statistics per condition
(`bootstrap.sweep.aggregate`) and the paired differences of the paper-3 tables
(`bootstrap.learned.results`).
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

CONFIDENCE = 0.95
"""The coverage of the intervals."""


def mean_interval(values: Iterable[float], confidence: float = CONFIDENCE) -> tuple[float, float, float, float]:
    """Mean, sd (ddof 1) and the t-interval (low, high) of the mean of ``values``.

    NaN values are dropped first; the sd and the interval are NaN with fewer than two
    values left, everything is NaN with none.
    """
    data = np.asarray(list(values), float)
    data = data[~np.isnan(data)]
    n = len(data)
    if n == 0:
        return (math.nan,) * 4
    mean = float(data.mean())
    if n == 1:
        return mean, math.nan, math.nan, math.nan
    from scipy import stats  # here, not at the top: its import costs more than the tables that call this

    sd = float(data.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return mean, sd, mean - half, mean + half
