"""The dirt-level skill over a wiping experiment: eq. (20) per frame, eq. (21) per period, eq. (1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bootstrap.perception.arrays import FrameBuffers
from bootstrap.perception.boxes import PixelBox, WorldBox
from bootstrap.perception.colours import DirtColour
from bootstrap.perception.convergence import levels_converged
from bootstrap.perception.counting import count_in_region, inset_polygon, polygon_area, polygon_mask, raster_window
from bootstrap.perception.frames import FrameProblem, as_rgb_u8, frame_problem
from bootstrap.perception.homography import HORIZON_PROBLEM, check_homography, outline_to_world, straddles_horizon, transform_points
from bootstrap.perception.segmentation import MIN_BLOB_AREA_PX, largest_blob_box, largest_blob_outline, segment_dirt
from bootstrap.perception.surface_memory import SurfaceMemory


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
        """Whether the frame gave no dirt level (``problem`` is set)."""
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
        self._memory: SurfaceMemory | None = None
        self._period_values: list[float | None] = []
        self._period_max: float | None = None
        self.frames_observed = 0
        self.frames_skipped = 0
        self._skips: dict[FrameProblem, int] = {}

    # -- localisation
    def localize(self, image_rgb: np.ndarray, H_image_from_table: np.ndarray) -> WorldBox | NoDirtFound:
        """Find B_w from a clean frame: the world bounds of the largest blob's outline (`outline_to_world`).

        B_w is the world-aligned box of the dirt patch O, the box the ground truth uses.
        Returns the `WorldBox` (also kept as ``world_box``, with B_i as ``pixel_box``;
        periods restart), or a `NoDirtFound` when the frame shows no dirt patch (a frame
        of one colour included).  A frame that is no image (None, wrong shape or dtype,
        NaN) or a malformed homography raises ValueError: localisation needs one good frame.
        """
        h = check_homography(H_image_from_table)
        problem = frame_problem(image_rgb)
        if problem is not None and problem[0] is FrameProblem.UNIFORM:
            return NoDirtFound(problem[1])
        if problem is not None:
            raise ValueError(f"localize: frame unusable: {problem[1]}")
        mask = segment_dirt(as_rgb_u8(image_rgb), self.colour, self._buffers)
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
        quad = transform_points(self.world_box.corners(), h, "the dirt box")
        window = raster_window(inset_polygon(quad, 0.5), mask.shape[1], mask.shape[0])
        self._memory = None
        if window is not None:
            x0, y0, x1, y1 = window
            self._memory = SurfaceMemory(window, mask[y0:y1, x0:x1].astype(np.uint8))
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
        """d_i(t) of one frame, eq. (20), over B_w projected into it; an unreadable frame is skipped and counted.

        Parameters
        ----------
        image_rgb : (H, W, 3) or (H, W, 4) frame, uint8 or float in [0, 1] (`frame_problem`).
        H_image_from_table : (3, 3) homography from table-plane metres to pixels.
        visible : (H, W) bool, False where the robot's own body hides the surface; the
            hidden box pixels then count from the `SurfaceMemory`.
        reading : False: the frame only refreshes the memory and is no reading of eq. (21).
        work_m : (H, W) float, how far the tool has slid over each pixel so far (m, never
            decreasing); without it a hidden pixel keeps its last seen state.
        """
        if self.world_box is None:
            raise RuntimeError("DirtLevelMonitor.observe: call localize() on a clean frame first")
        h = check_homography(H_image_from_table)
        self.frames_observed += 1
        problem = frame_problem(image_rgb)
        if problem is not None:
            return self._skip(*problem)
        rgb = as_rgb_u8(image_rgb)
        corners = self.world_box.corners()
        if straddles_horizon(corners, h):
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, f"the dirt box: {HORIZON_PROBLEM}")
        quad = transform_points(corners, h, "the dirt box")
        inset = inset_polygon(quad, 0.5)
        window = raster_window(inset, rgb.shape[1], rgb.shape[0])
        if window is None:
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, "the box projects outside the image")
        x0, y0, x1, y1 = window
        # Only the box's window is segmented: the per-pixel test needs nothing outside it.
        mask = segment_dirt(rgb[y0:y1, x0:x1], self.colour, self._buffers)
        region = polygon_mask(inset, window, self._buffers)
        dirt_px, box_px = count_in_region(mask.view(np.uint8), region, self._buffers)
        if box_px == 0 or box_px < self.min_visible_fraction * polygon_area(quad):
            return self._skip(FrameProblem.BOX_NOT_IN_VIEW, f"only {box_px} px of the box are in the image")
        raw = dirt_px / box_px
        level, visible_share = raw, None
        if visible is not None:
            visible_arr = np.asarray(visible, dtype=bool)
            if visible_arr.shape != rgb.shape[:2]:
                raise ValueError(f"observe: visible mask {visible_arr.shape}: must match the frame {rgb.shape[:2]}")
            if self._memory is None or self._memory.window != window:
                # The camera moved (or localisation saw no box): nothing seen dirty yet.
                self._memory = SurfaceMemory(window, np.zeros((y1 - y0, x1 - x0), np.uint8))
            seen = visible_arr[y0:y1, x0:x1]
            work = None
            if work_m is not None:
                work_array = np.asarray(work_m, dtype=float)
                if work_array.shape != rgb.shape[:2]:
                    raise ValueError(f"observe: work_m {work_array.shape}: must match the frame {rgb.shape[:2]}")
                work = work_array[y0:y1, x0:x1]
            inside = region.view(bool)
            dirt_px = self._memory.update(mask, seen, inside, work)
            level = dirt_px / box_px
            visible_share = float(np.count_nonzero(seen & inside)) / box_px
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
