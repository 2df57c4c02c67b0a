"""Automatic segmentation of a wiping demonstration into its transient part and periodic pattern.

Sec. IV-A of learn-to-wipe: "motion data representing human wiping demonstrations gets
segmented to identify the transient part and the periodic pattern".  The segmentation
here works from the data alone.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.demonstration import Demonstration, shipped_data_path
from bootstrap.records import Record

ALGORITHM = "segment_demonstration v1"
"""Name and version of the segmentation with its default settings; part of every record's key.

Change the version with any change of `segment_demonstration` or its defaults that changes
a result, and regenerate the shipped record (``python -m bootstrap.primitives.make_demonstration``).
"""

RECORD_FILE = "demonstration_segmentation.json"
"""The stored segmentation of the shipped demonstration, beside it in ``bootstrap/primitives/data/``."""


@dataclass(frozen=True)
class Segmentation(Record):
    """Transient / periodic split of a demonstration, found from the data (a JSON record).

    Attributes
    ----------
    period_s : float
        Period of the periodic part (s).
    transient_end_s : float
        Time (s) after which the trajectory repeats itself period after period.
    transient_end_index : int
        First sample of the periodic part.
    tolerance_m : float
        Repetition tolerance used (m): largest distance of the phase-space state from the
        mean periodic pattern that still counts as repeating.
    """

    period_s: float
    transient_end_s: float
    transient_end_index: int
    tolerance_m: float


def _check_uniform(t_s: ArrayLike, xy_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    t = np.asarray(t_s, dtype=float)
    xy = np.asarray(xy_m, dtype=float)
    if xy.ndim == 1:
        xy = xy[:, None]
    if t.ndim != 1 or xy.ndim != 2 or xy.shape[0] != t.size:
        raise ValueError(f"segment_demonstration: t_s {t.shape} and xy_m {xy.shape}: need (T,) and (T, D)")
    if t.size < 50 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
        raise ValueError("segment_demonstration: need at least 50 finite samples")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
        raise ValueError("segment_demonstration: t_s must be uniformly sampled (resample first)")
    return t, xy, dt


def _autocorrelation_period(velocity: NDArray[np.float64], dt: float, min_lag_s: float) -> float:
    """Period (s) from the normalised autocorrelation of a (T, D) velocity signal.

    The shortest lag whose autocorrelation peak reaches 85 % of the highest peak, refined
    by a parabola through the peak.
    """
    v = velocity - velocity.mean(axis=0)
    n = v.shape[0]
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(v, size, axis=0)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, size, axis=0)[:n].sum(axis=1)
    acf = acf / (n - np.arange(n)) / (acf[0] / n)  # unbiased, 1 at lag 0
    lo, hi = max(2, int(min_lag_s / dt)), n // 2
    if hi <= lo + 2:
        raise ValueError("segment_demonstration: the recording is too short to find a period")
    import scipy.signal  # here, not at the top: its import costs more than many commands

    peaks, _ = scipy.signal.find_peaks(acf[lo:hi])
    if peaks.size == 0:
        raise ValueError("segment_demonstration: no periodicity found in the second half of the recording")
    peaks = peaks + lo
    best = acf[peaks].max()
    k = int(peaks[np.argmax(acf[peaks] >= 0.85 * best)])
    y0, y1, y2 = acf[k - 1], acf[k], acf[k + 1]
    denom = y0 - 2.0 * y1 + y2
    shift = 0.5 * (y0 - y2) / denom if denom != 0 else 0.0
    return (k + float(np.clip(shift, -0.5, 0.5))) * dt


def _refine_period(t: NDArray[np.float64], xy: NDArray[np.float64], period0: float, n_harmonics: int = 6) -> float:
    """Period (s) minimising the residual of a least-squares Fourier series (``n_harmonics``) of ``xy``.

    Grid search over +-2 % of ``period0`` (81 points), then 40 golden-section steps.
    """
    tc = t - t.mean()

    def residual(period: float) -> float:
        w = 2.0 * math.pi / period * tc[:, None] * np.arange(1, n_harmonics + 1)
        design = np.column_stack([np.ones_like(tc), np.cos(w), np.sin(w)])
        coef, *_ = np.linalg.lstsq(design, xy, rcond=None)
        return float(np.sum((xy - design @ coef) ** 2))

    grid = period0 * np.linspace(0.98, 1.02, 81)
    values = np.array([residual(p) for p in grid])
    i = int(np.clip(np.argmin(values), 1, grid.size - 2))
    lo, hi = grid[i - 1], grid[i + 1]
    for _ in range(40):  # golden-section search on the bracketing interval
        a = hi - 0.618034 * (hi - lo)
        b = lo + 0.618034 * (hi - lo)
        if residual(a) < residual(b):
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


def _periodic_template(
    t: NDArray[np.float64], state: NDArray[np.float64], period: float, dt: float
) -> NDArray[np.float64]:
    """Mean state per phase bin, shape (B, K), B = round(period / dt), folding t modulo the period."""
    n_bins = max(8, int(round(period / dt)))
    bins = np.floor(np.mod(t / period, 1.0) * n_bins).astype(int) % n_bins
    counts = np.bincount(bins, minlength=n_bins)
    if np.any(counts == 0):
        raise ValueError("segment_demonstration: the periodic part is too short to cover a whole period")
    template = np.stack([np.bincount(bins, weights=column, minlength=n_bins) for column in state.T], axis=1)
    return template / counts[:, None]


def _template_distance(
    t: NDArray[np.float64], state: NDArray[np.float64], template: NDArray[np.float64], period: float, slack: int
) -> NDArray[np.float64]:
    """d[i] = min over phase shifts |k| <= slack bins of ||state[i] - template[bin(t_i) + k]|| (m), shape (T,).

    The distance from a sample to the mean periodic pattern near its phase, tolerant of
    the small timing variation between periods.
    """
    n_bins = template.shape[0]
    bins = np.floor(np.mod(t / period, 1.0) * n_bins).astype(int) % n_bins
    best = np.full(t.size, np.inf)
    for k in range(-slack, slack + 1):
        np.minimum(best, np.linalg.norm(state - template[(bins + k) % n_bins], axis=1), out=best)
    return best


def _transient_end(
    t: NDArray[np.float64], state: NDArray[np.float64], reference: slice, dt: float, period: float,
    tolerance_factor: float, settle_factor: float,
) -> tuple[int, float]:
    """Start of the periodic part: see `segment_demonstration`, step 2.

    ``state`` is (T, K): positions and velocities / Omega (both in m); the pattern is
    the phase-binned mean of ``state[reference]``.  Returns the index and the tolerance (m).
    """
    lag = int(round(period / dt))
    template = _periodic_template(t[reference], state[reference], period, dt)
    distance = _template_distance(t, state, template, period, slack=max(1, int(round(0.05 * period / dt))))
    import scipy.ndimage  # here, not at the top

    distance = scipy.ndimage.median_filter(distance, size=max(3, int(0.1 * period / dt)) | 1, mode="nearest")
    extent = float(np.max(np.ptp(template, axis=0)))
    typical = float(np.median(distance[reference]))
    tolerance = max(tolerance_factor * typical, 0.005 * extent)
    # Exceedances within the next period; the first sample with none starts the periodic part.
    above = np.concatenate([[0], np.cumsum(distance > tolerance)])
    window = min(lag, distance.size)
    clear = above[window:] - above[: above.size - window] == 0
    candidates = np.flatnonzero(clear)
    if candidates.size == 0:
        raise ValueError("segment_demonstration: the trajectory does not settle into a repeating pattern")
    start = int(candidates[0])
    # The loose tolerance finds the settling robustly; the boundary itself is where the
    # deviation has decayed to the typical period-to-period variation.
    settled = np.flatnonzero(distance[start:] <= settle_factor * typical)
    if settled.size:
        start += int(settled[0])
    return start, tolerance


def segment_demonstration(
    t_s: ArrayLike,
    xy_m: ArrayLike,
    min_period_s: float = 0.3,
    tolerance_factor: float = 3.0,
    settle_factor: float = 1.5,
    smoothing_window_s: float = 0.11,
) -> Segmentation:
    """Find the period and the transient/periodic boundary of a demonstration from the data.

    1. Period: autocorrelation of the (Savitzky-Golay) velocity over the second half of
       the recording, which is assumed to be periodic, refined by a Fourier-series fit.
    2. Transient end: the phase-space state (position, velocity / Omega) is compared with
       the mean periodic pattern (phase-binned average of the second half, phase shifts
       of +-5 % allowed), giving a distance d(t) whose median over the second half is
       the typical period-to-period variation.  The first sample from which d stays
       within ``tolerance_factor`` x that (at least 0.5 % of the pattern extent) for a
       whole period locates the settling robustly; the boundary is the first sample
       from there on with d <= ``settle_factor`` x the typical variation.
    3. Period and pattern are re-estimated on the periodic part found, and step 2 repeated.

    Parameters
    ----------
    t_s : array, shape (T,)
        Uniform sample times (s).
    xy_m : array, shape (T, D)
        Positions (m).  The recording must end with >= 3 periods of the pattern,
        covering at least its second half.
    min_period_s : float
        Shortest period considered (s).
    tolerance_factor, settle_factor : float
        See step 2.
    smoothing_window_s : float
        Savitzky-Golay window for smoothing and velocity (s).

    Returns
    -------
    Segmentation
    """
    t, xy, dt = _check_uniform(t_s, xy_m)
    window = max(5, int(round(smoothing_window_s / dt)) | 1)
    import scipy.signal  # here, not at the top

    smooth = scipy.signal.savgol_filter(xy, window, 3, axis=0)
    velocity = scipy.signal.savgol_filter(xy, window, 3, deriv=1, delta=dt, axis=0)
    periodic = slice(t.size // 2, t.size)
    for refine in (False, True):
        period = _autocorrelation_period(velocity[periodic], dt, min_period_s)
        period = _refine_period(t[periodic], smooth[periodic], period)
        if 3 * period > (t.size - periodic.start) * dt + 1e-9 and not refine:
            raise ValueError(
                f"segment_demonstration: period {period:.3f} s: the second half of the recording must hold >= 3 periods"
            )
        state = np.hstack([smooth, velocity * (period / (2.0 * math.pi))])
        index, tolerance = _transient_end(t, state, periodic, dt, period, tolerance_factor, settle_factor)
        periodic = slice(index, t.size)
    return Segmentation(
        period_s=float(period), transient_end_s=float(t[index] - t[0]), transient_end_index=index,
        tolerance_m=float(tolerance),
    )


# ----------------------------------------------------------------------------- the stored segmentation


def segmentation_key(demo: Demonstration) -> str:
    """sha256 (hex) of what `segment_demonstration` with its defaults depends on.

    The `ALGORITHM` tag and the samples as little-endian float64 bytes (t_s, then xy_m).
    """
    digest = hashlib.sha256(ALGORITHM.encode())
    for array in (demo.t_s, demo.xy_m):
        digest.update(np.ascontiguousarray(array, dtype="<f8").tobytes())
    return digest.hexdigest()


def save_segmentation_record(demo: Demonstration, segmentation: Segmentation, path: str | Path) -> None:
    """Write ``segmentation`` of ``demo`` as JSON with its `segmentation_key`."""
    record = {"algorithm": ALGORITHM, "key": segmentation_key(demo), "segmentation": segmentation.to_dict()}
    Path(path).write_text(json.dumps(record, indent=2) + "\n")


@functools.cache
def _shipped_record() -> tuple[str, Segmentation] | None:
    """Key and segmentation of the shipped record, read once per process; None without one."""
    path = shipped_data_path(RECORD_FILE)
    if not path.exists():
        return None
    record = json.loads(path.read_text())
    return record["key"], Segmentation.from_dict(record["segmentation"], f"{path}: segmentation")


def segmentation_of(demo: Demonstration) -> Segmentation:
    """`segment_demonstration` of ``demo`` with its default settings, done once for the shipped data.

    The stored record (`RECORD_FILE`) is used when its key equals `segmentation_key`
    of ``demo`` (the shipped demonstration); any other demonstration is segmented.
    """
    stored = _shipped_record()
    if stored is not None and stored[0] == segmentation_key(demo):
        return stored[1]
    return segment_demonstration(demo.t_s, demo.xy_m)
