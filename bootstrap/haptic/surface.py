"""The wiped surface from the telemetry, and which samples touched it.

haptic-effect-inference Sec. IV, eqs. (4)-(5), and the disturbance detection of Sec. V.

* Eq. (4): the high-confidence samples, 0.9 <= f'_n <= 1.0.
* Eq. (5): a RANSAC plane fit (scikit-learn's `RANSACRegressor`) of their TCP
  positions, z = a x + b y + c, residual threshold eps.
* Labels: a sample is in CONTACT when it lies no more than eps above the plane
  (perpendicular distance; any depth below it, since a compliant tool's TCP, the
  undeformed bottom face seen through the grasp, sinks below the surface as it is
  pressed harder) *and* presses with at least the contact model's ``f_contact_n``: the paper
  takes every sample inside the plane's box as in contact, but a tool hovering a few
  millimetres above the surface with no force touches nothing.  A sample with that force
  but above the plane is REJECTED: the tool pressed against something that is not the
  surface, e.g. a human pushing the arm away (Sec. V; the saturated controller makes
  its force look like good contact).  The rest is NO_CONTACT, and samples with missing
  or non-finite data are INVALID.  Without a plane (fewer than 3 high-confidence
  samples, or no consensus) no sample is in contact.

Normal force: before the plane is known it is ``-f_z`` (world z up, pressing reads
``f_z < 0``); once it is known, the force along the plane's upward normal, which is the
same on a level table and the right one on an inclined surface.
"""

from __future__ import annotations

import warnings
from enum import IntEnum
from typing import NamedTuple

import numpy as np
import sklearn
from sklearn.linear_model import LinearRegression, RANSACRegressor

from bootstrap.haptic.contact_model import HIGH_CONFIDENCE_BAND

MIN_PLANE_SAMPLES = 3
RANSAC_MAX_TRIALS = 100


class SampleLabel(IntEnum):
    """What one telemetry sample was (values stored in `HapticEstimate.labels`)."""

    NO_CONTACT = 0
    CONTACT = 1
    REJECTED = 2
    INVALID = 3


class Plane(NamedTuple):
    """The surface z = a x + b y + c, world frame (m)."""

    a: float
    b: float
    c: float

    @property
    def normal(self) -> np.ndarray:
        """Upward unit normal (3,)."""
        n = np.array([-self.a, -self.b, 1.0])
        return n / np.linalg.norm(n)

    def height_m(self, points_m: np.ndarray) -> np.ndarray:
        """Signed perpendicular distance (m) of points (T, 3) above the plane (negative below), (T,)."""
        points_m = np.asarray(points_m, dtype=float)
        residual = points_m[:, 2] - (self.a * points_m[:, 0] + self.b * points_m[:, 1] + self.c)
        return residual / np.sqrt(self.a**2 + self.b**2 + 1.0)

    def distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Perpendicular distance (m) of points (T, 3) to the plane, (T,)."""
        return np.abs(self.height_m(points_m))


def normal_force_n(force_n: np.ndarray, plane: Plane | None = None) -> np.ndarray:
    """Normal contact force (T,) (N, > 0 when pressing) from wrist forces (T, 3), world frame.

    ``-f_z`` without a plane, else minus the force along the plane's upward normal.
    """
    force_n = np.asarray(force_n, dtype=float)
    if plane is None:
        return -force_n[:, 2]
    return -(force_n @ plane.normal)


def high_confidence(f_prime: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Eq. (4): (T,) bool, valid samples with 0.9 <= f'_n <= 1.0."""
    low, high = HIGH_CONFIDENCE_BAND
    return valid & (f_prime >= low) & (f_prime <= high)


def fit_plane(points_m: np.ndarray, eps_m: float, seed: int) -> Plane | None:
    """Eq. (5): RANSAC plane z = a x + b y + c through TCP positions (K, 3), world frame (m).

    ``eps_m`` is RANSAC's residual threshold (vertical residual, m); ``seed`` its
    random state.  Returns None for fewer than 3 points or when no consensus is found
    (e.g. all points on one line and far from any plane through it).  A line of points
    gives the least-norm plane through it (level across the line).
    """
    points_m = np.asarray(points_m, dtype=float)
    if len(points_m) < MIN_PLANE_SAMPLES:
        return None
    ransac = RANSACRegressor(
        LinearRegression(),
        min_samples=MIN_PLANE_SAMPLES,
        residual_threshold=eps_m,
        max_trials=RANSAC_MAX_TRIALS,
        random_state=seed,
    )
    # The points are finite and the parameters fixed: skip scikit-learn's checks of them,
    # a fixed cost of several ms per call that dominates a short record.
    with warnings.catch_warnings(), sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        # Degenerate samples (collinear, repeated points) only make RANSAC warn.
        warnings.simplefilter("ignore")
        try:
            ransac.fit(points_m[:, :2], points_m[:, 2])
        except ValueError:
            return None
    a, b = (float(v) for v in ransac.estimator_.coef_)
    return Plane(a, b, float(ransac.estimator_.intercept_))


