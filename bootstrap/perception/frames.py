"""Which frames can be read: the problems that make the monitor skip a frame, and the RGB view of a good one."""

from __future__ import annotations

import enum

import numpy as np


class FrameProblem(str, enum.Enum):
    """Why a frame gave no dirt level (the monitor skips it and counts it)."""

    NO_IMAGE = "no_image"
    WRONG_SHAPE = "wrong_shape"
    WRONG_DTYPE = "wrong_dtype"
    NOT_FINITE = "not_finite"
    UNIFORM = "uniform"
    BOX_NOT_IN_VIEW = "box_not_in_view"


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


def as_rgb_u8(image: np.ndarray) -> np.ndarray:
    """The RGB channels of a usable frame as uint8 (a view for uint8 RGB)."""
    rgb = image[:, :, :3]
    if image.dtype == np.uint8:
        return rgb
    return np.rint(rgb * 255.0).astype(np.uint8)
