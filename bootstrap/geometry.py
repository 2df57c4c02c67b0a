"""Where a tool touches the table: footprints and the table's cell grid (world frame, m).

One owner of the footprint geometry: the ground-truth dirt field (`bootstrap.dirt`),
the haptic estimator (`bootstrap.haptic`) and the camera sensor's model of its own tool
all decide "under the tool" with `points_in_footprint`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

CELL_M = 0.002
"""Side (m) of the table's square cells: the dirt field's grid and the estimator's exposure grid."""

Region = tuple[float, float, float, float]
"""An axis-aligned rectangle of the table plane, (x_min, y_min, x_max, y_max), world frame (m)."""


class FootprintKind(StrEnum):
    """The outline of a contact footprint; ``str(FootprintKind.BOX) == "box"``."""

    BOX = "box"
    DISK = "disk"
    ANNULUS = "annulus"


@dataclass(frozen=True)
class Footprint:
    """Where the held object touches the table, world frame (m).

    ``kind`` is "box" (half extents along the object's own x, y axes), "disk"
    (outer radius) or "annulus" (outer and inner radius), as a `FootprintKind` or its
    name; ``yaw_rad`` is the object x axis's angle to the world x axis.
    """

    kind: FootprintKind
    centre_xy: tuple[float, float]
    yaw_rad: float
    half_x_m: float = 0.0
    half_y_m: float = 0.0
    radius_m: float = 0.0
    inner_radius_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", FootprintKind(self.kind))

    @property
    def area_m2(self) -> float:
        """Contact area (m^2)."""
        if self.kind is FootprintKind.BOX:
            return 4.0 * self.half_x_m * self.half_y_m
        return float(np.pi * (self.radius_m**2 - self.inner_radius_m**2))

    @property
    def reach_m(self) -> float:
        """Radius (m) of a circle around the centre that contains the footprint."""
        if self.kind is FootprintKind.BOX:
            return float(np.hypot(self.half_x_m, self.half_y_m))
        return self.radius_m


def points_in_footprint(footprint: Footprint, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Whether points (``x``, ``y``, world frame, m) lie under ``footprint``, boundary included.

    The one place that holds the footprint geometry.  ``x`` and ``y`` broadcast
    against each other (e.g. (N,) and (N,), or (1, nx) and (ny, 1)); the result has
    their broadcast shape.  Box: ``|u| <= half_x_m`` and ``|v| <= half_y_m`` in the
    object's frame (yawed by ``yaw_rad``); disk: ``r <= radius_m``; annulus:
    ``inner_radius_m <= r <= radius_m``.
    """
    dx = np.asarray(x, dtype=float) - footprint.centre_xy[0]
    dy = np.asarray(y, dtype=float) - footprint.centre_xy[1]
    if footprint.kind is FootprintKind.BOX:
        if footprint.yaw_rad == 0.0:  # callers that work in the object's frame skip the rotation
            u, v = dx, dy
        else:
            c, s = np.cos(footprint.yaw_rad), np.sin(footprint.yaw_rad)
            u = c * dx + s * dy
            v = -s * dx + c * dy
        return (np.abs(u) <= footprint.half_x_m) & (np.abs(v) <= footprint.half_y_m)
    r2 = dx * dx + dy * dy
    inside = r2 <= footprint.radius_m**2
    if footprint.kind is FootprintKind.ANNULUS:
        inside &= r2 >= footprint.inner_radius_m**2
    return inside


def footprint_mask(footprint: Footprint, cell_x: np.ndarray, cell_y: np.ndarray) -> np.ndarray:
    """Boolean mask of cells (cell centres ``cell_x`` (nx,), ``cell_y`` (ny,), m) under a footprint.

    Returns an array (ny, nx), rows along y.
    """
    return points_in_footprint(footprint, np.asarray(cell_x)[None, :], np.asarray(cell_y)[:, None])


def footprint_half_extents(footprint: Footprint) -> tuple[float, float]:
    """Half extents (m) of the footprint along world x and y."""
    if footprint.kind is FootprintKind.BOX:
        c, s = abs(math.cos(footprint.yaw_rad)), abs(math.sin(footprint.yaw_rad))
        return (c * footprint.half_x_m + s * footprint.half_y_m, s * footprint.half_x_m + c * footprint.half_y_m)
    return (footprint.radius_m, footprint.radius_m)
