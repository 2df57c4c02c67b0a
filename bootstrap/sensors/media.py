"""Head-camera frames and videos of a wiping trial (`wipe --frames DIR`, `--video FILE.mp4`)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from bootstrap.errors import BootstrapError

VIDEO_FPS = 10.0


class MediaRecorder:
    """A trial observer that saves one head-camera PNG per period and/or an MP4 video.

    The video is rendered at `VIDEO_FPS` frames per simulated second and plays in real time.
    """

    def __init__(self, frames_dir: Path | None = None, video_path: Path | None = None) -> None:
        self.frames_dir = frames_dir
        self.video_path = video_path
        self.saved_frames: list[Path] = []
        self._writer: cv2.VideoWriter | None = None
        self._next_video_t = 0.0

    def start(self, world) -> None:
        """Open the outputs once the arm is at its start pose."""
        if self.frames_dir is not None:
            self.frames_dir.mkdir(parents=True, exist_ok=True)
        if self.video_path is not None:
            cfg = world.camera.config
            self._writer = cv2.VideoWriter(
                str(self.video_path), cv2.VideoWriter_fourcc(*"mp4v"), VIDEO_FPS, (cfg.width_px, cfg.height_px)
            )
            if not self._writer.isOpened():
                raise BootstrapError(f"--video {self.video_path}: OpenCV cannot open an MP4 writer here")
            self._next_video_t = 0.0
            self._write_video_frame(world)

    def step(self, world, t_s: float, period: int) -> None:
        """Add a video frame when one is due."""
        if self._writer is not None and t_s + 1e-9 >= self._next_video_t:
            self._write_video_frame(world)

    def _write_video_frame(self, world) -> None:  # only called while the writer is open
        frame = world.camera.capture()
        self._writer.write(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
        self._next_video_t += 1.0 / VIDEO_FPS

    def end_period(self, world, period: int) -> dict:
        """Save the period's PNG."""
        if self.frames_dir is not None:
            path = self.frames_dir / f"{world.spec.id}_period_{period + 1:02d}.png"
            rgb = world.camera.capture().rgb
            if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
                raise BootstrapError(f"--frames: could not write {path}")
            self.saved_frames.append(path)
        return {}

    def close(self) -> None:
        """Finish the video file."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None


def read_video_frames(path: Path) -> np.ndarray:
    """All frames of a video as (N, H, W, 3) RGB uint8 (for tests and tools)."""
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    capture.release()
    return np.asarray(frames)
