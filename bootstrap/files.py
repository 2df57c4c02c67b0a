"""Output paths the user names (``--frames``, ``--video``, ``--plot``, ``--out``), checked before any work.

Each check raises `BadInput` with one line naming the option, the path and what is
wrong, and creates nothing: the command that asked fails before its first simulated step.
"""

from __future__ import annotations

from pathlib import Path

from bootstrap.errors import BadInput


def check_output_dir(option: str, path: Path) -> Path:
    """``path`` for ``option`` if it is a directory or can be created as one (nothing is created)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BadInput(f"{option} {path}: exists and is not a directory")
    parent = next((p for p in path.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise BadInput(f"{option} {path}: {parent} is not a directory")
    return path


def check_video_path(path: Path) -> Path:
    """``--video``: an .mp4 file in an existing directory."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise BadInput(f"--video {path}: must end in .mp4")
    if not path.parent.is_dir():
        raise BadInput(f"--video {path}: directory {path.parent} does not exist")
    if path.is_dir():
        raise BadInput(f"--video {path}: is a directory")
    return path
