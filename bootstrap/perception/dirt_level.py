"""Dirt-level perception skill, learn-to-wipe Sec. IV-C (eqs. 20-21) and the stopping rule eq. (1).

Pure image code over numpy arrays (OpenCV for the pixel work), no simulator: the head
camera hands over an RGB image and the homography ``H_image_from_table`` (3, 3) that maps
table-plane points (x, y, 1) in metres to pixels (u, v, 1).

Pipeline, as in the paper:

1. `segment_dirt`: HSV colour segmentation of the pink sand (`DirtColour`).
2. `largest_blob_box`: the largest connected blob and its bounding box B_i (`PixelBox`).
3. `outline_to_world`: the blob's outline (`largest_blob_outline`) through the table
   plane to the world box B_w (`WorldBox`), once; `world_box_to_image`: B_w back into
   every later frame as a quadrilateral B_i^t.
4. `dirt_level`: eq. (20), dirt pixels inside B_i^t over its area in pixels.
5. `DirtLevelMonitor`: per frame value d_i(t), the period value d_max,i of eq. (21)
   (the maximum over the period's readings, so a hand occluding the sand does not read
   as "clean"), and the convergence test |d_i - d_(i-1)| <= d_eps of eq. (1).

Self-occlusion.  During wiping the robot's own hand, held object and forearm hide about
60 % of the box from the head camera at any instant, and the hidden part is exactly
where the dirt is being removed.  Given the robot's visibility mask (its body model),
the monitor keeps a surface memory of every box pixel (the state last seen).
Given also how far the robot's tool has slid over each pixel (its own motion, from the
caller), a hidden pixel last seen dirty counts as still dirty with the probability that
uncovered pixels with the same sliding while hidden were still dirty (`SurvivalCurve`,
a non-increasing curve fitted to every pixel the hand has uncovered); a pixel hidden
without sliding (the forearm above it) keeps its state.  Only pixels and the robot's own
body and motion enter the estimate; the dirt field is never read.

Pixel coordinates are OpenCV's: u to the right, v down, and the centre of pixel
(column u, row v) is the point (u, v), so pixel (u, v) covers [u - 0.5, u + 0.5] x
[v - 0.5, v + 0.5].  This is the convention of `cv2.warpPerspective` and
`cv2.perspectiveTransform`; a homography built for corner-origin pixels (centre of pixel
(u, v) at (u + 0.5, v + 0.5)) is off by half a pixel, which shifts B_w by half a pixel's
footprint and leaves d unchanged, because B_w is found and re-projected through the same H.

Colour model (how the simulator paints the sand, and how thresholds are derived): a spot
with dirt mass alpha in [0, 1] shows pixel = (1 - alpha) * table + alpha * pink.  A pixel
counts as dirt iff alpha > 0.4, the same visibility threshold as the ground-truth field
(`bootstrap.dirt.field.VISIBLE_MASS`), so camera and truth measure the same quantity.

Wiring to a camera: pass the RGB (or RGBA) frame and the 3x3 homography from table-plane
metres to pixels.  The thresholds depend on the table colour *as rendered*: where the
renderer's lighting changes the table's colour and the sand is painted unlit on top,
derive them once from the median colour of the table's pixels in a clean frame,
``derive_dirt_colour(rendered_table_rgb, sand_rgb, 0.4)``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Sequence

import cv2
from sklearn.isotonic import IsotonicRegression
import numpy as np


PINK_SAND_RGB = (230, 120, 170)
"""Colour of the pink sand at full mass (alpha = 1)."""
WOOD_TABLE_RGB = (158, 115, 77)
"""The wood table top, the world's rgba (0.62, 0.45, 0.30) in 8 bits."""
GLASS_TABLE_RGB = (191, 217, 230)
"""The glass table top, the world's rgba (0.75, 0.85, 0.90) in 8 bits."""
ALPHA_THRESHOLD = 0.4
"""A spot counts as dirt iff its dirt mass alpha exceeds this (= bootstrap.dirt.field.VISIBLE_MASS)."""

MIN_BLOB_AREA_PX = 20
"""Blobs smaller than this (pixels) are specks, not the dirt patch."""
HUE_MARGIN = 12
"""Hue units (of 256) the dirt interval reaches beyond the pure dirt hue, for noise."""
SATURATION_FRACTION = 0.5
"""saturation_min is this share of the least saturated dirt colour (alpha > threshold)."""
DARKEST_SHADE = 0.4
"""value_min lets dirt as dark as this share of its brightness (shadows, shading) count."""
ALPHA_TOLERANCE = 0.03
"""Derived thresholds must classify every alpha outside threshold +- this correctly."""
MIN_HUE_SEPARATION = 8
"""Smallest table-to-dirt hue distance (of 256) a hue segmentation can resolve."""

SURVIVAL_BIN_M = 0.001
"""Bin width (m of the tool's sliding) of `SurvivalCurve`."""

_ALPHA_SAMPLES = 1001
_FILL_SHIFT = 8  # fractional bits of the fillConvexPoly vertices (1/256 px)
_HSV = cv2.COLOR_RGB2HSV_FULL


# ---------------------------------------------------------------------------- colours


