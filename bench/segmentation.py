"""Benchmark of the dirt-level skill's per-frame work: HSV segmentation + eq. (20) at 320 x 240.

One synthetic frame like the head camera's (oblique view of the wood table as
TinyRenderer shades it, an irregular patch of pink sand alpha-blended onto it, a grey arm
over part of the box, background above the table) is processed repeatedly with reused
buffers.  Prints, as medians over ``--repeats`` runs interleaved in the same process
(these machines are noisy):

* frames/s of full-frame `segment_dirt` + `dirt_level` (target >= 500), B_w localised on
  the same scene without the arm;
* frames/s of `DirtLevelMonitor.observe`, which validates the frame and segments only
  the box's window;
* the baseline, a bare `cv2.cvtColor` RGB -> HSV of the same frame, and the ratio of the
  full-frame time to it.

    python bench/segmentation.py [--repeats 7] [--frames 500] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.perception import (  # noqa: E402
    PINK_SAND_RGB,
    DirtLevelMonitor,
    FrameBuffers,
    WorldBox,
    derive_dirt_colour,
    dirt_level,
    segment_dirt,
    world_box_to_image,
)

WIDTH, HEIGHT = 320, 240
RENDERED_TABLE_RGB = (148, 107, 71)  # TinyRenderer's lit top face of the world's wood table
TABLE_FRONT_RGB = (118, 85, 57)
BACKGROUND_RGB = (178, 190, 204)
ARM_RGB = (191, 191, 199)


def oblique_homography() -> np.ndarray:
    """H_image_from_table of a head-like camera: f = 420 px, 0.9 m above the table, tilted 40 deg."""
    k = np.array([[420.0, 0.0, (WIDTH - 1) / 2], [0.0, 420.0, (HEIGHT - 1) / 2], [0.0, 0.0, 1.0]])
    t = np.radians(40.0)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, -np.cos(t), -np.sin(t)], [0.0, np.sin(t), -np.cos(t)]])
    centre = np.array([0.0, -0.9 * np.tan(t), 0.9])
    h = k @ np.column_stack([rotation[:, 0], rotation[:, 1], -rotation @ centre])
    return h / h[2, 2]


def rendered_frame(rng: np.random.Generator, h: np.ndarray, with_arm: bool) -> tuple[np.ndarray, WorldBox]:
    """A (240, 320, 3) uint8 frame and the world box of its dirt patch (cells of 2 mm)."""
    frame = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    frame[:] = BACKGROUND_RGB
    table = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.35], [-0.3, 0.35]])
    table_px = cv2.perspectiveTransform(table.reshape(-1, 1, 2), h).reshape(-1, 2)
    front = table_px[:2] + (0.0, 25.0)
    cv2.fillConvexPoly(frame, np.rint(np.vstack([table_px[:2], front[::-1]])).astype(np.int32), TABLE_FRONT_RGB)
    table_mask = np.zeros((HEIGHT, WIDTH), np.uint8)
    cv2.fillConvexPoly(table_mask, np.rint(table_px).astype(np.int32), 1)
    frame[table_mask > 0] = RENDERED_TABLE_RGB
    # Irregular patch 16 x 10 cm of mass 0.75-1 on a 2 mm grid, origin at (-0.1, -0.05) m.
    ny, nx = 60, 100
    yy, xx = np.mgrid[0:ny, 0:nx].astype(float)
    u, v = (xx - 50) / 40, (yy - 30) / 25
    boundary = 1 + 0.06 * np.cos(3 * np.arctan2(v, u) + rng.uniform(0, 2 * np.pi))
    mass = np.where(np.hypot(u, v) <= boundary, rng.uniform(0.75, 1.0, (ny, nx)), 0.0).astype(np.float32)
    grid_to_table = np.array([[0.002, 0.0, -0.1 + 0.001], [0.0, 0.002, -0.05 + 0.001], [0.0, 0.0, 1.0]])
    alpha = cv2.warpPerspective(mass, h @ grid_to_table, (WIDTH, HEIGHT), flags=cv2.INTER_LINEAR) * table_mask
    out = frame.astype(np.float32)
    out += alpha[:, :, None] * (np.asarray(PINK_SAND_RGB, np.float32) - out)
    frame = np.clip(out + 0.5, 0, 255).astype(np.uint8)
    if with_arm:
        # A grey band reaching over part of the box from the top of the image.
        u, v = cv2.perspectiveTransform(np.array([[[0.03, 0.0]]]), h).reshape(2)
        arm = np.array([[u - 20, 0], [u + 20, 0], [u + 30, v], [u - 6, v]])
        cv2.fillConvexPoly(frame, np.rint(arm).astype(np.int32), ARM_RGB)
    rows, cols = np.nonzero(mass > 0.4)
    lo = (-0.1 + 0.002 * float(cols.min()), -0.05 + 0.002 * float(rows.min()))
    box = WorldBox(*lo, -0.1 + 0.002 * float(cols.max() + 1), -0.05 + 0.002 * float(rows.max() + 1))
    return frame, box


def per_frame_s(work, frames: int) -> float:
    """Mean wall time (s) of one call of ``work`` over ``frames`` calls (after one warm-up)."""
    work()
    started = time.perf_counter()
    for _ in range(frames):
        work()
    return (time.perf_counter() - started) / frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    h = oblique_homography()
    clean, truth_box = rendered_frame(np.random.default_rng(np.random.SeedSequence(args.seed)), h, with_arm=False)
    frame, _ = rendered_frame(np.random.default_rng(np.random.SeedSequence(args.seed)), h, with_arm=True)
    colour = derive_dirt_colour(RENDERED_TABLE_RGB, PINK_SAND_RGB, 0.4)
    buffers = FrameBuffers()
    monitor = DirtLevelMonitor(colour)
    world_box = monitor.localize(clean, h)
    if not isinstance(world_box, WorldBox):
        raise SystemExit(f"bench frame: {world_box}")
    quad = world_box_to_image(world_box, h)
    hsv = np.empty_like(frame)

    def full_frame() -> float:
        return dirt_level(segment_dirt(frame, colour, buffers), quad, buffers)

    def windowed() -> None:
        monitor.observe(frame, h)

    def baseline() -> None:
        cv2.cvtColor(frame, cv2.COLOR_RGB2HSV_FULL, dst=hsv)

    full_s, window_s, base_s = [], [], []
    for _ in range(args.repeats):
        full_s.append(per_frame_s(full_frame, args.frames))
        window_s.append(per_frame_s(windowed, args.frames))
        base_s.append(per_frame_s(baseline, args.frames))
    reading = monitor.observe(frame, h)
    full, window, base = (statistics.median(v) for v in (full_s, window_s, base_s))
    ratios = [f / b for f, b in zip(full_s, base_s)]
    print(
        f"frame {WIDTH}x{HEIGHT}, {args.repeats} repeats x {args.frames} frames, "
        f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads"
    )
    print(f"thresholds for the rendered table {RENDERED_TABLE_RGB}: {colour}")
    print(f"B_w {world_box}")
    print(f"truth box of mass > 0.4 {truth_box}")
    print(f"box B_i^t: {reading.box_px} px, d = {full_frame():.3f} with the arm over part of it")
    print(f"segmentation + eq. (20), full frame   median {1 / full:7.0f} frames/s  ({full * 1e6:4.0f} us), target 500")
    print(f"DirtLevelMonitor.observe (box window) median {1 / window:7.0f} frames/s  ({window * 1e6:4.0f} us)")
    print(f"baseline bare cv2.cvtColor RGB->HSV   median {1 / base:7.0f} frames/s  ({base * 1e6:4.0f} us)")
    print(f"ratio full frame / cvtColor           median {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
