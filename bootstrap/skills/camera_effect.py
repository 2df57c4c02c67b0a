"""The camera effect sensor: the dirt-level skill on the head camera during a trial.

Wires `bootstrap.skills.dirt_level` (pure image code) to the world's head camera:
localise the dirt box B_w once from a frame with the arm parked out of the way, then
take `frames_per_period` frames per wiping period, and report each period's d_max,i
(eq. 21) as the reading ``dirt_camera``.  The stopping rule, eq. (1), asks this sensor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bootstrap.errors import BootstrapError
from bootstrap.sim.camera import PINK_SAND_RGB
from bootstrap.sim.dirt import VISIBLE_MASS
from bootstrap.sim.world import World
from bootstrap.skills.dirt_level import DirtColour, DirtLevelMonitor, NoDirtFound, derive_dirt_colour


@dataclass(frozen=True)
class CameraSensorSettings:
    """How often the camera looks, when a frame is usable, and when the level has converged.

    A frame whose dirt box is less than ``min_visible_fraction`` visible (the arm in the
    way) is skipped; ``d_eps`` is eq. (1)'s threshold, checked from ``min_periods`` on
    (early periods of slow cleaners can look unchanged to the camera).
    """

    frames_per_period: int = 4
    observed_share: float = 1.0
    d_eps: float = 0.01
    min_periods: int = 3
    min_visible_fraction: float = 0.25


def table_colour(frame_rgb: np.ndarray, table_mask: np.ndarray) -> tuple[int, int, int]:
    """Median RGB (3,) of the pixels showing the table: the colour the thresholds start from.

    The dirt covers a small share of the table in view, so the median is the clean
    table's colour (the robot knows where its table is, not where the dirt is).
    """
    pixels = frame_rgb[table_mask]
    if pixels.size == 0:
        raise BootstrapError("head camera: the table is not in view to calibrate the dirt colour on")
    return tuple(int(v) for v in np.median(pixels, axis=0))


class CameraDirtSensor:
    """Trial observer measuring the dirt level with the head camera (readings ``dirt_camera``)."""

    name = "camera"

    def __init__(self, period_s: float, settings: CameraSensorSettings = CameraSensorSettings()) -> None:
        self.settings = settings
        self._period_s = period_s
        # Frames evenly spread over the last `observed_share` of each period.
        window = settings.observed_share * period_s
        self._frame_offsets_s = [period_s - window + (i + 0.5) * window / settings.frames_per_period for i in range(settings.frames_per_period)]
        self.monitor: DirtLevelMonitor | None = None
        self.dirt_start: float | None = None
        self._period_start_t: float | None = None
        self._current_period = -1
        self._frame_index = 0

    def localize(self, world: World) -> float:
        """Park the arm, find B_w and return the dirt level before wiping."""
        world.park_arm()
        frame = world.camera.capture()
        # Calibrate the colour on the rendered table away from the dirt: the robot knows
        # the dirt's colour (the paper specifies pink sand) but not how its table renders.
        colour: DirtColour = derive_dirt_colour(table_colour(frame.rgb, frame.table_mask), PINK_SAND_RGB, VISIBLE_MASS)
        self.monitor = DirtLevelMonitor(colour, min_visible_fraction=self.settings.min_visible_fraction)
        found = self.monitor.localize(frame.rgb, frame.image_from_table)
        if isinstance(found, NoDirtFound):
            raise BootstrapError(f"head camera: {found}")
        self.dirt_start = self.monitor.observe(frame.rgb, frame.image_from_table).dirt_level
        # Localise again: that restarts the periods, so the start frame is not period 1's.
        self.monitor.localize(frame.rgb, frame.image_from_table)
        return float("nan") if self.dirt_start is None else float(self.dirt_start)

    # -- TrialObserver
    def start(self, world: World) -> None:
        """Called at the start pose: schedule the frames."""
        if self.monitor is None:
            raise BootstrapError("CameraDirtSensor: localize() before the trial")
        self._current_period = -1

    def step(self, world: World, t_s: float, period: int) -> None:
        """Take a frame when one is due during the periodic part."""
        if period < 0:
            return
        if period != self._current_period:
            self._current_period, self._period_start_t, self._frame_index = period, t_s, 0
        offsets = self._frame_offsets_s
        if self._frame_index < len(offsets) and t_s - self._period_start_t + 1e-9 >= offsets[self._frame_index]:
            frame = world.camera.capture()
            self.monitor.observe(frame.rgb, frame.image_from_table, frame.table_mask)
            self._frame_index += 1

    def end_period(self, world: World, period: int) -> dict[str, float | None]:
        """The period's d_max,i (None if every frame was unreadable)."""
        return {"dirt_camera": self.monitor.end_period()}

    def converged(self) -> bool:
        """Eq. (1) on the last two periods, once ``min_periods`` periods have passed."""
        return len(self.monitor.period_values) >= self.settings.min_periods and self.monitor.converged(self.settings.d_eps)

    @property
    def frames_skipped(self) -> int:
        """Frames that were empty or corrupt and so skipped."""
        return 0 if self.monitor is None else self.monitor.frames_skipped