@dataclass(frozen=True)
class DirtColour:
    """What the pink sand looks like: its colour and the HSV box that segments it.

    HSV is OpenCV's 8-bit "full" range (`cv2.COLOR_RGB2HSV_FULL`): hue 0-255 over the
    whole circle (1.41 degrees per unit), saturation and value 0-255.  The full range is
    used rather than `COLOR_RGB2HSV`'s 0-179 because on the wood table the blend's hue
    moves only 28 degrees between alpha = 0 and the red crossing at alpha = 0.43, so a
    2-degree hue step is 0.028 in alpha, nearly the whole +-0.03 tolerance; 1.41 degrees
    is 0.02.

    A pixel is dirt iff its hue lies in the circular interval [hue_from, hue_to]
    (through 255 -> 0 when hue_from > hue_to, as on wood, where the blend from orange to
    magenta crosses red), saturation >= saturation_min and value >= value_min.  The
    saturation bound rejects grey (the hand, the arm: OpenCV gives grey hue 0, which is
    inside a red-crossing interval); the value bound rejects near-black pixels, whose hue
    is noise.  Hue and saturation do not change when a colour is darkened, so shading
    that darkens table and sand alike does not move the alpha boundary (measured: none
    down to 0.45 of the brightness).  Shading only the table and painting the sand
    unshaded does move it: derive the thresholds from the table as rendered.

    The defaults are `derive_dirt_colour(WOOD_TABLE_RGB, PINK_SAND_RGB, 0.4)`; measured
    (`alpha_transition`), alpha <= 0.403 segments as clean and alpha >= 0.404 as dirt.
    """

    dirt_rgb: tuple[int, int, int] = PINK_SAND_RGB
    hue_from: int = 225
    hue_to: int = 1
    saturation_min: int = 48
    value_min: int = 74

    def __post_init__(self) -> None:
        object.__setattr__(self, "dirt_rgb", _check_rgb("DirtColour.dirt_rgb", self.dirt_rgb))
        for item in fields(self)[1:]:
            value = getattr(self, item.name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"DirtColour.{item.name} = {value!r}: must be an integer in [0, 255]")
            if not 0 <= value <= 255:
                raise ValueError(f"DirtColour.{item.name} = {value!r}: must be an integer in [0, 255]")

    @cached_property
    def hsv_ranges(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """(lower, upper) uint8 triples for `cv2.inRange`: one, or two when the hue wraps."""
        low_sv = (self.saturation_min, self.value_min)
        if self.hue_from <= self.hue_to:
            spans = [(self.hue_from, self.hue_to)]
        else:
            spans = [(self.hue_from, 255), (0, self.hue_to)]
        return tuple(
            (np.array([lo, *low_sv], dtype=np.uint8), np.array([hi, 255, 255], dtype=np.uint8)) for lo, hi in spans
        )


def _check_rgb(name: str, rgb: Sequence[int]) -> tuple[int, int, int]:
    try:
        values = tuple(int(v) for v in rgb)
        ok = len(values) == 3 and all(0 <= v <= 255 and v == c for v, c in zip(values, rgb))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"{name} = {rgb!r}: must be three integers in [0, 255] (R, G, B)")
    return values  # type: ignore[return-value]


