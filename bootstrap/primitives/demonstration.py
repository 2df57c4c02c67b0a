"""Human wiping demonstrations: synthesis, automatic segmentation and the shipped file.

A demonstration is a planar trajectory (x_w(t), y_w(t)) in the table plane, positions
in metres relative to the centre of the wiping pattern, t = 0 at the start of the
movement (hand at rest).  It consists of a transient approach followed by a periodic
wiping pattern (Sec. IV-A of learn-to-wipe: "motion data representing human wiping
demonstrations gets segmented to identify the transient part and the periodic
pattern").  The segmentation here works from the data alone.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import scipy.ndimage
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from bootstrap.errors import BadInput
from bootstrap.primitives.dmp import LearnedDMP, learn_periodic_dmp

DEMONSTRATION_SEED = 2014
"""Seed of the shipped demonstration (`make_demonstration`)."""

SAMPLE_RATE_HZ = 100.0
CSV_COLUMNS = ("t_s", "x_m", "y_m")
_DATA_FILE = "demonstration.csv"


@dataclass(frozen=True, eq=False)
class Demonstration:
    """A planar wiping demonstration.

    Attributes
    ----------
    t_s : ndarray, shape (T,)
        Sample times (s), uniform, t = 0 at the start of the movement.
    xy_m : ndarray, shape (T, 2)
        Positions (x, y) in the table plane (m), relative to the pattern centre.
    true_period_s, true_transient_end_s : float or None
        Ground truth of a synthesised demonstration (mean period; end of the approach
        blend), None for recorded or loaded data.
    """

    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]
    true_period_s: float | None = None
    true_transient_end_s: float | None = None

    def __post_init__(self) -> None:
        t = np.array(self.t_s, dtype=float)
        xy = np.array(self.xy_m, dtype=float)
        if t.ndim != 1 or xy.shape != (t.size, 2):
            raise BadInput(f"Demonstration: t_s {t.shape} and xy_m {xy.shape}: need (T,) and (T, 2)")
        for array in (t, xy):
            array.flags.writeable = False
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "xy_m", xy)


@dataclass(frozen=True)
class Segmentation:
    """Transient / periodic split of a demonstration, found from the data.

    Attributes
    ----------
    period_s : float
        Period of the periodic part (s).
    transient_end_s : float
        Time (s) after which the trajectory repeats itself period after period.
    transient_end_index : int
        First sample of the periodic part.
    tolerance_m : float
        Repetition tolerance used (m): distance from x(t) to the trajectory one period later.
    """

    period_s: float
    transient_end_s: float
    transient_end_index: int
    tolerance_m: float


# ----------------------------------------------------------------------------- synthesis


def _rng(seed: int, purpose: str) -> np.random.Generator:
    """Generator for one purpose of one seed (SeedSequence keyed by the purpose)."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(zlib.crc32(purpose.encode()),)))


def _smooth_wobble(rng: np.random.Generator, t: NDArray[np.float64], std: float, band_hz: tuple[float, float],
                   n_terms: int = 4) -> NDArray[np.float64]:
    """Bounded slow random signal: a few sinusoids in ``band_hz`` with total standard deviation ``std``."""
    freqs = rng.uniform(*band_hz, size=n_terms)
    phases = rng.uniform(0.0, 2.0 * math.pi, size=n_terms)
    weights = rng.uniform(0.5, 1.0, size=n_terms)
    weights *= std * math.sqrt(2.0) / np.linalg.norm(weights)
    return (weights * np.sin(2.0 * math.pi * freqs * t[:, None] + phases)).sum(axis=1)


