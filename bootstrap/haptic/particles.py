"""The particle distribution model of the medium, haptic-effect-inference eq. (1).

N particles on the surface, projected to world x-y (m).  A particle that the tool
absorbed, or that was skimmed off the surface, becomes inactive; it keeps its last
position.  Collect only moves particles.  Regions are axis-aligned boxes
``(x_min, y_min, x_max, y_max)`` in the world frame (m), boundaries included.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np


def points_in_region(positions_m: np.ndarray, region: Sequence[float]) -> np.ndarray:
    """(N,) bool: points (N, 2) inside the box ``(x_min, y_min, x_max, y_max)`` (m)."""
    x0, y0, x1, y1 = (float(v) for v in region)
    if not (x0 <= x1 and y0 <= y1):
        raise ValueError(f"region {tuple(region)}: expected (x_min, y_min, x_max, y_max) with min <= max")
    x, y = positions_m[:, 0], positions_m[:, 1]
    return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


@dataclass(frozen=True)
class ParticleSet:
    """Particles on the surface (eq. (1)).

    Attributes
    ----------
    positions : (N, 2) world x-y (m).
    active : (N,) bool; False once absorbed or skimmed off.

    The constructor stores read-only float/bool copies, so a set is never changed in
    place; effects return new sets.
    """

    positions: np.ndarray
    active: np.ndarray

    def __post_init__(self) -> None:
        positions = np.array(self.positions, dtype=float)
        if positions.size == 0:
            positions = positions.reshape(0, 2)
        active = np.array(self.active, dtype=bool).reshape(-1)
        if positions.ndim != 2 or positions.shape[1] != 2:
            raise ValueError(f"particle positions have shape {positions.shape}: expected (N, 2)")
        if active.shape != (len(positions),):
            raise ValueError(f"particle active flags have shape {active.shape}: expected ({len(positions)},)")
        if not np.isfinite(positions).all():
            raise ValueError("particle positions must be finite")
        positions.flags.writeable = False
        active.flags.writeable = False
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "active", active)

    @classmethod
    def uniform_box(cls, rng: np.random.Generator, n: int, box: Sequence[float]) -> ParticleSet:
        """``n`` active particles uniform over ``box`` = (x_min, y_min, x_max, y_max) (m)."""
        x0, y0, x1, y1 = (float(v) for v in box)
        positions = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
        return cls(positions, np.ones(n, dtype=bool))

    @classmethod
    def uniform_ellipse(
        cls, rng: np.random.Generator, n: int, centre: Sequence[float], radii: Sequence[float]
    ) -> ParticleSet:
        """``n`` active particles uniform over an axis-aligned ellipse (centre (2,), radii (2,), m)."""
        radius = np.sqrt(rng.uniform(0.0, 1.0, n))  # sqrt: uniform over the area, not the radius
        angle = rng.uniform(0.0, 2.0 * np.pi, n)
        positions = np.column_stack(
            [centre[0] + radii[0] * radius * np.cos(angle), centre[1] + radii[1] * radius * np.sin(angle)]
        )
        return cls(positions, np.ones(n, dtype=bool))

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def n_active(self) -> int:
        """Number of active particles."""
        return int(np.count_nonzero(self.active))

    def remaining_fraction(self) -> float:
        """Share of all particles still active (absorb, skim); 0 for an empty set."""
        return self.n_active / len(self) if len(self) else 0.0

    def inside(self, region: Sequence[float]) -> np.ndarray:
        """(N,) bool: particle inside ``region`` (active or not)."""
        return points_in_region(self.positions, region)

    def fraction_inside(self, region: Sequence[float]) -> float:
        """Share of all particles that are active and inside ``region``."""
        return float(np.count_nonzero(self.active & self.inside(region)) / len(self)) if len(self) else 0.0

    def fraction_outside(self, region: Sequence[float]) -> float:
        """Share of all particles that are active and outside ``region``.

        For collect, with the goal region: what is left to collect.
        """
        return float(np.count_nonzero(self.active & ~self.inside(region)) / len(self)) if len(self) else 0.0
