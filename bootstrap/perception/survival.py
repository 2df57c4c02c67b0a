"""P(a hidden pixel is still dirty | the tool's sliding over it while hidden), from uncovered pixels."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import isotonic_regression

SURVIVAL_BIN_M = 0.001
"""Bin width (m of the tool's sliding) of `SurvivalCurve`."""


class SurvivalCurve:
    """P(still dirty | the tool's work on a pixel while it was hidden), from uncovered pixels.

    The work w is how far the tool slid over the pixel (m).  Under the tool a grain's
    mass falls as exp(-k w) and a pixel shows dirt while its mass is above the
    visibility threshold, so the survival is close to a step; it is fitted without a
    shape.  The events (`add`) are binned in work (``bin_m``) and a non-increasing
    function of the work is fitted to the share still dirty per bin, weighted by the
    bin's events (pool adjacent violators, scipy's `isotonic_regression`, the same
    computation as scikit-learn's `IsotonicRegression.fit`, which a test holds it to bit
    for bit, without its per-call input validation).  Beyond the events' range it is held
    at the nearest fitted value; with no event it is 1 (nothing known to have gone).
    """

    def __init__(self, bin_m: float = SURVIVAL_BIN_M) -> None:
        if not (bin_m > 0.0 and math.isfinite(bin_m)):
            raise ValueError(f"SurvivalCurve: bin_m = {bin_m}: must be a finite number > 0")
        self.bin_m = float(bin_m)
        self._dirty = np.zeros(0)
        self._total = np.zeros(0)
        self._knots: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def events(self) -> int:
        """Uncovered pixels with work > 0 seen so far."""
        return int(self._total.sum())

    def add(self, work_m: np.ndarray, still_dirty: np.ndarray) -> None:
        """Events: pixels seen dirty, hidden while the tool did ``work_m`` on them, now seen again."""
        work = np.asarray(work_m, dtype=float).ravel()
        dirty = np.asarray(still_dirty, dtype=bool).ravel()
        keep = work > 0.0
        if not keep.any():
            return
        bins = np.floor(work[keep] / self.bin_m).astype(np.int64)
        size = max(len(self._total), int(bins.max()) + 1)
        self._total = np.pad(self._total, (0, size - len(self._total))) + np.bincount(bins, minlength=size)
        self._dirty = np.pad(self._dirty, (0, size - len(self._dirty))) + np.bincount(
            bins, weights=dirty[keep].astype(float), minlength=size
        )
        self._knots = None

    def __call__(self, work_m: np.ndarray) -> np.ndarray:
        """Survival (same shape as ``work_m``): 1 where no work was done."""
        work = np.asarray(work_m, dtype=float)
        occupied = np.flatnonzero(self._total)
        if occupied.size == 0 or work.size == 0:
            return np.ones_like(work)
        if self._knots is None:
            self._knots = _decreasing_fit((occupied + 0.5) * self.bin_m, self._dirty[occupied] / self._total[occupied],
                                          self._total[occupied])
        # The fitted curve is linear between its thresholds; `IsotonicRegression.predict`
        # evaluates it with this np.interp (through scipy's interp1d) after validating its
        # input, and np.interp's end values are its clip.
        survival = np.interp(work, *self._knots)
        return np.where(work > 0.0, survival, 1.0)


def _decreasing_fit(x: np.ndarray, share: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knots (x, y) of the weighted non-increasing least-squares fit to ``share`` in [0, 1] at sorted unique ``x``.

    The steps of `IsotonicRegression(increasing=False, y_min=0, y_max=1).fit` on unique,
    sorted inputs with positive weights: each point's weighted mean (y w) / w, pool
    adjacent violators, the clip, and only the knots where the fit changes.
    """
    y = (share * weight) / weight
    fitted = np.asarray(isotonic_regression(y, weights=weight, increasing=False).x, dtype=float)
    np.clip(fitted, 0.0, 1.0, fitted)
    keep = np.ones(len(fitted), dtype=bool)
    keep[1:-1] = np.not_equal(fitted[1:-1], fitted[:-2]) | np.not_equal(fitted[1:-1], fitted[2:])
    return x[keep], fitted[keep]
