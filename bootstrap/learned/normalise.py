"""Scaling of the sensorimotor data to [-0.9, 0.9] (paper Sec. V-A), with the ranges stored.

Each channel c maps linearly from its range [low_c, high_c] to [-0.9, 0.9].  The ranges
come from the training data: per joint its minimum and maximum (widened by
`JOINT_MARGIN_RAD` so that the generated angles need not saturate tanh at the extremes);
one range [0, max] shared by the 12 taxels (a shared scale keeps which taxel pressed
harder); per image feature its minimum and maximum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LIMIT: float = 0.9
JOINT_MARGIN_RAD: float = 0.05


@dataclass(frozen=True)
class Ranges:
    """Per-channel ranges (D,) of one modality."""

    low: np.ndarray
    high: np.ndarray

    def scale(self, values: np.ndarray) -> np.ndarray:
        """Values (..., D) in their units to [-0.9, 0.9]."""
        return -LIMIT + 2 * LIMIT * (np.asarray(values) - self.low) / (self.high - self.low)

    def unscale(self, values: np.ndarray) -> np.ndarray:
        """Scaled values (..., D) back to their units."""
        return self.low + (np.asarray(values) + LIMIT) / (2 * LIMIT) * (self.high - self.low)

    def to_dict(self) -> dict:
        return {"low": self.low.tolist(), "high": self.high.tolist()}

    @classmethod
    def from_dict(cls, data: dict) -> "Ranges":
        return cls(np.asarray(data["low"], float), np.asarray(data["high"], float))


def joint_ranges(joints: np.ndarray) -> Ranges:
    """Per joint, from training joint angles (..., 7)."""
    flat = np.asarray(joints).reshape(-1, joints.shape[-1])
    return Ranges(flat.min(axis=0) - JOINT_MARGIN_RAD, flat.max(axis=0) + JOINT_MARGIN_RAD)


def tactile_ranges(tactile: np.ndarray) -> Ranges:
    """One range [0, max] for every taxel, from training readings (..., 12)."""
    width = tactile.shape[-1]
    top = max(float(np.max(tactile)), 1e-6)
    return Ranges(np.zeros(width), np.full(width, top))


def feature_ranges(features: np.ndarray) -> Ranges:
    """Per image feature, from the training frames' features (..., 15)."""
    flat = np.asarray(features).reshape(-1, features.shape[-1])
    low, high = flat.min(axis=0), flat.max(axis=0)
    return Ranges(low, np.maximum(high, low + 1e-6))
