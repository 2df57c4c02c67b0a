"""The dirt's box in pixels (B_i, `PixelBox`) and on the table plane (B_w, `WorldBox`), Sec. IV-C.

Pixel coordinates are OpenCV's: u to the right, v down, and the centre of pixel
(column u, row v) is the point (u, v), so pixel (u, v) covers [u - 0.5, u + 0.5] x
[v - 0.5, v + 0.5] (the convention of `cv2.warpPerspective` and
`cv2.perspectiveTransform`).  Table-plane coordinates are world x, y in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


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
        """Columns covered."""
        return self.x_max - self.x_min

    @property
    def height_px(self) -> int:
        """Rows covered."""
        return self.y_max - self.y_min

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
        """(x extent, y extent) in metres."""
        return (self.x_max - self.x_min, self.y_max - self.y_min)

    @property
    def centre_m(self) -> tuple[float, float]:
        """(x, y) of the centre in metres."""
        return (0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max))

    def corners(self) -> np.ndarray:
        """Corners (4, 2) in metres: (x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)."""
        return np.array(
            [[self.x_min, self.y_min], [self.x_max, self.y_min], [self.x_max, self.y_max], [self.x_min, self.y_max]],
            dtype=float,
        )
