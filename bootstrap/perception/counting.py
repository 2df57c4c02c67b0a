"""Eq. (20): the dirt level d, dirt pixels inside the projected box B_i^t over its pixels.

A pixel belongs to the quadrilateral B_i^t when its centre lies inside; the quad is
rasterised with `cv2.fillConvexPoly` inside its bounding window only.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from bootstrap.perception.arrays import FrameBuffers, describe, mask_u8

_FILL_SHIFT = 8  # fractional bits of the fillConvexPoly vertices (1/256 px)


def inset_polygon(quad: np.ndarray, distance_px: float) -> np.ndarray:
    """Convex polygon (N, 2) with every edge moved ``distance_px`` inward; (0, 2) if none is left.

    `cv2.fillConvexPoly` fills the pixels whose centres lie within about half a pixel
    of the polygon (it rounds the span ends), so rasterising the half-pixel inset fills
    the pixels whose centres lie inside the quad: an outline [x0 - 0.5, x1 - 0.5] fills
    exactly the columns x0 .. x1 - 1.  Where an edge is shorter than the inset, the inset
    is the quad clipped by its edges' shifted half-planes (Sutherland-Hodgman), so the
    edge drops out instead of turning the polygon inside out.
    """
    # Plain floats: for four points numpy's per-call overhead costs more than the arithmetic.
    points = [(float(x), float(y)) for x, y in quad]
    points = [p for i, p in enumerate(points) if math.dist(p, points[i - 1]) > 1e-9] or points[:1]
    n = len(points)
    if n < 3:
        return np.empty((0, 2))
    edges = [(points[(i + 1) % n][0] - points[i][0], points[(i + 1) % n][1] - points[i][1]) for i in range(n)]
    cross = [edges[i][0] * edges[(i + 1) % n][1] - edges[i][1] * edges[(i + 1) % n][0] for i in range(n)]
    if not (all(c >= 0 for c in cross) or all(c <= 0 for c in cross)) or not any(cross):
        raise ValueError(f"quad_polygon_px {np.asarray(quad).tolist()}: not a convex quadrilateral")
    orientation = 1.0 if sum(cross) > 0 else -1.0
    # Inward unit normal and offset of each edge's shifted line: n . p = offset.
    lines = []
    for (ex, ey), (px, py) in zip(edges, points):
        length = math.hypot(ex, ey)
        nx, ny = -orientation * ey / length, orientation * ex / length
        lines.append((nx, ny, nx * px + ny * py + distance_px))
    # Fast path: vertex i of the inset is where the shifted edges i - 1 and i meet.
    inset = []
    for i in range(n):
        (ax, ay, ac), (bx, by, bc) = lines[i - 1], lines[i]
        det = ax * by - ay * bx
        if abs(det) < 1e-12:
            break
        inset.append(((ac * by - bc * ay) / det, (ax * bc - bx * ac) / det))
    else:
        # Valid unless an edge shorter than the inset turned around.
        turned = (
            (inset[(i + 1) % n][0] - inset[i][0]) * edges[i][0] + (inset[(i + 1) % n][1] - inset[i][1]) * edges[i][1]
            <= 0
            for i in range(n)
        )
        if not any(turned):
            return np.array(inset)
    polygon = points
    for nx, ny, offset in lines:
        clipped = []
        for j, b in enumerate(polygon):
            a = polygon[j - 1]
            da = nx * a[0] + ny * a[1] - offset
            db = nx * b[0] + ny * b[1] - offset
            if (da >= 0) != (db >= 0):
                t = da / (da - db)
                clipped.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
            if db >= 0:
                clipped.append(b)
        polygon = clipped
        if not polygon:
            return np.empty((0, 2))
    return np.array(polygon)


def raster_window(inset: np.ndarray, width: int, height: int) -> tuple[int, int, int, int] | None:
    """Pixel rectangle (x0, y0, x1, y1), ends exclusive, that holds the rasterised inset."""
    if len(inset) == 0:
        return None
    x0 = max(0, int(math.floor(inset[:, 0].min())))
    y0 = max(0, int(math.floor(inset[:, 1].min())))
    x1 = min(width, int(math.ceil(inset[:, 0].max())) + 1)
    y1 = min(height, int(math.ceil(inset[:, 1].max())) + 1)
    if x0 >= x1 or y0 >= y1:
        return None
    return x0, y0, x1, y1


def polygon_mask(inset: np.ndarray, window: tuple[int, int, int, int], buffers: FrameBuffers) -> np.ndarray:
    """uint8 mask (window-sized, 1 inside) of the inset polygon (N, 2), image pixel coordinates.

    The pixels whose centres lie within about half a pixel of the polygon are filled
    (`cv2.fillConvexPoly`, vertices at 1/256 px), so the half-pixel `inset_polygon` of
    a quad fills the pixels whose centres lie inside the quad.
    """
    x0, y0, x1, y1 = window
    region = buffers.get("polygon", (y1 - y0, x1 - x0))
    region.fill(0)
    points = np.rint((inset - (x0, y0)) * (1 << _FILL_SHIFT)).astype(np.int32)
    cv2.fillConvexPoly(region, points, 1, lineType=cv2.LINE_8, shift=_FILL_SHIFT)
    return region


def count_in_region(mask_window_u8: np.ndarray, region: np.ndarray, buffers: FrameBuffers) -> tuple[int, int]:
    """(dirt pixels, region pixels): nonzero pixels of ``region`` and of ``region & mask``, same-sized uint8."""
    box_px = cv2.countNonZero(region)
    dirt = cv2.bitwise_and(region, mask_window_u8, dst=buffers.get("dirt_in_region", region.shape))
    return cv2.countNonZero(dirt), box_px


def polygon_area(quad: np.ndarray) -> float:
    """Shoelace area (pixels^2) of a polygon (N, 2)."""
    points = quad.tolist()
    return 0.5 * abs(sum(a[0] * b[1] - a[1] * b[0] for a, b in zip(points, points[1:] + points[:1])))


def dirt_pixels_in_quad(
    mask: np.ndarray, quad_polygon_px: np.ndarray, buffers: FrameBuffers | None = None
) -> tuple[int, int]:
    """(dirt pixels, box pixels) of the quad B_i^t on ``mask`` (H, W), within the image.

    The quad (4, 2) (pixel coordinates, convex, either orientation) is rasterised with
    `cv2.fillConvexPoly` into a reusable buffer restricted to its bounding rectangle;
    a pixel belongs to it when its centre lies inside.  Parts outside the image count
    in neither number.
    """
    dirt_u8 = mask_u8(mask, "mask")
    quad = np.asarray(quad_polygon_px, dtype=float)
    if quad.shape != (4, 2) or not np.all(np.isfinite(quad)):
        raise ValueError(f"quad_polygon_px: {describe(quad_polygon_px)}: expected a finite (4, 2) array")
    height, width = dirt_u8.shape
    inset = inset_polygon(quad, 0.5)
    window = raster_window(inset, width, height)
    if window is None:
        return 0, 0
    buffers = buffers or FrameBuffers()
    x0, y0, x1, y1 = window
    return count_in_region(dirt_u8[y0:y1, x0:x1], polygon_mask(inset, window, buffers), buffers)


def dirt_level(mask: np.ndarray, quad_polygon_px: np.ndarray, buffers: FrameBuffers | None = None) -> float:
    """Dirt level d of eq. (20): dirt pixels inside the projected box over its area in pixels.

    Parameters
    ----------
    mask : (H, W) bool dirt mask (`segment_dirt`).
    quad_polygon_px : (4, 2) float, the box B_i^t in pixel coordinates (`world_box_to_image`).
    buffers : scratch memory reused across calls.

    Returns
    -------
    d in [0, 1].  The area counts the box's pixels inside the image.

    Raises
    ------
    ValueError
        When the quad covers no pixel of the image.
    """
    dirt_px, box_px = dirt_pixels_in_quad(mask, quad_polygon_px, buffers)
    if box_px == 0:
        corners = np.asarray(quad_polygon_px).tolist()
        raise ValueError(f"quad_polygon_px {corners}: covers no pixel of the {np.shape(mask)} image")
    return dirt_px / box_px
