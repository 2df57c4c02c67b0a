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