class PressedSurface(NamedTuple):
    """Where a compliant tool's TCP sits when it presses the surface with normal force f_n.

    z = plane(x, y) - compliance_m_n * (f_n - f_norm_n): the eq. (5) plane holds the
    TCP at the nominal force; ``compliance_m_n`` (m/N, >= 0) is how far the TCP (the
    undeformed bottom face, seen through the grasp) sinks per newton beyond it.
    """

    plane: Plane
    compliance_m_n: float
    f_norm_n: float

    def height_m(self, points_m: np.ndarray, normal_n: np.ndarray) -> np.ndarray:
        """Height (m) of TCP points (T, 3) above where their force (T,) would put them, (T,)."""
        return self.plane.height_m(points_m) + self.compliance_m_n * (np.asarray(normal_n, dtype=float) - self.f_norm_n)


MIN_PRESSED_SAMPLES = 12
"""Fewer pressing samples than this: no compliance fit, the plane alone decides."""


def fit_pressed_surface(
    tcp_m: np.ndarray, normal_n: np.ndarray, pressing: np.ndarray, plane: Plane, f_norm_n: float, eps_m: float, seed: int
) -> PressedSurface | None:
    """The tool's compliance: RANSAC fit of the TCP height above the plane against the force.

    Eq. (5) fits the plane to the high-confidence samples, whose forces lie within 10 %
    of f0.  A soft tool (the towel, the toilet-paper roll: 40 mm at 25 N) sinks by
    centimetres more or less at other forces, so the plane alone would call a light
    touch a disturbance.  Over every pressing sample, the height above the plane is fit
    as -k (f_n - f_norm) (no intercept: the plane anchors it), residual threshold eps;
    a push lifting the tool while the force stays high remains an outlier, centimetres
    above the fit.  Returns None with too few samples or a fit whose TCP rises with force.
    """
    index = np.flatnonzero(pressing)
    if len(index) < MIN_PRESSED_SAMPLES:
        return None
    excess = (normal_n[index] - f_norm_n).reshape(-1, 1)
    if np.ptp(excess) <= 0.0:
        return None
    ransac = RANSACRegressor(
        LinearRegression(fit_intercept=False), min_samples=2, residual_threshold=eps_m,
        max_trials=RANSAC_MAX_TRIALS, random_state=seed,
    )
    with warnings.catch_warnings(), sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        warnings.simplefilter("ignore")
        try:
            ransac.fit(excess, plane.height_m(tcp_m[index]))
        except ValueError:
            return None
    slope = float(ransac.estimator_.coef_[0])
    if slope > 0.0:
        return None
    return PressedSurface(plane, -slope, f_norm_n)


def label_samples(
    tcp_m: np.ndarray,
    normal_n: np.ndarray,
    valid: np.ndarray,
    plane: Plane | None,
    eps_m: float,
    f_contact_n: float,
    pressed: PressedSurface | None = None,
) -> np.ndarray:
    """(T,) int8 `SampleLabel` of every sample (see the module docstring).

    ``tcp_m`` (T, 3) m, ``normal_n`` (T,) N, ``valid`` (T,) bool; invalid rows may
    hold anything, they are not read.  With ``pressed`` (`fit_pressed_surface`) a
    pressing sample is on the surface when it is no more than eps above where its
    force puts the tool; else when it is no more than eps above the plane.
    """
    labels = np.full(len(valid), SampleLabel.NO_CONTACT, dtype=np.int8)
    pressing = valid & (np.where(valid, normal_n, 0.0) >= f_contact_n)
    on_plane = np.zeros(len(valid), dtype=bool)
    if plane is not None and pressed is not None:
        on_plane[valid] = pressed.height_m(tcp_m[valid], normal_n[valid]) <= eps_m
    elif plane is not None:
        # A compliant tool's TCP (the undeformed bottom face, through the grasp) sinks
        # below the surface as it is pressed harder; only rising above the surface
        # while pushing means the force comes from something else.
        on_plane[valid] = plane.height_m(tcp_m[valid]) <= eps_m
    labels[pressing & on_plane] = SampleLabel.CONTACT
    labels[pressing & ~on_plane] = SampleLabel.REJECTED
    labels[~valid] = SampleLabel.INVALID
    return labels