def generate_demonstration(seed: int, n_periods: int = 8) -> Demonstration:
    """Synthesise a human-like planar wiping demonstration.

    A figure-eight of about 12 cm x 8 cm (x: ~6 cm half extent at the fundamental,
    y: ~4 cm at twice the frequency, slightly rotated and skewed), period drawn in
    [1.9, 2.1] s, reached from rest at a start point 10-15 cm from the pattern centre
    by a minimum-jerk blend of 1.3-1.8 s, followed by ``n_periods`` periods.  Human
    variation: a bounded timing wobble (period-to-period changes of ~1-2 %, no
    cumulative drift), ~1.5 % slow amplitude variation, 0.3 mm white measurement noise.

    Parameters
    ----------
    seed : int
        Everything is drawn from `numpy.random.SeedSequence` children of this seed.
    n_periods : int
        Periods after the approach.

    Returns
    -------
    Demonstration
        Sampled at 100 Hz, with the ground truth filled in.
    """
    shape = _rng(seed, "shape")
    period = float(shape.uniform(1.9, 2.1))
    blend = float(shape.uniform(1.3, 1.8))
    start_distance = float(shape.uniform(0.10, 0.15))
    start_angle = float(shape.uniform(0.0, 2.0 * math.pi))
    half_x = float(shape.uniform(0.057, 0.063))
    half_y = float(shape.uniform(0.037, 0.043))
    skew = float(shape.uniform(-0.004, 0.004))
    tilt = float(shape.uniform(-0.1, 0.1))
    phase_offset = float(shape.uniform(0.0, 2.0 * math.pi))

    dt = 1.0 / SAMPLE_RATE_HZ
    t = dt * np.arange(int(round((blend + n_periods * period) / dt)) + 1)
    variation = _rng(seed, "variation")
    timing = _smooth_wobble(variation, t, std=0.008, band_hz=(0.08, 0.3))
    amp_x = 1.0 + _smooth_wobble(variation, t, std=0.015, band_hz=(0.05, 0.3))
    amp_y = 1.0 + _smooth_wobble(variation, t, std=0.015, band_hz=(0.05, 0.3))

    theta = 2.0 * math.pi * (t + timing) / period + phase_offset
    x = half_x * amp_x * np.sin(theta) + skew * np.sin(3.0 * theta)
    y = half_y * amp_y * np.sin(2.0 * theta)
    pattern = np.column_stack([x * math.cos(tilt) - y * math.sin(tilt), x * math.sin(tilt) + y * math.cos(tilt)])

    tau = np.clip(t / blend, 0.0, 1.0)
    s = (tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2))[:, None]
    start = start_distance * np.array([math.cos(start_angle), math.sin(start_angle)])
    xy = (1.0 - s) * start + s * pattern
    xy = xy + _rng(seed, "noise").normal(0.0, 0.0003, size=xy.shape)
    return Demonstration(t_s=t, xy_m=xy, true_period_s=period, true_transient_end_s=blend)


# ----------------------------------------------------------------------------- segmentation


def _check_uniform(t_s: ArrayLike, xy_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    t = np.asarray(t_s, dtype=float)
    xy = np.asarray(xy_m, dtype=float)
    if xy.ndim == 1:
        xy = xy[:, None]
    if t.ndim != 1 or xy.ndim != 2 or xy.shape[0] != t.size:
        raise BadInput(f"segment_demonstration: t_s {t.shape} and xy_m {xy.shape}: need (T,) and (T, D)")
    if t.size < 50 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
        raise BadInput("segment_demonstration: need at least 50 finite samples")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
        raise BadInput("segment_demonstration: t_s must be uniformly sampled (resample first)")
    return t, xy, dt


def _autocorrelation_period(velocity: NDArray[np.float64], dt: float, min_lag_s: float) -> float:
    """Period (s) from the normalised autocorrelation of a (T, D) velocity signal.

    Takes the shortest lag whose autocorrelation peak reaches 85 % of the highest peak
    (so a half-period echo of a figure-eight is not taken for the period, nor twice
    the period), refined by a parabola through the peak.
    """
    v = velocity - velocity.mean(axis=0)
    n = v.shape[0]
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(v, size, axis=0)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, size, axis=0)[:n].sum(axis=1)
    acf = acf / (n - np.arange(n)) / (acf[0] / n)  # unbiased, 1 at lag 0
    lo, hi = max(2, int(min_lag_s / dt)), n // 2
    if hi <= lo + 2:
        raise BadInput("segment_demonstration: the recording is too short to find a period")
    peaks, _ = scipy.signal.find_peaks(acf[lo:hi])
    if peaks.size == 0:
        raise BadInput("segment_demonstration: no periodicity found in the second half of the recording")
    peaks = peaks + lo
    best = acf[peaks].max()
    k = int(peaks[np.argmax(acf[peaks] >= 0.85 * best)])
    y0, y1, y2 = acf[k - 1], acf[k], acf[k + 1]
    denom = y0 - 2.0 * y1 + y2
    shift = 0.5 * (y0 - y2) / denom if denom != 0 else 0.0
    return (k + float(np.clip(shift, -0.5, 0.5))) * dt


