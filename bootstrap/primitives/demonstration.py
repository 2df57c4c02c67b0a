"""Human wiping demonstrations: the record, its synthesis and the shipped file.

A demonstration is a planar trajectory (x_w(t), y_w(t)) in the table plane, positions
in metres relative to the centre of the wiping pattern, t = 0 at the start of the
movement (hand at rest): a transient approach followed by a periodic wiping pattern
(Sec. IV-A of learn-to-wipe).  `bootstrap.primitives.segmentation` splits the two.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray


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
            raise ValueError(f"Demonstration: t_s {t.shape} and xy_m {xy.shape}: need (T,) and (T, 2)")
        for array in (t, xy):
            array.flags.writeable = False
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "xy_m", xy)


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


def shipped_data_path(name: str) -> Path:
    """Path of the shipped data file ``bootstrap/primitives/data/<name>``."""
    return Path(str(resources.files("bootstrap.primitives").joinpath("data", name)))


def shipped_demonstration_path() -> Path:
    """Path of the shipped demonstration file, ``bootstrap/primitives/data/demonstration.csv``."""
    return shipped_data_path(_DATA_FILE)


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
    lines = source.read_text().splitlines()
    body = [line for line in lines if line.strip() and not line.lstrip().startswith("#")]
    if not body or tuple(c.strip() for c in body[0].split(",")) != CSV_COLUMNS:
        found = body[0] if body else "nothing"
        raise ValueError(f"{source}: header is {found!r}: must be {','.join(CSV_COLUMNS)}")
    try:
        table = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    except ValueError as error:
        raise ValueError(f"{source}: {error}") from error
    if table.shape[1] != 3 or table.shape[0] < 50:
        raise ValueError(f"{source}: {table.shape[0]} rows of {table.shape[1]} columns: need >= 50 rows of 3")
    return Demonstration(t_s=table[:, 0], xy_m=table[:, 1:])

