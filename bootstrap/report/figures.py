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


LABEL_OFFSETS_PT = (
    (4, 4, "left", "bottom"), (-4, 4, "right", "bottom"), (4, -4, "left", "top"), (-4, -4, "right", "top"),
    (6, 0, "left", "center"), (-6, 0, "right", "center"), (0, 6, "center", "bottom"), (0, -6, "center", "top"),
    (4, 12, "left", "bottom"), (-4, 12, "right", "bottom"), (4, -12, "left", "top"), (-4, -12, "right", "top"),
)
"""Where `place_labels` tries a point's label, in order: offset (points) from the point and the text's alignment."""


def place_labels(ax: Any, marker_pt: float = 6.0) -> None:
    """Move each annotation of ``ax`` beside its point where it covers no other label, no point and stays inside the axes.

    Greedy, in drawing order: the first offset of `LABEL_OFFSETS_PT` that is free, else the one
    that overlaps least. Call it once the axes' limits and the figure's layout are final.
    ``marker_pt`` is the points' marker diameter (matplotlib's default scatter size).
    """
    import matplotlib.transforms as transforms

    labels = [text for text in ax.texts if hasattr(text, "xyann")]
    if not labels:
        return
    renderer = ax.figure.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    radius = marker_pt / 2 * ax.figure.dpi / 72
    points = [ax.transData.transform(label.xy) for label in labels]
    markers = [transforms.Bbox.from_extents(x - radius, y - radius, x + radius, y + radius) for x, y in points]
    placed: list[Any] = []

    def overlap(a, b) -> float:
        width = min(a.x1, b.x1) - max(a.x0, b.x0)
        height = min(a.y1, b.y1) - max(a.y0, b.y0)
        return max(0.0, width) * max(0.0, height)

    for k, label in enumerate(labels):
        best = None
        for dx, dy, ha, va in LABEL_OFFSETS_PT:
            label.xyann = (dx, dy)
            label.set_ha(ha)
            label.set_va(va)
            box = label.get_window_extent(renderer)
            outside = box.width * box.height - overlap(box, frame)
            cost = outside + sum(overlap(box, other) for other in placed)
            cost += sum(overlap(box, marker) for j, marker in enumerate(markers) if j != k)
            if best is None or cost < best[0]:
                best = (cost, dx, dy, ha, va)
            if cost == 0:
                break
        _, dx, dy, ha, va = best
        label.xyann = (dx, dy)
        label.set_ha(ha)
        label.set_va(va)
        placed.append(label.get_window_extent(renderer))