def blend_path(
    table_rgb: Sequence[int], dirt_rgb: Sequence[int], samples: int = _ALPHA_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """The rendered colours of dirt mass alpha = 0 .. 1 on a table, rounded to 8 bits.

    Returns ``(alphas (samples,), image (1, samples, 3) uint8)`` with pixel =
    (1 - alpha) * table + alpha * dirt, the simulator's painting rule.
    """
    table = np.asarray(_check_rgb("table_rgb", table_rgb), dtype=float)
    dirt = np.asarray(_check_rgb("dirt_rgb", dirt_rgb), dtype=float)
    alphas = np.linspace(0.0, 1.0, samples)
    rgb = (1.0 - alphas)[:, None] * table + alphas[:, None] * dirt
    return alphas, np.clip(np.rint(rgb), 0, 255).astype(np.uint8)[None]


@dataclass(frozen=True)
class AlphaTransition:
    """Where segmentation switches from clean to dirt along the blend path (dirt mass alpha).

    ``lowest_dirt`` is the smallest alpha segmented as dirt, ``highest_clean`` the largest
    segmented as clean (sampled in 0.001 steps).  A clean cut has lowest_dirt =
    highest_clean + 0.001; 8-bit rounding can make a few samples flicker, which shows as
    lowest_dirt < highest_clean.  "Dirt iff alpha > t within +-tol" holds when
    lowest_dirt >= t - tol and highest_clean <= t + tol (`error`).
    """

    lowest_dirt: float
    highest_clean: float

    @property
    def boundary(self) -> float:
        """The alpha of the switch: the midpoint of the two."""
        return 0.5 * (self.lowest_dirt + self.highest_clean)

    def error(self, alpha_threshold: float) -> float:
        """How far past ``alpha_threshold`` the misclassified samples reach (<= 0: none)."""
        return max(alpha_threshold - self.lowest_dirt, self.highest_clean - alpha_threshold)


def alpha_transition(table_rgb: Sequence[int], colour: DirtColour, shade: float = 1.0) -> AlphaTransition:
    """Measure the dirt mass alpha at which `segment_dirt` switches from clean to dirt.

    Segments the blend path from ``table_rgb`` (alpha = 0) to ``colour.dirt_rgb``
    (alpha = 1), both darkened by ``shade`` (1 = as given), in 0.001 steps.  Raises
    ValueError when either end is misclassified (bare table as dirt, or pure dirt as clean).
    """
    alphas, path = blend_path(table_rgb, colour.dirt_rgb)
    if shade != 1.0:
        path = np.clip(np.rint(path * float(shade)), 0, 255).astype(np.uint8)
    dirt = segment_dirt(path, colour)[0]
    if dirt[0] or not dirt[-1]:
        end = "the bare table (alpha 0) is dirt" if dirt[0] else "pure dirt (alpha 1) is not dirt"
        raise ValueError(f"DirtColour {colour} on table {tuple(table_rgb)} (shade {shade}): {end}")
    return AlphaTransition(float(alphas[dirt].min()), float(alphas[~dirt].max()))


def derive_dirt_colour(
    table_rgb: Sequence[int],
    dirt_rgb: Sequence[int] = PINK_SAND_RGB,
    alpha_threshold: float = ALPHA_THRESHOLD,
    *,
    hue_margin: int = HUE_MARGIN,
    saturation_fraction: float = SATURATION_FRACTION,
    darkest_shade: float = DARKEST_SHADE,
    tolerance: float = ALPHA_TOLERANCE,
) -> DirtColour:
    """HSV thresholds under which a pixel is dirt iff its dirt mass exceeds ``alpha_threshold``.

    Reasoning.  Between table (alpha = 0) and dirt (alpha = 1) the blended colour moves
    along a path in HSV; the path is computed with the same `cv2.cvtColor` and 8-bit
    rounding as the frames, so the thresholds match OpenCV's quantisation exactly.

    * Hue is the discriminating channel: it moves monotonically from the table's hue to
      the dirt's (the short way round the circle), and it is invariant to shading.  The
      interval starts at the hue reached at ``alpha_threshold`` (among its neighbouring
      integer bounds, the one whose `alpha_transition` is closest to the threshold) and
      ends ``hue_margin`` units beyond the pure dirt hue.
    * saturation_min = ``saturation_fraction`` x the least saturated dirt colour of the
      path (alpha > threshold), to reject grey occluders whose hue is undefined.
    * value_min = ``darkest_shade`` x the darkest dirt colour of the path, so dirt in
      shade still counts and near-black noise does not.

    Parameters
    ----------
    table_rgb, dirt_rgb : 8-bit RGB of the table top and of the dirt at full mass.  Use
        the table as rendered (e.g. the median of its pixels in a clean frame) when the
        renderer's lighting changes it.
    alpha_threshold : dirt mass in (0, 1) above which a pixel is to count as dirt.
    tolerance : every alpha below threshold - tolerance must segment as clean and every
        alpha above threshold + tolerance as dirt (`AlphaTransition.error`).

    Raises
    ------
    ValueError
        When the hues are too close to separate, the path's hue is not monotonic, or no
        hue bound meets ``tolerance`` (a dark table, where the hue moves slowly).
    """
    table = _check_rgb("table_rgb", table_rgb)
    dirt_rgb = _check_rgb("dirt_rgb", dirt_rgb)
    if not 0.0 < alpha_threshold < 1.0:
        raise ValueError(f"alpha_threshold = {alpha_threshold}: must be in (0, 1)")
    alphas, path = blend_path(table, dirt_rgb)
    hsv = cv2.cvtColor(path, _HSV)[0].astype(int)
    hue_table = int(hsv[0, 0])
    delta = (int(hsv[-1, 0]) - hue_table + 128) % 256 - 128
    if abs(delta) < MIN_HUE_SEPARATION:
        raise ValueError(
            f"table {table} and dirt {dirt_rgb}: hues {hue_table} and {int(hsv[-1, 0])} (of 256) differ by "
            f"{abs(delta)} < {MIN_HUE_SEPARATION}: hue segmentation cannot separate them"
        )
    sign = 1 if delta > 0 else -1
    # Signed progress of the hue from the table's toward the dirt's, in hue units.
    progress = ((hsv[:, 0] - hue_table) * sign + 128) % 256 - 128
    if np.any(np.diff(progress) < -1):
        raise ValueError(f"table {table} and dirt {dirt_rgb}: the blend's hue is not monotonic in alpha")
    is_dirt = alphas > alpha_threshold
    saturation_min = int(math.floor(saturation_fraction * hsv[is_dirt, 1].min()))
    value_min = int(math.floor(darkest_shade * hsv[is_dirt, 2].min()))
    upper = int(progress[-1]) + int(hue_margin)
    start = int(progress[int(np.argmin(np.abs(alphas - alpha_threshold)))])
    best: tuple[float, DirtColour] | None = None
    for lower in range(start - 3, start + 4):
        if not 0 < lower <= upper < 256 - MIN_HUE_SEPARATION:
            continue
        if sign > 0:
            hue_from, hue_to = (hue_table + lower) % 256, (hue_table + upper) % 256
        else:
            hue_from, hue_to = (hue_table - upper) % 256, (hue_table - lower) % 256
        colour = DirtColour(dirt_rgb, hue_from, hue_to, saturation_min, value_min)
        try:
            error = alpha_transition(table, colour).error(alpha_threshold)
        except ValueError:
            continue
        if best is None or error < best[0]:
            best = (error, colour)
    if best is None or best[0] > tolerance:
        missed = "no hue bound keeps the table clean" if best is None else f"the best bound is off by {best[0]:.3f}"
        raise ValueError(
            f"table {table} and dirt {dirt_rgb}: cannot place alpha_threshold = {alpha_threshold} "
            f"within +-{tolerance} by hue ({missed}); the hue moves too little with alpha near the threshold"
        )
    return best[1]


# ---------------------------------------------------------------------------- buffers


class FrameBuffers:
    """Reusable scratch memory for `segment_dirt` and `dirt_level`.

    Pass the same instance every frame to avoid allocating per frame.  Arrays returned
    through it (the mask) are views that the next call overwrites.
    """

    def __init__(self) -> None:
        self._store: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        """A contiguous uint8 array of ``shape`` backed by the buffer ``name`` (grown as needed)."""
        size = math.prod(shape)
        flat = self._store.get(name)
        if flat is None or flat.size < size:
            flat = np.empty(max(size, 1), dtype=np.uint8)
            self._store[name] = flat
        return flat[:size].reshape(shape)


# ---------------------------------------------------------------------------- segmentation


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
        raise TypeError(f"image_rgb: {_describe(image_rgb)}: expected an (H, W, 3) uint8 RGB array")
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3 or image_rgb.size == 0:
        raise ValueError(f"image_rgb: {_describe(image_rgb)}: expected an (H, W, 3) uint8 RGB array")
    buffers = buffers or FrameBuffers()
    height, width = image_rgb.shape[:2]
    hsv = cv2.cvtColor(image_rgb, _HSV, dst=buffers.get("hsv", (height, width, 3)))
    mask = buffers.get("mask", (height, width))
    ranges = thresholds.hsv_ranges
    mask = cv2.inRange(hsv, ranges[0][0], ranges[0][1], dst=mask)
    if len(ranges) == 2:
        other = cv2.inRange(hsv, ranges[1][0], ranges[1][1], dst=buffers.get("mask_wrap", (height, width)))
        mask = cv2.bitwise_or(mask, other, dst=mask)
    # 255 -> 1, so that the uint8 buffer is a valid bool array without a copy.
    mask = cv2.min(mask, 1, dst=mask)
    return mask.view(bool)


# ---------------------------------------------------------------------------- boxes


@dataclass(frozen=True)
class PixelBox:
    """Axis-aligned box of pixels (B_i of Sec. IV-C), inclusive-exclusive.

    It covers columns x_min .. x_max - 1 and rows y_min .. y_max - 1, so its width is
    x_max - x_min and the denominator of eq. (20) is width * height.  Its outline in
    continuous pixel coordinates is [x_min - 0.5, x_max - 0.5] x [y_min - 0.5, y_max - 0.5].
    """

    x_min: int
    y_min: int
    x_max: int
    y_max: int

    def __post_init__(self) -> None:
        if not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise ValueError(f"PixelBox {self}: needs x_min < x_max and y_min < y_max")

    @property
    def width_px(self) -> int:
        return self.x_max - self.x_min

    @property
    def height_px(self) -> int:
        return self.y_max - self.y_min

    @property
    def area_px(self) -> int:
        return self.width_px * self.height_px

    def outline(self) -> np.ndarray:
        """Corners (4, 2) of the box's outline (pixel edges), clockwise on screen from top-left."""
        x0, y0, x1, y1 = self.x_min - 0.5, self.y_min - 0.5, self.x_max - 0.5, self.y_max - 0.5
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


@dataclass(frozen=True)
class WorldBox:
    """Axis-aligned box on the table plane (B_w of Sec. IV-C), world x, y in metres."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float

    def __post_init__(self) -> None:
        values = (self.x_min, self.y_min, self.x_max, self.y_max)
        if not all(math.isfinite(v) for v in values) or not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise ValueError(f"WorldBox {self}: needs finite values with x_min < x_max and y_min < y_max")

    @property
    def size_m(self) -> tuple[float, float]:
        return (self.x_max - self.x_min, self.y_max - self.y_min)

    @property
    def centre_m(self) -> tuple[float, float]:
        return (0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max))

    def corners(self) -> np.ndarray:
        """Corners (4, 2) in metres: (x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)."""
        return np.array(
            [[self.x_min, self.y_min], [self.x_max, self.y_min], [self.x_max, self.y_max], [self.x_min, self.y_max]],
            dtype=float,
        )


def _largest_blob(mask: np.ndarray, min_area_px: int) -> tuple[np.ndarray, int, PixelBox] | None:
    """(labels (H, W) int32, label of the largest blob, its box) or None without a blob."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(_mask_u8(mask, "mask"), connectivity=8)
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


def _check_homography(h_image_from_table: np.ndarray) -> np.ndarray:
    if h_image_from_table is None:
        raise TypeError("H_image_from_table: None: expected a finite (3, 3) homography")
    h = np.asarray(h_image_from_table, dtype=float)
    if h.shape != (3, 3) or not np.all(np.isfinite(h)):
        raise ValueError(f"H_image_from_table: {_describe(h_image_from_table)}: expected a finite (3, 3) homography")
    scale = np.abs(h).max()
    if scale == 0.0 or abs(np.linalg.det(h / scale)) < 1e-12:
        raise ValueError("H_image_from_table: singular matrix: the table plane does not map onto the image")
    return h


HORIZON_PROBLEM = "the corners lie on both sides of the camera's horizon"


def _straddles_horizon(points: np.ndarray, h: np.ndarray) -> bool:
    """Whether points (N, 2) lie on both sides of the camera's horizon (w of h @ (x, y, 1) changes sign)."""
    w = points @ h[2, :2] + h[2, 2]
    return not (np.all(w > 0) or np.all(w < 0))


def _transform(points: np.ndarray, h: np.ndarray, what: str) -> np.ndarray:
    """Points (N, 2) through homography h; ValueError if they straddle the horizon (`_straddles_horizon`)."""
    if _straddles_horizon(points, h):
        raise ValueError(f"{what}: {HORIZON_PROBLEM}")
    return cv2.perspectiveTransform(points.reshape(-1, 1, 2), h).reshape(-1, 2)


def outline_to_world(outline_px: np.ndarray, H_image_from_table: np.ndarray) -> WorldBox:
    """World box bounding a convex pixel outline (N, 2) through the table plane.

    The outline's points go through the inverse homography (`cv2.perspectiveTransform`)
    and the axis-aligned bounds of the result are taken; a homography maps a convex
    outline's interior onto the interior of the mapped outline, so the box bounds every
    table point inside it.
    """
    h = _check_homography(H_image_from_table)
    points = np.asarray(outline_px, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3 or not np.all(np.isfinite(points)):
        raise ValueError(f"outline_px: {_describe(outline_px)}: expected a finite (N >= 3, 2) array")
    world = _transform(points, np.linalg.inv(h), "outline_to_world")
    low, high = world.min(axis=0), world.max(axis=0)
    return WorldBox(float(low[0]), float(low[1]), float(high[0]), float(high[1]))


def world_box_to_image(world_box: WorldBox, H_image_from_table: np.ndarray) -> np.ndarray:
    """B_w to B_i^t: the world box's corners projected into the current frame.

    Returns the quadrilateral (4, 2) float in pixel coordinates, corners in the order of
    `WorldBox.corners`.  Raises ValueError when the box straddles the camera's horizon.
    """
    h = _check_homography(H_image_from_table)
    return _transform(world_box.corners(), h, f"world_box_to_image({world_box})")


# ---------------------------------------------------------------------------- eq. (20)


def _inset_polygon(quad: np.ndarray, distance_px: float) -> np.ndarray:
    """Convex polygon (N, 2) with every edge moved ``distance_px`` inward; (0, 2) if none is left.

    `cv2.fillConvexPoly` fills the pixels whose centres lie within about half a pixel
    of the polygon (it rounds the span ends), so rasterising the half-pixel inset fills
    the pixels whose centres lie inside the quad: an outline [x0 - 0.5, x1 - 0.5] fills
    exactly the columns x0 .. x1 - 1.  Where an edge is shorter than the inset, the inset
    is the quad clipped by its edges' shifted half-planes (Sutherland-Hodgman), so the
    edge drops out instead of turning the polygon inside out.  Plain floats: four points
    are cheaper in Python than through numpy's per-call overhead.
    """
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


def _raster_window(inset: np.ndarray, width: int, height: int) -> tuple[int, int, int, int] | None:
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


def dirt_pixels_in_quad(
    mask: np.ndarray, quad_polygon_px: np.ndarray, buffers: FrameBuffers | None = None
) -> tuple[int, int]:
    """(dirt pixels, box pixels) of the quad B_i^t on ``mask`` (H, W), within the image.

    The quad (4, 2) (pixel coordinates, convex, either orientation) is rasterised with
    `cv2.fillConvexPoly` into a reusable buffer restricted to its bounding rectangle;
    a pixel belongs to it when its centre lies inside.  Parts outside the image count
    in neither number.
    """
    mask_u8 = _mask_u8(mask, "mask")
    quad = np.asarray(quad_polygon_px, dtype=float)
    if quad.shape != (4, 2) or not np.all(np.isfinite(quad)):
        raise ValueError(f"quad_polygon_px: {_describe(quad_polygon_px)}: expected a finite (4, 2) array")
    height, width = mask_u8.shape
    inset = _inset_polygon(quad, 0.5)
    window = _raster_window(inset, width, height)
    if window is None:
        return 0, 0
    return _count_in_window(mask_u8, inset, window, buffers or FrameBuffers())


def _count_in_window(
    mask_u8: np.ndarray,
    inset: np.ndarray,
    window: tuple[int, int, int, int],
    buffers: FrameBuffers,
    visible_u8: np.ndarray | None = None,
) -> tuple[int, int]:
    """(dirt pixels, polygon pixels) of the inset polygon, rasterised inside ``window`` only.

    With ``visible_u8`` (same window, 1 where the surface is seen) both counts are
    restricted to the visible pixels.
    """
    x0, y0, x1, y1 = window
    region = buffers.get("quad", (y1 - y0, x1 - x0))
    region.fill(0)
    points = np.rint((inset - (x0, y0)) * (1 << _FILL_SHIFT)).astype(np.int32)
    cv2.fillConvexPoly(region, points, 1, lineType=cv2.LINE_8, shift=_FILL_SHIFT)
    if visible_u8 is not None:
        cv2.bitwise_and(region, visible_u8, dst=region)
    box_px = cv2.countNonZero(region)
    cv2.bitwise_and(region, mask_u8[y0:y1, x0:x1], dst=region)
    return cv2.countNonZero(region), box_px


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


def _mask_u8(mask: np.ndarray, name: str) -> np.ndarray:
    if not isinstance(mask, np.ndarray) or mask.dtype not in (np.bool_, np.uint8):
        raise TypeError(f"{name}: {_describe(mask)}: expected an (H, W) bool array")
    if mask.ndim != 2:
        raise ValueError(f"{name}: {_describe(mask)}: expected an (H, W) bool array")
    return mask.view(np.uint8)


def _describe(value: object) -> str:
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}, dtype {value.dtype}"
    return f"{type(value).__name__}"


# ---------------------------------------------------------------------------- hidden pixels


class SurvivalCurve:
    """P(still dirty | the tool's work on a pixel while it was hidden), from uncovered pixels.

    The work is how far the tool slid over the pixel (m, `CameraDirtSensor`).  Under the
    tool a grain's mass falls as exp(-k w), and a pixel shows dirt while its mass is
    above the visibility threshold, so the survival is close to a step, not the
    exponential of a constant hazard; it is fitted without a shape: the events
    (`add`) are binned in work (``bin_m``) and a non-increasing function of the work is
    fitted to the share still dirty per bin, weighted by the bin's events (scikit-learn's
    `IsotonicRegression`).  Beyond the events' range it is held at the nearest fitted
    value; with no event it is 1 (nothing known to have gone).
    """

    def __init__(self, bin_m: float = SURVIVAL_BIN_M) -> None:
        if not (bin_m > 0.0 and math.isfinite(bin_m)):
            raise ValueError(f"SurvivalCurve: bin_m = {bin_m}: must be a finite number > 0")
        self.bin_m = float(bin_m)
        self._dirty = np.zeros(0)
        self._total = np.zeros(0)
        self._fit: IsotonicRegression | None = None

    @property
    def events(self) -> int:
        """Uncovered pixels with work > 0 seen so far."""
        return int(self._total.sum())

    def add(self, work_m: np.ndarray, still_dirty: np.ndarray) -> None:
        """Events: pixels seen dirty, hidden while the tool did ``work_m`` on them, now seen again."""
        work = np.asarray(work_m, dtype=float).ravel()
        dirty = np.asarray(still_dirty, dtype=bool).ravel()
        keep = work > 0.0
        if not keep.any():
            return
        bins = np.floor(work[keep] / self.bin_m).astype(np.int64)
        size = max(len(self._total), int(bins.max()) + 1)
        self._total = np.pad(self._total, (0, size - len(self._total))) + np.bincount(bins, minlength=size)
        self._dirty = np.pad(self._dirty, (0, size - len(self._dirty))) + np.bincount(
            bins, weights=dirty[keep].astype(float), minlength=size
        )
        self._fit = None

    def __call__(self, work_m: np.ndarray) -> np.ndarray:
        """Survival (same shape as ``work_m``): 1 where no work was done."""
        work = np.asarray(work_m, dtype=float)
        occupied = np.flatnonzero(self._total)
        if occupied.size == 0 or work.size == 0:
            return np.ones_like(work)
        if self._fit is None:
            self._fit = IsotonicRegression(increasing=False, y_min=0.0, y_max=1.0, out_of_bounds="clip").fit(
                (occupied + 0.5) * self.bin_m, self._dirty[occupied] / self._total[occupied], sample_weight=self._total[occupied]
            )
        survival = self._fit.predict(work.ravel()).reshape(work.shape)
        return np.where(work > 0.0, survival, 1.0)


# ---------------------------------------------------------------------------- frames


class FrameProblem(str, enum.Enum):
    """Why a frame gave no dirt level (the monitor skips it and counts it)."""

    NO_IMAGE = "no_image"
    WRONG_SHAPE = "wrong_shape"
    WRONG_DTYPE = "wrong_dtype"
    NOT_FINITE = "not_finite"
    UNIFORM = "uniform"
    BOX_NOT_IN_VIEW = "box_not_in_view"


def levels_converged(period_values: Sequence[float | None], d_eps: float) -> bool:
    """Eq. (1): |d_i - d_(i-1)| <= d_eps over the last two periods' dirt levels.

    False with fewer than two periods or when either has no value; any effect sensor's
    per-period levels (camera, haptic) go through this one rule.
    """
    if not (d_eps >= 0.0 and math.isfinite(d_eps)):
        raise ValueError(f"d_eps = {d_eps}: must be a finite number >= 0")
    if len(period_values) < 2:
        return False
    previous, last = period_values[-2], period_values[-1]
    if previous is None or last is None:
        return False
    return abs(last - previous) <= d_eps


def frame_problem(image: object) -> tuple[FrameProblem, str] | None:
    """What makes ``image`` unusable as an RGB frame, or None when it is usable.

    Usable: an (H, W, 3) or (H, W, 4) (RGBA, alpha ignored) array, uint8 or float in
    [0, 1] without NaN, that is not a single colour.  The head camera always sees more
    than the table (arm, table edge, floor), so one colour means the renderer drew
    nothing (black, or the background colour); such a frame is not read as d = 0.
    """
    if image is None:
        return FrameProblem.NO_IMAGE, "no image (None)"
    if not isinstance(image, np.ndarray):
        return FrameProblem.NO_IMAGE, f"not an array ({type(image).__name__})"
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.shape[0] == 0 or image.shape[1] == 0:
        return FrameProblem.WRONG_SHAPE, f"shape {image.shape}: expected (H, W, 3) RGB or (H, W, 4) RGBA"
    rgb = image[:, :, :3]
    if np.issubdtype(image.dtype, np.floating):
        if not np.all(np.isfinite(rgb)):
            return FrameProblem.NOT_FINITE, "float image with NaN or infinite values"
        low, high = float(rgb.min()), float(rgb.max())
        if low < 0.0 or high > 1.0:
            return FrameProblem.WRONG_DTYPE, f"float image with values in [{low:g}, {high:g}]: expected [0, 1]"
    elif image.dtype != np.uint8:
        return FrameProblem.WRONG_DTYPE, f"dtype {image.dtype}: expected uint8 (or float in [0, 1])"
    # A cheap look at a sparse grid first; only a uniform-looking grid costs a full pass.
    sample = rgb[::8, ::8].reshape(-1, 3)
    if np.all(sample == sample[0]) and np.all(rgb == sample[0]):
        return FrameProblem.UNIFORM, f"every pixel is {tuple(sample[0].tolist())}: nothing rendered"
    return None


def _as_rgb_u8(image: np.ndarray) -> np.ndarray:
    """The RGB channels of a usable frame as uint8 (a view for uint8 RGB)."""
    rgb = image[:, :, :3]
    if image.dtype == np.uint8:
        return rgb
    return np.rint(rgb * 255.0).astype(np.uint8)


# ---------------------------------------------------------------------------- monitor


@dataclass(frozen=True)
class NoDirtFound:
    """`DirtLevelMonitor.localize` found no dirt patch: the reason, for the user."""

    reason: str

    def __str__(self) -> str:
        return f"no dirt found: {self.reason}"


@dataclass(frozen=True)
class FrameReading:
    """One frame's dirt level d_i(t) (eq. 20), or why the frame was skipped.

    ``dirt_level`` is None exactly when ``problem`` is set; ``dirt_px`` and ``box_px``
    are the numerator and denominator of eq. (20) (``dirt_px`` an expected count when
    hidden pixels are estimated).  When the caller says which pixels show the surface,
    box pixels hidden by the robot count from the surface memory (see
    `DirtLevelMonitor.observe`), while ``raw_level`` counts them as clean, as a lone
    frame would.
    """

    dirt_level: float | None
    dirt_px: float = 0
    box_px: int = 0
    problem: FrameProblem | None = None
    detail: str = ""
    raw_level: float | None = None
    """Plain eq. (20) on this frame alone: pixels hidden by the arm count as clean."""
    visible_share: float | None = None
    """Share of the box's pixels the robot does not hide in this frame (None without a mask)."""

    @property
    def skipped(self) -> bool:
        return self.problem is not None


class DirtLevelMonitor:
    """The dirt-level skill over a wiping experiment: eqs. (20), (21) and (1).

    Usage: `localize` once on a first clean frame (finds B_w), then per camera frame
    `observe`, and at the end of every wiping period `end_period`, which records the
    period's value d_max,i (the maximum over the period's reading frames, eq. 21);
    `converged` applies eq. (1) to the last two periods.  Frames observed with
    ``reading=False`` refresh the surface memory but are not readings of the period.

    Frames that cannot be read (`FrameProblem`) are skipped and counted, never raised.
    A malformed homography is a wiring error and raises ValueError.

    Parameters
    ----------
    colour : the HSV thresholds of the dirt (`derive_dirt_colour` for another surface).
    min_blob_area_px : smallest blob that `localize` accepts as the dirt patch.
    min_visible_fraction : a frame showing less than this share of the projected box
        (the rest outside the image) is skipped as BOX_NOT_IN_VIEW.
    """

    def __init__(
        self,
        colour: DirtColour = DirtColour(),
        min_blob_area_px: int = MIN_BLOB_AREA_PX,
        min_visible_fraction: float = 0.5,
    ) -> None:
        self.colour = colour
        self.min_blob_area_px = int(min_blob_area_px)
        self.min_visible_fraction = float(min_visible_fraction)
        self.world_box: WorldBox | None = None
        self.pixel_box: PixelBox | None = None
        self._buffers = FrameBuffers()
        self._memory: _SurfaceMemory | None = None
        self._period_values: list[float | None] = []
        self._period_max: float | None = None
        self.frames_observed = 0
        self.frames_skipped = 0
        self._skips: dict[FrameProblem, int] = {}

    # -- localisation
    def localize(self, image_rgb: np.ndarray, H_image_from_table: np.ndarray) -> WorldBox | NoDirtFound:
        """Find B_w from a clean frame: the largest blob, its box B_i, B_w from its outline.

        B_w is the world bounds of the blob's outline through the table plane
        (`outline_to_world`): the world-aligned box of the dirt patch O, the box the
        ground truth uses.  Returns the `WorldBox` (also kept as ``world_box``; periods
        restart), or a `NoDirtFound` whose ``str`` is a one-line message for the user
        when the frame shows no dirt patch (a frame of one colour, e.g. a bare table,
        included).  Raises nothing for "no dirt"; a frame that is no image (None, wrong
        shape or dtype, NaN) or a malformed homography raises ValueError, because
        localisation needs one good frame.
        """
        h = _check_homography(H_image_from_table)
        problem = frame_problem(image_rgb)
        if problem is not None and problem[0] is FrameProblem.UNIFORM:
            return NoDirtFound(problem[1])
        if problem is not None:
            raise ValueError(f"localize: frame unusable: {problem[1]}")
        mask = segment_dirt(_as_rgb_u8(image_rgb), self.colour, self._buffers)
        dirt_px = int(np.count_nonzero(mask))
        box = largest_blob_box(mask, self.min_blob_area_px)
        if box is None:
            if dirt_px == 0:
                return NoDirtFound("no pixel has the dirt colour")
            return NoDirtFound(f"{dirt_px} dirt-coloured pixels, but no blob reaches {self.min_blob_area_px} px")
        self.pixel_box = box
        self.world_box = outline_to_world(largest_blob_outline(mask, self.min_blob_area_px), h)
        self._period_values = []
        self._period_max = None
        # The localisation frame is the first view of the whole box: remember it.
        quad = _transform(self.world_box.corners(), h, "the dirt box")
        window = _raster_window(_inset_polygon(quad, 0.5), mask.shape[1], mask.shape[0])
        self._memory = None
        if window is not None:
            x0, y0, x1, y1 = window
            self._memory = _SurfaceMemory(window, mask[y0:y1, x0:x1].astype(np.uint8))
        return self.world_box

    # -- per frame
    def observe(
        self,
        image_rgb: np.ndarray,
        H_image_from_table: np.ndarray,
        visible: np.ndarray | None = None,
        reading: bool = True,
        work_m: np.ndarray | None = None,
    ) -> FrameReading:
        """d_i(t) of one frame, eq. (20), over B_w projected into it; skipped frames are counted.

        Only the bounding rectangle of the projected box is segmented.  ``visible``
        (H, W) bool marks the pixels where the surface is seen; where the robot's own arm
        and tool cover it (the robot knows where from its body model) the pixels count
        from the surface memory instead, and without ``work_m`` a hidden pixel keeps its
        last seen state.  With ``work_m`` (H, W), how far the robot's tool has slid over
        each pixel's surface so far (m, never decreasing), a hidden pixel last seen dirty
        counts the `SurvivalCurve` of the uncovered pixels at the sliding it got while
        hidden: one the tool did not touch keeps its state.  A frame showing less than
        ``min_visible_fraction`` of the box inside the image is skipped.  With
        ``reading`` False the frame only refreshes the memory: it is not one of the
        period's readings of eq. (21).
        """
        if self.world_box is None:
            raise RuntimeError("DirtLevelMonitor.observe: call localize() on a clean frame first")
        h = _check_homography(H_image_from_table)
        self.frames_observed += 1
        problem = frame_problem(image_rgb)
        if problem is not None:
            return self._skip(*problem)
        rgb = _as_rgb_u8(image_rgb)
        corners = self.world_box.corners()
        if _straddles_horizon(corners, h):
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, f"the dirt box: {HORIZON_PROBLEM}")
        quad = _transform(corners, h, "the dirt box")
        inset = _inset_polygon(quad, 0.5)
        window = _raster_window(inset, rgb.shape[1], rgb.shape[0])
        if window is None:
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, "the box projects outside the image")
        x0, y0, x1, y1 = window
        # Only the box's window is segmented: the per-pixel test needs nothing outside it.
        mask = segment_dirt(rgb[y0:y1, x0:x1], self.colour, self._buffers)
        local = (0, 0, x1 - x0, y1 - y0)
        mask_u8 = mask.view(np.uint8)
        dirt_px, box_px = _count_in_window(mask_u8, inset - (x0, y0), local, self._buffers)
        if box_px == 0 or box_px < self.min_visible_fraction * _polygon_area(quad):
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, f"only {box_px} px of the box are in the image")
        raw = dirt_px / box_px
        level, visible_share = raw, None
        if visible is not None:
            visible_arr = np.asarray(visible, dtype=bool)
            if visible_arr.shape != rgb.shape[:2]:
                raise ValueError(f"observe: visible mask {visible_arr.shape}: must match the frame {rgb.shape[:2]}")
            if self._memory is None or self._memory.window != window:
                # The camera moved (or localisation saw no box): nothing seen dirty yet.
                self._memory = _SurfaceMemory(window, np.zeros((y1 - y0, x1 - x0), np.uint8))
            region = _polygon_mask(inset - (x0, y0), local, self._buffers).view(bool)
            seen = visible_arr[y0:y1, x0:x1]
            work = None
            if work_m is not None:
                work_array = np.asarray(work_m, dtype=float)
                if work_array.shape != rgb.shape[:2]:
                    raise ValueError(f"observe: work_m {work_array.shape}: must match the frame {rgb.shape[:2]}")
                work = work_array[y0:y1, x0:x1]
            dirt_px = self._memory.update(mask, seen, region, work)
            level = dirt_px / box_px
            visible_share = float(np.count_nonzero(seen & region)) / box_px
        if reading:
            self._period_max = level if self._period_max is None else max(self._period_max, level)
        return FrameReading(level, dirt_px, box_px, raw_level=raw, visible_share=visible_share)

    def _skip(self, problem: FrameProblem, detail: str) -> FrameReading:
        self.frames_skipped += 1
        self._skips[problem] = self._skips.get(problem, 0) + 1
        return FrameReading(None, problem=problem, detail=detail)

    # -- periods
    @property
    def current_level(self) -> float | None:
        """d(t_c) = d_max,i so far in the current period, eq. (21); None before a readable frame."""
        return self._period_max

    def end_period(self) -> float | None:
        """Close the current period: d_max,i of eq. (21), the maximum of its frame values.

        None when every frame of the period was skipped; the value (or None) is appended
        to ``period_values`` so that index i is period i.
        """
        value = self._period_max
        self._period_values.append(value)
        self._period_max = None
        return value

    @property
    def period_values(self) -> tuple[float | None, ...]:
        """d_max,i of every closed period, in order (None for a period without a readable frame)."""
        return tuple(self._period_values)

    @property
    def skips(self) -> dict[FrameProblem, int]:
        """Skipped frames by problem (a copy)."""
        return dict(self._skips)

    def converged(self, d_eps: float) -> bool:
        """Eq. (1) on this monitor's periods (`levels_converged`)."""
        return levels_converged(self._period_values, d_eps)


