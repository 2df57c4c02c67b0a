"""Scratch memory reused across frames, and the checks of array arguments."""

from __future__ import annotations

import math

import numpy as np


class FrameBuffers:
    """Reusable uint8 scratch memory for the per-frame image work, by buffer name.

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


def mask_u8(mask: np.ndarray, name: str) -> np.ndarray:
    """A (H, W) bool or uint8 mask as a uint8 view; TypeError/ValueError naming ``name`` otherwise."""
    if not isinstance(mask, np.ndarray) or mask.dtype not in (np.bool_, np.uint8):
        raise TypeError(f"{name}: {describe(mask)}: expected an (H, W) bool array")
    if mask.ndim != 2:
        raise ValueError(f"{name}: {describe(mask)}: expected an (H, W) bool array")
    return mask.view(np.uint8)


def describe(value: object) -> str:
    """An argument for an error message: an array's shape and dtype, else its type."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}, dtype {value.dtype}"
    return f"{type(value).__name__}"
