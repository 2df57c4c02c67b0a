"""Dirt pixels of an image (HSV thresholding, Sec. IV-C) and the largest blob: its box B_i and outline."""

from __future__ import annotations

import cv2
import numpy as np

from bootstrap.perception.arrays import FrameBuffers, describe, mask_u8
from bootstrap.perception.boxes import PixelBox
from bootstrap.perception.colours import HSV_CONVERSION, DirtColour

MIN_BLOB_AREA_PX = 20
"""Blobs smaller than this (pixels) are specks, not the dirt patch."""


def segment_dirt(
    image_rgb: np.ndarray, thresholds: DirtColour = DirtColour(), buffers: FrameBuffers | None = None
) -> np.ndarray:
    """Dirt mask of an RGB image: HSV thresholding of the pink sand (Sec. IV-C).

    Parameters
    ----------
    image_rgb : (H, W, 3) uint8, RGB order.
    thresholds : the HSV box of the dirt (`DirtColour`).
    buffers : scratch memory reused across calls; then the mask is a view into it.

    Returns
    -------
    (H, W) bool, True where the pixel shows dirt.
    """
    if not isinstance(image_rgb, np.ndarray) or image_rgb.dtype != np.uint8:
        raise TypeError(f"image_rgb: {describe(image_rgb)}: expected an (H, W, 3) uint8 RGB array")
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3 or image_rgb.size == 0:
        raise ValueError(f"image_rgb: {describe(image_rgb)}: expected an (H, W, 3) uint8 RGB array")
    buffers = buffers or FrameBuffers()
    height, width = image_rgb.shape[:2]
    hsv = cv2.cvtColor(image_rgb, HSV_CONVERSION, dst=buffers.get("hsv", (height, width, 3)))
    mask = buffers.get("mask", (height, width))
    ranges = thresholds.hsv_ranges
    mask = cv2.inRange(hsv, ranges[0][0], ranges[0][1], dst=mask)
    if len(ranges) == 2:
        other = cv2.inRange(hsv, ranges[1][0], ranges[1][1], dst=buffers.get("mask_wrap", (height, width)))
        mask = cv2.bitwise_or(mask, other, dst=mask)
    # 255 -> 1, so that the uint8 buffer is a valid bool array without a copy.
    mask = cv2.min(mask, 1, dst=mask)
    return mask.view(bool)


def _largest_blob(mask: np.ndarray, min_area_px: int) -> tuple[np.ndarray, int, PixelBox] | None:
    """(labels (H, W) int32, label of the largest blob, its box) or None without a blob."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask_u8(mask, "mask"), connectivity=8)
    if count <= 1:
        return None
    areas = stats[1:, cv2.CC_STAT_AREA]
    best = int(np.argmax(areas))
    if areas[best] < min_area_px:
        return None
    x, y, w, h = (int(v) for v in stats[1 + best, : cv2.CC_STAT_AREA])
    return labels, 1 + best, PixelBox(x, y, x + w, y + h)


def largest_blob_box(mask: np.ndarray, min_area_px: int = MIN_BLOB_AREA_PX) -> PixelBox | None:
    """Bounding box B_i of the largest 8-connected blob of a dirt mask; None without dirt.

    ``mask`` is (H, W) bool (or uint8, nonzero = dirt).  Blobs smaller than
    ``min_area_px`` pixels are specks and never chosen.  Ties go to the lower label.
    """
    blob = _largest_blob(mask, min_area_px)
    return None if blob is None else blob[2]


def largest_blob_outline(mask: np.ndarray, min_area_px: int = MIN_BLOB_AREA_PX) -> np.ndarray | None:
    """Convex outline (N, 2) of the largest blob's pixels, pixel coordinates; None without dirt.

    The convex hull of the corners of the blob's boundary pixels, so it encloses every
    pixel of the blob exactly as `PixelBox.outline` encloses the box.
    """
    blob = _largest_blob(mask, min_area_px)
    if blob is None:
        return None
    labels, label, box = blob
    window = (labels[box.y_min : box.y_max, box.x_min : box.x_max] == label).astype(np.uint8)
    contours, _ = cv2.findContours(window, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    centres = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(float) + (box.x_min, box.y_min)
    corners = (centres[:, None, :] + np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])).reshape(-1, 2)
    return cv2.convexHull(corners.astype(np.float32)).reshape(-1, 2).astype(float)