def _refine_period(t: NDArray[np.float64], xy: NDArray[np.float64], period0: float, n_harmonics: int = 6) -> float:
    """Period (s) minimising the residual of a Fourier-series fit of the periodic part.

    Autocorrelation resolves the period to a sample; the DMP needs it to ~0.1 % so its
    phase does not drift against the demonstration over several periods.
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
        raise BadInput("segment_demonstration: the periodic part is too short to cover a whole period")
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
        raise BadInput("segment_demonstration: the trajectory does not settle into a repeating pattern")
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
    smooth = scipy.signal.savgol_filter(xy, window, 3, axis=0)
    velocity = scipy.signal.savgol_filter(xy, window, 3, deriv=1, delta=dt, axis=0)
    periodic = slice(t.size // 2, t.size)
    for refine in (False, True):
        period = _autocorrelation_period(velocity[periodic], dt, min_period_s)
        period = _refine_period(t[periodic], smooth[periodic], period)
        if 3 * period > (t.size - periodic.start) * dt + 1e-9 and not refine:
            raise BadInput(
                f"segment_demonstration: period {period:.3f} s: the second half of the recording must hold >= 3 periods"
            )
        state = np.hstack([smooth, velocity * (period / (2.0 * math.pi))])
        index, tolerance = _transient_end(t, state, periodic, dt, period, tolerance_factor, settle_factor)
        periodic = slice(index, t.size)
    return Segmentation(
        period_s=float(period), transient_end_s=float(t[index] - t[0]), transient_end_index=index,
        tolerance_m=float(tolerance),
    )


# ----------------------------------------------------------------------------- file and learning


def shipped_demonstration_path() -> Path:
    """Path of the shipped demonstration file, ``bootstrap/primitives/data/demonstration.csv``."""
    return Path(str(resources.files("bootstrap.primitives").joinpath("data", _DATA_FILE)))


def save_demonstration(demo: Demonstration, path: str | Path, comment: str = "") -> None:
    """Write ``demo`` as CSV with header ``t_s,x_m,y_m`` (optionally a leading ``# comment`` line)."""
    table = np.column_stack([demo.t_s, demo.xy_m])
    header = ",".join(CSV_COLUMNS)
    if comment:
        header = "# " + comment.replace("\n", " ") + "\n" + header
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt=["%.4f", "%.7f", "%.7f"])


def load_demonstration(path: str | Path | None = None) -> Demonstration:
    """Read a demonstration CSV (columns t_s, x_m, y_m); default: the shipped file.

    Lines starting with ``#`` are comments.  The ground-truth fields are None.
    """
    source = shipped_demonstration_path() if path is None else Path(path)
    try:
        lines = source.read_text().splitlines()
    except OSError as error:
        raise BadInput(f"{source}: cannot read demonstration: {error.strerror}") from error
    body = [line for line in lines if line.strip() and not line.lstrip().startswith("#")]
    if not body or tuple(c.strip() for c in body[0].split(",")) != CSV_COLUMNS:
        found = body[0] if body else "nothing"
        raise BadInput(f"{source}: header is {found!r}: must be {','.join(CSV_COLUMNS)}")
    try:
        table = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    except ValueError as error:
        raise BadInput(f"{source}: {error}") from error
    if table.shape[1] != 3 or table.shape[0] < 50:
        raise BadInput(f"{source}: {table.shape[0]} rows of {table.shape[1]} columns: need >= 50 rows of 3")
    return Demonstration(t_s=table[:, 0], xy_m=table[:, 1:])


def learn_from_demonstration(
    demo: Demonstration, segmentation: Segmentation | None = None, **parameter_overrides: Any
) -> LearnedDMP:
    """Segment (unless given) and learn the planar wiping DMP (x, y) of a demonstration.

    Parameters
    ----------
    demo : Demonstration
    segmentation : Segmentation, optional
        Default `segment_demonstration` of ``demo``.
    **parameter_overrides
        `DMPParameters` fields other than period / eta (e.g. n_periodic).

    Returns
    -------
    LearnedDMP
        Two dimensions ("x", "y"), anchors = means of the periodic part, on the
        demonstration's clock (t = 0 at its start).
    """
    seg = segment_demonstration(demo.t_s, demo.xy_m) if segmentation is None else segmentation
    return learn_periodic_dmp(
        demo.t_s - demo.t_s[0], demo.xy_m, seg.period_s, seg.transient_end_s, **parameter_overrides
    )
