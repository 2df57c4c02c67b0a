"""PyBullet, imported once without its build-time banner.

PyBullet prints "pybullet build time: ..." to the process's stderr on import; the CLI
promises one line on stderr for bad input, so the banner is swallowed here.  Every
module of `bootstrap.sim` imports ``pybullet`` from this module.
"""

from __future__ import annotations

import os
import sys


def _import_quietly():
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (e.g. captured): nothing to hide
        import pybullet as module

        return module
    sys.stderr.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        import pybullet as module
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
    return module


pybullet = _import_quietly()


def check_gui_available() -> None:
    """Raise BadInput if the PyBullet viewer cannot open (PyBullet would kill the process)."""
    from bootstrap.errors import BadInput

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise BadInput("--gui: no display to open the PyBullet viewer on (DISPLAY is not set); run without --gui")


def connect(gui: bool, view: tuple[float, float, float, tuple[float, float, float]] | None = None) -> int:
    """A new PyBullet client: DIRECT (headless), or the viewer looking as ``view`` says.

    ``view`` is (distance m, yaw deg, pitch deg, target xyz m) of the viewer's camera.
    """
    if not gui:
        return pybullet.connect(pybullet.DIRECT)
    from bootstrap.errors import BadInput

    check_gui_available()
    client = pybullet.connect(pybullet.GUI)
    if client < 0:
        raise BadInput("--gui: cannot open the PyBullet viewer here; run without --gui")
    pybullet.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0, physicsClientId=client)
    if view is not None:
        distance, yaw, pitch, target = view
        pybullet.resetDebugVisualizerCamera(distance, yaw, pitch, list(target), physicsClientId=client)
    return client
