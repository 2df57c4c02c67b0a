"""A render server: the head camera's frames drawn in a second process, beside the physics.

The server is one process per Python process (started on first use, with the spawn
method, so no PyBullet state crosses a fork) holding its own DIRECT client with a mirror
of the world's visible scene: the table and the arm with its held object, loaded from
the same URDF text.  For each frame the world sends the arm's joint angles and the dirt
mass grid; the server poses the mirror, renders with the TinyRenderer, paints the dirt
(`bootstrap.sim.camera.paint_dirt`) and sends the image and table mask back.  The frames
are the same pixels the world's own client would render (tested), so the camera's
readings do not change; the physics goes on while a frame is drawn.

If the server cannot start (one core, or a process that may not have children), the
camera renders in its own client; `render_server` then returns None.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import signal
import tempfile
from dataclasses import dataclass
from multiprocessing import resource_tracker
from pathlib import Path
from typing import Any

import numpy as np

DISABLE_ENV = "WIPE_BOOTSTRAP_RENDER_SERVER"
"""Set to ``0`` to render every frame in the world's own process."""


@dataclass(frozen=True)
class MirrorScene:
    """What the server needs to rebuild a world's visible scene (world frame, SI units).

    ``urdf`` is the arm's URDF text with the held object (`bootstrap.sim.arm_model.arm_urdf`);
    ``joints`` the arm's joint indices whose angles each frame carries; the table is a box
    of ``table_half_extents_m`` at ``table_position_m`` in ``table_rgba``; ``view`` and
    ``projection`` are the camera's PyBullet matrices.
    """

    urdf: str
    joints: tuple[int, ...]
    table_half_extents_m: tuple[float, float, float]
    table_position_m: tuple[float, float, float]
    table_rgba: tuple[float, float, float, float]
    view: tuple[float, ...]
    projection: tuple[float, ...]
    dirt_opacity: float


class RenderServer:
    """The client side: send scenes and frame requests, receive frames in order."""

    def __init__(self) -> None:
        context = multiprocessing.get_context("spawn")
        self._conn, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(child,), name="wipe-bootstrap-render", daemon=True)
        # A terminal's Ctrl-C goes to the whole process group; the server inherits SIGINT
        # blocked (from its first instruction on, through its imports), so only the client
        # sees it, unwinds and closes the server: no second traceback on the terminal.
        # The resource tracker first: starting it unblocks SIGINT in this thread.
        resource_tracker.ensure_running()
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            self._process.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        child.close()
        self._scene_id = 0
        self._in_flight = 0

    def load(self, scene: MirrorScene) -> int:
        """Replace the mirrored scene (asynchronously); returns its id for `submit`."""
        self._scene_id += 1
        self._conn.send(("scene", self._scene_id, scene))
        return self._scene_id

    def submit(
        self, scene_id: int, joints_rad: np.ndarray, mass: np.ndarray, size_px: tuple[int, int], image_from_grid: np.ndarray
    ) -> None:
        """Ask for a frame of scene ``scene_id`` with the arm at ``joints_rad`` and the dirt ``mass`` (ny, nx)."""
        self._conn.send(("frame", scene_id, np.asarray(joints_rad, float), mass.astype(np.float32), size_px, image_from_grid))
        self._in_flight += 1

    def receive(self) -> tuple[np.ndarray, np.ndarray]:
        """The oldest requested frame: painted RGB (H, W, 3) uint8 and the table mask (H, W) bool."""
        reply = self._conn.recv()
        self._in_flight -= 1
        if reply[0] == "error":
            raise RuntimeError(f"render server: {reply[1]}")
        return reply[1], reply[2]

    def close(self) -> None:
        """Stop the server process."""
        try:
            self._conn.send(("stop",))
        except (OSError, EOFError):
            pass
        self._process.join(timeout=2.0)
        if self._process.is_alive():
            self._process.terminate()
        self._conn.close()


_SERVER: RenderServer | None = None
_UNAVAILABLE = False


def render_server() -> RenderServer | None:
    """This process's render server, started on first call; None where it cannot or should not run."""
    global _SERVER, _UNAVAILABLE
    if os.environ.get(DISABLE_ENV, "1") == "0":  # read on every call: a sweep point sets it for its own time
        return None
    if _SERVER is not None or _UNAVAILABLE:
        return _SERVER
    if (os.cpu_count() or 1) < 2:
        _UNAVAILABLE = True
        return None
    try:
        _SERVER = RenderServer()
    except (OSError, AssertionError, RuntimeError):  # e.g. "daemonic processes are not allowed to have children"
        _UNAVAILABLE = True
        return None
    atexit.register(_SERVER.close)
    return _SERVER


def _serve(conn: Any) -> None:
    """The server's loop (in the child process): build scenes, render frames, until the pipe closes.

    A client that died (SIGKILL) while a frame was drawn leaves a broken pipe for the
    reply: the server then ends quietly, as at the end of its requests.
    """
    from bootstrap.sim.bullet import pybullet
    from bootstrap.sim.camera import paint_dirt

    client = pybullet.connect(pybullet.DIRECT)
    scenes: dict[int, tuple[int, int, MirrorScene]] = {}
    with tempfile.TemporaryDirectory(prefix="wipe-bootstrap-render-") as tmp:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                return
            kind = message[0]
            if kind == "stop":
                return
            try:
                if kind == "scene":
                    _, scene_id, scene = message
                    scenes.clear()
                    pybullet.resetSimulation(physicsClientId=client)
                    shape = pybullet.createCollisionShape(
                        pybullet.GEOM_BOX, halfExtents=list(scene.table_half_extents_m), physicsClientId=client
                    )
                    visual = pybullet.createVisualShape(
                        pybullet.GEOM_BOX, halfExtents=list(scene.table_half_extents_m),
                        rgbaColor=list(scene.table_rgba), physicsClientId=client,
                    )
                    table = pybullet.createMultiBody(
                        0, shape, visual, basePosition=list(scene.table_position_m), physicsClientId=client
                    )
                    path = Path(tmp) / f"scene_{scene_id}.urdf"
                    path.write_text(scene.urdf)
                    arm = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
                    scenes[scene_id] = (table, arm, scene)
                    continue
                _, scene_id, joints, mass, (width, height), image_from_grid = message
                table, arm, scene = scenes[scene_id]
                for joint, angle in zip(scene.joints, joints):
                    pybullet.resetJointState(arm, joint, float(angle), physicsClientId=client)
                _, _, rgba, _, segmentation = pybullet.getCameraImage(
                    width, height, list(scene.view), list(scene.projection),
                    renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client,
                )
                rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
                table_mask = np.asarray(segmentation).reshape(height, width) == table
                painted = paint_dirt(rgb, table_mask, mass, image_from_grid, opacity=scene.dirt_opacity)
                reply = ("frame", painted, table_mask)
            except Exception as error:  # reported to the caller, who raises it
                if kind != "frame":
                    continue
                reply = ("error", f"{type(error).__name__}: {error}")
            try:
                conn.send(reply)
            except OSError:  # the client is gone
                return
