"""Saving a matplotlib figure as a PNG: atomically and never through a symlink (`bootstrap.files`)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from bootstrap.files import write_atomically

LABEL_CHARS = 24
"""Longest object or target id drawn in a title, an annotation, a tick or a legend (ids run to 100 characters)."""


def short_label(text: str, limit: int = LABEL_CHARS) -> str:
    """``text`` cut to ``limit`` characters, an ellipsis in the middle, so a long id cannot push a figure's axes aside.

    Head and tail are kept: ids that differ only at their end (``..._1``, ``..._2``) stay apart.
    """
    if len(text) <= limit:
        return text
    head = (limit - 1) // 2
    return text[:head] + "\u2026" + text[len(text) - (limit - 1 - head):]


def save_figure(fig: Any, path: Path, dpi: int) -> Path:
    """Render ``fig`` to PNG bytes, write them to ``path`` with `write_atomically`, close ``fig``; returns ``path``."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    write_atomically(path, buffer.getvalue())
    return path
