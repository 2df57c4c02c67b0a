"""The colours of the dirt and the table tops, and the HSV box that segments the dirt.

The colours are the surfaces' (`bootstrap.surfaces`), named here for the image code.  Colour model (how the simulator
paints the sand): a spot of dirt mass alpha in [0, 1] shows pixel = (1 - alpha) *
table + alpha * pink, and it counts as dirt iff alpha > `ALPHA_THRESHOLD`, the
visibility threshold of the ground-truth field, so camera and truth measure the same
quantity.  HSV is OpenCV's 8-bit "full" range (`HSV_CONVERSION`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property
from typing import Sequence

import cv2
import numpy as np

from bootstrap.surfaces import DIRT_RGB, SURFACES, VISIBLE_MASS

PINK_SAND_RGB = DIRT_RGB
"""Colour of the pink sand at full mass (alpha = 1): `bootstrap.surfaces.DIRT_RGB`."""
WOOD_TABLE_RGB = SURFACES["wood"].rgb8
"""The wood table top in 8 bits (`bootstrap.surfaces.Surface.rgb8`), unlit."""
GLASS_TABLE_RGB = SURFACES["glass"].rgb8
"""The glass table top in 8 bits, unlit."""
ALPHA_THRESHOLD = VISIBLE_MASS
"""A spot counts as dirt iff its dirt mass alpha exceeds this (`bootstrap.surfaces.VISIBLE_MASS`)."""
HSV_CONVERSION = cv2.COLOR_RGB2HSV_FULL
"""The RGB -> HSV conversion of frames and thresholds: OpenCV's 8-bit full range, hue 0-255 over the circle."""


@dataclass(frozen=True)
class DirtColour:
    """What the pink sand looks like: its colour and the HSV box that segments it.

    HSV is `HSV_CONVERSION`'s: hue 0-255 over the whole circle (1.41 degrees per unit),
    saturation and value 0-255.  A pixel is dirt iff its hue lies in the circular
    interval [hue_from, hue_to] (through 255 -> 0 when hue_from > hue_to, as on wood,
    where the blend from orange to magenta crosses red), saturation >= saturation_min
    (rejects grey: the arm and hand, whose OpenCV hue is 0) and value >= value_min
    (rejects near-black pixels, whose hue is noise).  Darkening table and sand alike
    keeps hue and saturation, so the alpha boundary; lighting only the table moves it:
    derive the box from the table as rendered (`derive_dirt_colour`).

    The defaults are `derive_dirt_colour(WOOD_TABLE_RGB, PINK_SAND_RGB, ALPHA_THRESHOLD)`.
    """

    dirt_rgb: tuple[int, int, int] = PINK_SAND_RGB
    hue_from: int = 224
    hue_to: int = 0
    saturation_min: int = 49
    value_min: int = 75

    def __post_init__(self) -> None:
        object.__setattr__(self, "dirt_rgb", check_rgb("DirtColour.dirt_rgb", self.dirt_rgb))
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


def check_rgb(name: str, rgb: Sequence[int]) -> tuple[int, int, int]:
    """``rgb`` as three ints in [0, 255] (R, G, B); ValueError naming ``name`` otherwise."""
    try:
        values = tuple(int(v) for v in rgb)
        ok = len(values) == 3 and all(0 <= v <= 255 and v == c for v, c in zip(values, rgb))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"{name} = {rgb!r}: must be three integers in [0, 255] (R, G, B)")
    return values  # type: ignore[return-value]