class _SurfaceMemory:
    """The last seen state of every pixel of the box's window and the tool's work on it then.

    ``window`` (x0, y0, x1, y1) is where the box's pixels lie in the image (the head
    camera is static); ``dirty`` (h, w) uint8 the state seen at localisation.
    """

    def __init__(self, window: tuple[int, int, int, int], dirty: np.ndarray) -> None:
        self.window = window
        self.dirty = dirty.astype(bool)
        self.hidden = np.zeros(dirty.shape, dtype=bool)
        self.seen_work = np.zeros(dirty.shape, dtype=float)
        self.survival = SurvivalCurve()

    def update(self, dirt: np.ndarray, seen: np.ndarray, region: np.ndarray, work_m: np.ndarray | None = None) -> float:
        """Take one frame's dirt mask and visibility (window-sized bool); return the box's
        expected dirt pixels.

        Without ``work_m`` hidden pixels keep their last seen state.  ``work_m``
        (window-sized, non-decreasing per pixel): how far the robot's tool has slid over
        each pixel's surface so far (m); hidden pixels then age by the work they got
        while hidden, through the `SurvivalCurve` of the uncovered ones (a pixel the
        forearm hides without wiping it keeps its state).
        """
        if work_m is None:
            self.dirty[seen] = dirt[seen]
            return float(np.count_nonzero(self.dirty & region))
        work = np.maximum(work_m, self.seen_work)
        uncovered = seen & self.hidden & self.dirty & region
        if np.any(uncovered):
            self.survival.add(work[uncovered] - self.seen_work[uncovered], dirt[uncovered])
        self.dirty[seen] = dirt[seen]
        self.seen_work[seen] = work[seen]
        self.hidden = ~seen
        hidden_dirty = ~seen & region & self.dirty
        survived = self.survival(work[hidden_dirty] - self.seen_work[hidden_dirty])
        return float(np.count_nonzero(self.dirty & seen & region) + survived.sum())


def _polygon_mask(inset: np.ndarray, window: tuple[int, int, int, int], buffers: FrameBuffers) -> np.ndarray:
    """uint8 mask (window-sized, 1 inside) of the inset polygon rasterised as `_count_in_window` does."""
    x0, y0, x1, y1 = window
    region = buffers.get("polygon", (y1 - y0, x1 - x0))
    region.fill(0)
    points = np.rint((inset - (x0, y0)) * (1 << _FILL_SHIFT)).astype(np.int32)
    cv2.fillConvexPoly(region, points, 1, lineType=cv2.LINE_8, shift=_FILL_SHIFT)
    return region


def _polygon_area(quad: np.ndarray) -> float:
    """Shoelace area (pixels^2) of a polygon (N, 2)."""
    points = quad.tolist()
    return 0.5 * abs(sum(a[0] * b[1] - a[1] * b[0] for a, b in zip(points, points[1:] + points[:1])))
