"""Waypoints for a recovery motion from the particles left over (haptic-effect-inference Sec. V).

A Gaussian kernel density estimate (scikit-learn's `KernelDensity`) of the particles
that remain -- the active ones, or for collect the active ones outside the goal -- is
evaluated on a grid over them.  Every grid node climbs to its highest neighbour
(8-neighbourhood) until it reaches a local maximum: each maximum is a peak and the
nodes that climb to it its basin.  A peak's share is the share of remaining particles
in its basin; peaks with at least ``min_share`` are kept, ordered by share (the most
significant accumulations of left-over dirt first), at most ``n_max``, and each is
refined from its grid node to the density's exact mode by mean shift over the
particles (the fixed point of the Gaussian KDE's gradient ascent).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from sklearn.neighbors import KernelDensity

from bootstrap.haptic.particles import ParticleSet

GRID_NODES_MAX = 160
"""Grid nodes per axis at most (the spacing grows beyond it)."""
MEAN_SHIFT_STEPS = 30


def _climb(density: np.ndarray) -> np.ndarray:
    """Index (flat) of the local maximum every grid node (ny, nx) climbs to, (ny * nx,)."""
    ny, nx = density.shape
    padded = np.pad(density, 1, constant_values=-np.inf)
    rows, cols = np.mgrid[0:ny, 0:nx]
    best = np.arange(ny * nx).reshape(ny, nx)
    best_value = density.copy()
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            value = padded[1 + dr : 1 + dr + ny, 1 + dc : 1 + dc + nx]
            better = value > best_value
            best_value = np.where(better, value, best_value)
            best = np.where(better, (rows + dr) * nx + (cols + dc), best)
    parent = best.reshape(-1)
    while True:  # pointer jumping: ends in O(log path length) rounds
        grand = parent[parent]
        if np.array_equal(grand, parent):
            return parent
        parent = grand


def _mean_shift(start: np.ndarray, points: np.ndarray, bandwidth_m: float) -> np.ndarray:
    """Gaussian mean shift of the starting points (K, 2) over ``points`` (N, 2)."""
    modes = start.copy()
    for _ in range(MEAN_SHIFT_STEPS):
        d2 = ((modes[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
        weight = np.exp(-0.5 * d2 / bandwidth_m**2)
        total = weight.sum(axis=1, keepdims=True)
        modes = np.where(total > 0.0, weight @ points / np.maximum(total, 1e-300), modes)
    return modes


def recovery_waypoints(
    particles: ParticleSet,
    bandwidth_m: float = 0.02,
    n_max: int = 6,
    min_share: float = 0.05,
    goal: Sequence[float] | None = None,
) -> np.ndarray:
    """Waypoints (K, 2), world x-y (m), at the main density peaks of the remaining particles.

    Parameters
    ----------
    particles : the estimated particle set.
    bandwidth_m : Gaussian KDE bandwidth (m).
    n_max : at most this many waypoints.
    min_share : a peak needs at least this share of the remaining particles.
    goal : collect: (x_min, y_min, x_max, y_max) of the goal region (m); particles in
        it are done and left out.

    Returns
    -------
    (K, 2) array, K <= n_max, most significant first; (0, 2) when nothing remains.
    """
    if not bandwidth_m > 0.0 or n_max < 1 or not 0.0 <= min_share <= 1.0:
        raise ValueError(
            f"recovery_waypoints: bandwidth_m = {bandwidth_m}, n_max = {n_max}, min_share = {min_share}: "
            "need bandwidth_m > 0, n_max >= 1, 0 <= min_share <= 1"
        )
    remaining = particles.active if goal is None else particles.active & ~particles.inside(goal)
    points = particles.positions[remaining]
    if len(points) == 0:
        return np.empty((0, 2))
    low = points.min(axis=0) - 2.0 * bandwidth_m
    high = points.max(axis=0) + 2.0 * bandwidth_m
    spacing = max(bandwidth_m / 2.0, float((high - low).max()) / (GRID_NODES_MAX - 1))
    gx = np.arange(low[0], high[0] + spacing, spacing)
    gy = np.arange(low[1], high[1] + spacing, spacing)
    nodes = np.column_stack([np.repeat(gx[None, :], len(gy), 0).ravel(), np.repeat(gy[:, None], len(gx), 1).ravel()])
    kde = KernelDensity(kernel="gaussian", bandwidth=bandwidth_m, rtol=1e-4).fit(points)
    density = kde.score_samples(nodes).reshape(len(gy), len(gx))
    peak_of_node = _climb(density)
    # The node each particle falls on, hence its peak.
    col = np.clip(np.rint((points[:, 0] - gx[0]) / spacing).astype(int), 0, len(gx) - 1)
    row = np.clip(np.rint((points[:, 1] - gy[0]) / spacing).astype(int), 0, len(gy) - 1)
    peaks, counts = np.unique(peak_of_node[row * len(gx) + col], return_counts=True)
    share = counts / len(points)
    order = np.argsort(-share, kind="stable")
    keep = order[share[order] >= min_share][:n_max]
    if len(keep) == 0:
        return np.empty((0, 2))
    return _mean_shift(nodes[peaks[keep]], points, bandwidth_m)
