"""Head-camera frames and videos of a wiping trial (`wipe --frames DIR`, `--video FILE.mp4`)."""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

import cv2

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.files import atomic_path, make_output_dir, write_atomically

VIDEO_FPS = 10.0


class MediaRecorder:
    """A trial observer that saves one head-camera PNG per period and/or an MP4 video.

    Use it as a context manager around the whole experiment: entering creates the
    frames folder and the video's private temporary file, so an output that cannot be
    written fails before the first simulated step; leaving publishes the video under
    its name (atomically) if the block succeeded and discards it otherwise.  Frames
    are written atomically, one PNG per period.  The video is rendered at `VIDEO_FPS`
    frames per simulated second and plays in real time.
    """

    def __init__(self, frames_dir: Path | None = None, video_path: Path | None = None) -> None:
        self.frames_dir = frames_dir
        self.video_path = video_path
        self.saved_frames: list[Path] = []
        self._writer: cv2.VideoWriter | None = None
        self._video_temporary: Path | None = None
        self._outputs = ExitStack()
        self._next_video_t = 0.0

    def __enter__(self) -> MediaRecorder:
        if self.frames_dir is not None:
            make_output_dir("--frames", self.frames_dir)
        if self.video_path is not None:
            try:
                self._video_temporary = self._outputs.enter_context(atomic_path(self.video_path))
            except OSError as error:
                raise BadInput(f"--video {self.video_path}: cannot write there ({error.strerror or error})") from None
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
        self._outputs.__exit__(*exc_info)  # publishes the video, or discards it after an error

    def start(self, world) -> None:
        """Open the video writer once the arm is at its start pose."""
        if self._video_temporary is not None:
            cfg = world.camera.config
            self._writer = cv2.VideoWriter(
                str(self._video_temporary), cv2.VideoWriter_fourcc(*"mp4v"), VIDEO_FPS, (cfg.width_px, cfg.height_px)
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
            ok, png = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            if not ok:
                raise BootstrapError(f"--frames: could not encode {path}")
            write_atomically(path, png.tobytes())
            self.saved_frames.append(path)
        return {}

    def close(self) -> None:
        """Finish the video file (it is published when the context is left)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
