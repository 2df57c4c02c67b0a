"""The surface memory of the box's pixels: what a pixel hidden by the robot counts in eq. (20).

During wiping the robot's own hand, held object and forearm hide part of the box from
the head camera, and the hidden part is where the dirt is being removed.  Given the
robot's visibility mask (its body model) and how far its tool has slid over each pixel
(its own motion), a hidden pixel last seen dirty counts as still dirty with the
probability that uncovered pixels with the same sliding were (`SurvivalCurve`); a pixel
hidden without sliding keeps its state.  Only pixels and the robot's own body and
motion enter; the dirt field is never read.
"""

from __future__ import annotations

import numpy as np

from bootstrap.perception.survival import SurvivalCurve


class SurfaceMemory:
    """The last seen state of every pixel of the box's window, and the tool's work on it then.

    ``window`` (x0, y0, x1, y1), ends exclusive, is where the box's pixels lie in the
    image (the head camera is static); ``dirty`` (h, w) uint8 is the state seen at
    localisation.
    """

    def __init__(self, window: tuple[int, int, int, int], dirty: np.ndarray) -> None:
        self.window = window
        self.dirty = dirty.astype(bool)
        self.hidden = np.zeros(dirty.shape, dtype=bool)
        self.seen_work = np.zeros(dirty.shape, dtype=float)
        self.survival = SurvivalCurve()

    def update(self, dirt: np.ndarray, seen: np.ndarray, region: np.ndarray, work_m: np.ndarray | None = None) -> float:
        """Take one frame; return the box's expected dirt pixels (the numerator of eq. 20).

        ``dirt``, ``seen`` and ``region`` are window-sized bool: the frame's dirt mask,
        the pixels not hidden by the robot, and the box's pixels.  ``work_m``
        (window-sized, m, non-decreasing per pixel) is the tool's sliding over each pixel
        so far; a hidden pixel last seen dirty counts the `SurvivalCurve` at the work it
        got while hidden.  Without ``work_m`` hidden pixels keep their last seen state.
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
