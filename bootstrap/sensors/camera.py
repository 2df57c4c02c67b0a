"""The camera effect sensor: the dirt-level skill on the head camera during a trial.

Wires `bootstrap.perception` (pure image code) to the world's head camera: localise
the dirt box B_w once from a frame with the arm parked out of the way, then watch the
table at a steady rate (`frames_per_period` frames per wiping period, from the start
of the approach), and report each period's d_max,i (eq. 21) as the reading
``dirt_camera``.  The stopping rule, eq. (1), asks this sensor.

Every frame refreshes the monitor's surface memory of the box, with the robot's own
body masked (``table_mask``).  The sensor keeps, per pixel, how far the tool has slid
over it (``work_m`` of `DirtLevelMonitor.observe`), from the robot's own TCP, wrist
force and tool footprint, never from the dirt field: the pixels the hand uncovers
teach how much dirt that sliding removes, which counts the still-hidden ones.  Eq.
(21)'s maximum runs over the period's readings, its last ``reading_frames`` frames;
the others only feed the memory.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass

import numpy as np

from bootstrap.errors import BootstrapError
from bootstrap.records import check_range
from bootstrap.surfaces import DIRT_RGB, VISIBLE_MASS
from bootstrap.haptic.effects import exposure
from bootstrap.sim.camera import MAX_IMAGE_PX
from bootstrap.sim.world import World
from bootstrap.sensors.haptic import tool_footprint
from bootstrap.sensors.stopping import StopRule
from bootstrap.skills.wiping import WipeParameters
from bootstrap.perception import DirtColour, DirtLevelMonitor, NoDirtFound, derive_dirt_colour


@dataclass(frozen=True)
class CameraSensorSettings:
    """How often the camera looks, at what resolution, and which frames are readings.

    ``frames_per_period`` frames are taken per wiping period, at the same interval from
    the start of the approach; the last ``reading_frames`` of each period are the
    readings whose maximum is d_max,i (eq. 21).  A frame whose box is less than
    ``min_visible_fraction`` inside the image is skipped.  ``frame_px`` (width, height)
    is the resolution the sensor renders its frames at (the head camera's own default,
    for frames and videos, is 320 x 240).
    """

    frames_per_period: int = 12
    frame_px: tuple[int, int] = (160, 120)
    reading_frames: int = 1
    min_visible_fraction: float = 0.25

    def __post_init__(self) -> None:
        check_range("frames_per_period", self.frames_per_period, 1, 120, integer=True)  # sanity limits: 10x the default
        for i, pixels in enumerate(self.frame_px):
            check_range(f"frame_px[{i}]", pixels, 1, MAX_IMAGE_PX, integer=True)
        check_range("min_visible_fraction", self.min_visible_fraction, 0.0, 1.0)
        if not 1 <= self.reading_frames <= self.frames_per_period:
            raise ValueError(
                f"CameraSensorSettings: reading_frames = {self.reading_frames}: "
                f"must be in [1, frames_per_period = {self.frames_per_period}]"
            )


FAR_AWAY_M = 1e3
"""Where `pixel_table_points` puts pixels that do not see the table plane in front of the camera (m)."""
MIN_SLIDING_M = 1e-6
"""Sliding (m) below which a pixel counts as untouched by the tool in a frame interval."""


def pixel_table_points(image_from_table: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Table-plane (x, y) in metres (H * W, 2) of every pixel centre of an image of ``shape`` (H, W)."""
    height, width = shape
    u, v = np.meshgrid(np.arange(width, dtype=float), np.arange(height, dtype=float))
    pixels = np.stack([u.ravel(), v.ravel(), np.ones(u.size)])
    table = np.linalg.solve(image_from_table, pixels)
    with np.errstate(divide="ignore", invalid="ignore"):
        points = (table[:2] / table[2]).T
    # Pixels above the horizon meet the plane behind the camera or nowhere: put them far off.
    far = ~np.isfinite(points).all(axis=1) | (table[2] <= 0.0) | (np.abs(points) > FAR_AWAY_M).any(axis=1)
    points[far] = FAR_AWAY_M
    return points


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
    """Trial observer measuring the dirt level with the head camera (readings ``dirt_camera``).

    ``period_s`` is the wiping pattern's period; ``stop`` decides convergence (eq. 1);
    a wrist force above ``contact_force_n`` (N) counts as the tool touching the table.
    """

    name = "camera"

    def __init__(
        self,
        period_s: float,
        settings: CameraSensorSettings = CameraSensorSettings(),
        stop: StopRule = StopRule(),
        contact_force_n: float = WipeParameters.contact_threshold_n,
    ) -> None:
        self.settings = settings
        self.stop = stop
        self.contact_force_n = contact_force_n
        self._period_s = period_s
        self._interval_s = period_s / settings.frames_per_period
        self.monitor: DirtLevelMonitor | None = None
        self.dirt_start: float | None = None
        self._current_period = -1
        self._offsets_s: list[float] = []
        self._period_start_t = 0.0
        self._next_approach_t = self._interval_s
        self._frame_index = 0
        self._localized = False
        self._tool = None
        self._contacts: list[tuple[np.ndarray, float]] = []
        self._last_xy: np.ndarray | None = None
        self._pixel_xy: np.ndarray | None = None
        self._work_m: np.ndarray | None = None
        self._queued: collections.deque[tuple[np.ndarray, bool]] = collections.deque()

    def localize(self, world: World) -> float:
        """Park the arm, find B_w and return the dirt level before wiping."""
        world.park_arm()
        frame = self.capture(world)
        # Calibrate the colour on the rendered table away from the dirt: the robot knows
        # the dirt's colour (the paper specifies pink sand) but not how its table renders.
        colour: DirtColour = derive_dirt_colour(table_colour(frame.rgb, frame.table_mask), DIRT_RGB, VISIBLE_MASS)
        self.monitor = DirtLevelMonitor(colour, min_visible_fraction=self.settings.min_visible_fraction)
        found = self.monitor.localize(frame.rgb, frame.image_from_table)
        if isinstance(found, NoDirtFound):
            raise BootstrapError(f"head camera: {found}")
        self.dirt_start = self.monitor.observe(frame.rgb, frame.image_from_table).dirt_level
        # Localise again: that restarts the periods, so the start frame is not period 1's.
        self.monitor.localize(frame.rgb, frame.image_from_table)
        self._localized = True
        return float("nan") if self.dirt_start is None else float(self.dirt_start)

    # -- TrialObserver
    def start(self, world: World) -> None:
        """Called at the start pose: schedule the frames."""
        if self.monitor is None or not self._localized:
            raise RuntimeError("CameraDirtSensor: localize() before each trial")
        self._localized = False  # the surface memory and its survival curve belong to this trial
        # The period's frames end at one of its last two control steps: the period's first
        # step lies up to dt after its start, so its last one lies more than P - 2 dt after
        # its first; frame k of n is due k * (P - 2 dt) / n after the first step.
        n = self.settings.frames_per_period
        usable = self._period_s - 2.0 * world.config.control_dt_s
        self._offsets_s = [(k + 1) * usable / n for k in range(n)]
        self._current_period = -1
        self._next_approach_t = self._interval_s
        self._tool = tool_footprint(world.spec)
        self._contacts = []
        self._last_xy = None
        self._pixel_xy = None
        self._work_m = None
        self._queued.clear()

    def step(self, world: World, t_s: float, period: int) -> None:
        """Take a frame when one is due: at a steady rate during the approach and the periods."""
        xy = world.tcp_position()[:2].copy()
        if self._last_xy is not None and float(np.linalg.norm(world.last_wrist_force)) > self.contact_force_n:
            self._contacts.append((xy, float(np.linalg.norm(xy - self._last_xy))))
        self._last_xy = xy
        if period < 0:
            if t_s + 1e-9 >= self._next_approach_t:
                self._observe(world, reading=False)
                self._next_approach_t += self._interval_s
            return
        if period != self._current_period:
            self._current_period, self._period_start_t, self._frame_index = period, t_s, 0
        offsets = self._offsets_s
        if self._frame_index < len(offsets) and t_s - self._period_start_t + 1e-9 >= offsets[self._frame_index]:
            self._frame_index += 1
            reading = self._frame_index > len(offsets) - self.settings.reading_frames
            self._observe(world, reading)

    def _observe(self, world: World, reading: bool) -> None:
        """Request a frame of the scene now, with the tool's work up to now; take in the frames drawn before it.

        The frame is drawn while the physics goes on (`HeadCamera.request`), and the
        monitor takes it in when the next one is requested or the period ends: one frame
        behind, in order, with the work snapshot of its own instant.
        """
        width, height = self.settings.frame_px
        image_from_table = world.camera.request((width, height))
        if self._pixel_xy is None:
            self._pixel_xy = pixel_table_points(image_from_table, (height, width))
            self._work_m = np.zeros((height, width))
        if self._contacts:
            centres = np.asarray([c for c, _ in self._contacts])
            slid = np.asarray([d for _, d in self._contacts])
            slid_over = exposure(self._pixel_xy, centres, slid, self._tool).reshape(self._work_m.shape)
            slid_over[slid_over < MIN_SLIDING_M] = 0.0  # the FFT's rounding off the path, not sliding
            self._work_m += slid_over
            self._contacts = []
        self._queued.append((self._work_m.copy(), reading))
        self._take_in(world, keep=1)

    def _take_in(self, world: World, keep: int = 0) -> None:
        """Feed the monitor every requested frame but the newest ``keep``, in order."""
        while len(self._queued) > keep:
            frame = world.camera.collect()
            work, reading = self._queued.popleft()
            self.monitor.observe(frame.rgb, frame.image_from_table, frame.table_mask, reading=reading, work_m=work)

    def capture(self, world: World):
        """A head-camera frame at the sensor's resolution (`CameraSensorSettings.frame_px`)."""
        return world.camera.capture(self.settings.frame_px)

    def end_period(self, world: World, period: int) -> dict[str, float | None]:
        """The period's d_max,i (None if every frame was unreadable), once its frames are taken in."""
        self._take_in(world)
        return {"dirt_camera": self.monitor.end_period()}

    @property
    def dirt_box_m(self) -> tuple[float, float, float, float]:
        """Where the camera localised the dirt: B_w as (x_min, y_min, x_max, y_max), m, world."""
        box = self.monitor.world_box
        return (box.x_min, box.y_min, box.x_max, box.y_max)

    def converged(self) -> bool:
        """Eq. (1) (`StopRule`) on the camera's period values."""
        return self.stop.converged(self.monitor.period_values)

    @property
    def frames_skipped(self) -> int:
        """Frames that were empty or corrupt and so skipped."""
        return 0 if self.monitor is None else self.monitor.frames_skipped
