"""Deriving the HSV box of the dirt (`DirtColour`) from a table colour, and measuring it.

The thresholds depend on the table as rendered: where the renderer's lighting changes
the table's colour and the sand is painted unlit on top, derive them from the median
colour of the table's pixels in a clean frame,
``derive_dirt_colour(rendered_table_rgb, PINK_SAND_RGB, ALPHA_THRESHOLD)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np

from bootstrap.perception.colours import ALPHA_THRESHOLD, HSV_CONVERSION, PINK_SAND_RGB, DirtColour, check_rgb
from bootstrap.perception.segmentation import segment_dirt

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
_ALPHA_SAMPLES = 1001  # alpha steps of 0.001 along the blend path


def blend_path(
    table_rgb: Sequence[int], dirt_rgb: Sequence[int], samples: int = _ALPHA_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """The rendered colours of dirt mass alpha = 0 .. 1 on a table, rounded to 8 bits.

    Returns ``(alphas (samples,), image (1, samples, 3) uint8)`` with pixel =
    (1 - alpha) * table + alpha * dirt, the simulator's painting rule.
    """
    table = np.asarray(check_rgb("table_rgb", table_rgb), dtype=float)
    dirt = np.asarray(check_rgb("dirt_rgb", dirt_rgb), dtype=float)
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

    Method.  Between table (alpha = 0) and dirt (alpha = 1) the blended colour moves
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
    table = check_rgb("table_rgb", table_rgb)
    dirt_rgb = check_rgb("dirt_rgb", dirt_rgb)
    if not 0.0 < alpha_threshold < 1.0:
        raise ValueError(f"alpha_threshold = {alpha_threshold}: must be in (0, 1)")
    alphas, path = blend_path(table, dirt_rgb)
    hsv = cv2.cvtColor(path, HSV_CONVERSION)[0].astype(int)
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
