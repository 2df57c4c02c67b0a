"""The table-plane homography: B_i's outline to B_w, and B_w into a frame as B_i^t (Sec. IV-C).

``H_image_from_table`` (3, 3) maps table-plane points (x, y, 1) in metres to pixels
(u, v, 1), pixel centres at integer (u, v) (`bootstrap.perception.boxes`).  A homography
built for corner-origin pixels is off by half a pixel: that shifts B_w by half a
pixel's footprint and leaves d unchanged, because B_w is found and re-projected through
the same H.
"""

from __future__ import annotations

import cv2
import numpy as np

from bootstrap.perception.arrays import describe
from bootstrap.perception.boxes import WorldBox


def check_homography(h_image_from_table: np.ndarray) -> np.ndarray:
    """``H_image_from_table`` as a finite, non-singular (3, 3) float array; TypeError/ValueError otherwise."""
    if h_image_from_table is None:
        raise TypeError("H_image_from_table: None: expected a finite (3, 3) homography")
    h = np.asarray(h_image_from_table, dtype=float)
    if h.shape != (3, 3) or not np.all(np.isfinite(h)):
        raise ValueError(f"H_image_from_table: {describe(h_image_from_table)}: expected a finite (3, 3) homography")
    scale = np.abs(h).max()
    if scale == 0.0 or abs(np.linalg.det(h / scale)) < 1e-12:
        raise ValueError("H_image_from_table: singular matrix: the table plane does not map onto the image")
    return h


HORIZON_PROBLEM = "the corners lie on both sides of the camera's horizon"
"""Why points that `straddles_horizon` have no image (their projection would wrap through infinity)."""


def straddles_horizon(points: np.ndarray, h: np.ndarray) -> bool:
    """Whether points (N, 2) lie on both sides of the camera's horizon (w of h @ (x, y, 1) changes sign)."""
    w = points @ h[2, :2] + h[2, 2]
    return not (np.all(w > 0) or np.all(w < 0))


def transform_points(points: np.ndarray, h: np.ndarray, what: str) -> np.ndarray:
    """Points (N, 2) through homography h; ValueError if they straddle the horizon (`straddles_horizon`)."""
    if straddles_horizon(points, h):
        raise ValueError(f"{what}: {HORIZON_PROBLEM}")
    return cv2.perspectiveTransform(points.reshape(-1, 1, 2), h).reshape(-1, 2)


def outline_to_world(outline_px: np.ndarray, H_image_from_table: np.ndarray) -> WorldBox:
    """World box bounding a convex pixel outline (N, 2) through the table plane.

    The outline's points go through the inverse homography (`cv2.perspectiveTransform`)
    and the axis-aligned bounds of the result are taken; a homography maps a convex
    outline's interior onto the interior of the mapped outline, so the box bounds every
    table point inside it.
    """
    h = check_homography(H_image_from_table)
    points = np.asarray(outline_px, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3 or not np.all(np.isfinite(points)):
        raise ValueError(f"outline_px: {describe(outline_px)}: expected a finite (N >= 3, 2) array")
    world = transform_points(points, np.linalg.inv(h), "outline_to_world")
    low, high = world.min(axis=0), world.max(axis=0)
    return WorldBox(float(low[0]), float(low[1]), float(high[0]), float(high[1]))


def world_box_to_image(world_box: WorldBox, H_image_from_table: np.ndarray) -> np.ndarray:
    """B_w to B_i^t: the world box's corners projected into the current frame.

    Returns the quadrilateral (4, 2) float in pixel coordinates, corners in the order of
    `WorldBox.corners`.  Raises ValueError when the box straddles the camera's horizon.
    """
    h = check_homography(H_image_from_table)
    return transform_points(world_box.corners(), h, f"world_box_to_image({world_box})")
