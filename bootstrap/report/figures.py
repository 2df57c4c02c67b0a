"""Saving a matplotlib figure as a PNG: atomically and never through a symlink (`bootstrap.files`)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from bootstrap.files import write_atomically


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
