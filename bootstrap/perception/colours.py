"""The colours of the dirt and the table tops, and the HSV box that segments the dirt.

The one place in perception that owns these colours.  Colour model (how the simulator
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

PINK_SAND_RGB = (230, 120, 170)
"""Colour of the pink sand at full mass (alpha = 1)."""
WOOD_TABLE_RGB = (158, 115, 77)
"""The wood table top, the world's rgba (0.62, 0.45, 0.30) in 8 bits."""
GLASS_TABLE_RGB = (191, 217, 230)
"""The glass table top, the world's rgba (0.75, 0.85, 0.90) in 8 bits."""
ALPHA_THRESHOLD = 0.4
"""A spot counts as dirt iff its dirt mass alpha exceeds this (= bootstrap.dirt.field.VISIBLE_MASS)."""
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
    hue_from: int = 225
    hue_to: int = 1
    saturation_min: int = 48
    value_min: int = 74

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
