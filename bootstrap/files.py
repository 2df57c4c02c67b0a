"""Output paths: the checks of the paths a user names, and the one atomic-write helper.

The checks (``--frames``, ``--video``, ``--plot``, ``--out``) raise `BadInput` with one
line naming the option, the path and what is wrong, and create nothing, so the command
that asked fails before its first simulated step.

Every file the package writes (a run's telemetry, plots, frames, videos) goes through
`write_atomically` or `atomic_path`: the bytes land in a temporary of a random name,
created with ``O_CREAT | O_EXCL | O_NOFOLLOW`` in the target's own folder (so a file or
symlink planted there is never opened), and are renamed over the target with
`os.replace` (which replaces a name and never follows one).  A symlink at the target
itself is refused.  A reader sees the old file or the new one, never half of one.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from bootstrap.errors import BadInput

_WRITE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


def _writable(path: Path) -> bool:
    """Whether this process may create entries in the folder ``path`` (False on a read-only mount)."""
    return os.access(path, os.W_OK | os.X_OK)


def check_output_dir(option: str, path: Path) -> Path:
    """``path`` for ``option`` if it is a directory or can be created as one (nothing is created).

    A symlink to a folder is accepted (the user named it); a dangling one is not.
    """
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise BadInput(f"{option} {path}: a symbolic link to nothing")
    if path.exists() and not path.is_dir():
        raise BadInput(f"{option} {path}: exists and is not a directory")
    existing = path if path.exists() else next((p for p in path.parents if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise BadInput(f"{option} {path}: {existing} is not a directory")
    if existing is not None and not _writable(existing):
        raise BadInput(f"{option} {path}: cannot write into {existing} (read-only or not permitted)")
    return path


def check_video_path(path: Path) -> Path:
    """``--video``: an .mp4 file (not a symlink) in an existing directory this process may write into."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise BadInput(f"--video {path}: must end in .mp4")
    return check_output_file("--video", path)


def make_output_dir(option: str, path: Path) -> Path:
    """Create ``option``'s folder (and its parents) now, before any work; `BadInput` if it cannot be."""
    path = check_output_dir(option, path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BadInput(f"{option} {path}: cannot create it ({error.strerror or error})") from None
    return path


def temporary_name(name: str) -> str:
    """A fresh unguessable name beside ``name`` (hidden, ``.tmp``)."""
    return f".{name}.{secrets.token_hex(8)}.tmp"


def is_temporary_of(entry: str, name: str) -> bool:
    """Whether ``entry`` is a `temporary_name` of ``name`` (one a kill left before its rename)."""
    return re.fullmatch(rf"\.{re.escape(name)}\.[0-9a-f]{{16}}\.tmp", entry) is not None


def _open_folder(folder: Path, follow_link: bool) -> int:
    flags = os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC | (0 if follow_link else os.O_NOFOLLOW)
    try:
        return os.open(folder, flags)
    except OSError as error:
        if not follow_link and os.path.islink(folder):
            raise BadInput(f"{folder}: a symbolic link; refusing to write through it") from None
        raise error


def _refuse_symlink(folder_fd: int, path: Path) -> None:
    try:
        info = os.stat(path.name, dir_fd=folder_fd, follow_symlinks=False)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(info.st_mode):
        raise BadInput(f"{path}: a symbolic link; refusing to write through it (remove it or write elsewhere)")


def write_atomically(path: Path, data: bytes, *, follow_folder_link: bool = True) -> None:
    """Write ``data`` to ``path`` through a fresh temporary in its folder, fsync, rename over ``path``.

    The rename and the folder are fsynced too, so the file is durable once this returns.

    Parameters
    ----------
    path
        The target; an existing symlink there is refused.
    data
        The file's bytes.
    follow_folder_link
        Whether ``path``'s folder may itself be a symlink (a folder the user named may
        be; a run's own ``telemetry/`` may not).

    Raises
    ------
    BadInput
        ``path`` (or, with ``follow_folder_link=False``, its folder) is a symlink.
    OSError
        The write failed (a full disk, a read-only mount); the target is unchanged and
        the temporary removed.
    """
    path = Path(path)
    folder_fd = _open_folder(path.parent, follow_folder_link)
    try:
        _refuse_symlink(folder_fd, path)
        temporary = temporary_name(path.name)
        fd = os.open(temporary, _WRITE_FLAGS, 0o666, dir_fd=folder_fd)
        try:
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view) :]
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(temporary, path.name, src_dir_fd=folder_fd, dst_dir_fd=folder_fd)
        except BaseException:
            os.unlink(temporary, dir_fd=folder_fd)  # our own fresh file, never the target
            raise
        os.fsync(folder_fd)  # the rename itself survives a power cut
    finally:
        os.close(folder_fd)


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path for writers that need a file name (OpenCV's video writer); published on success.

    Yields ``<folder>/.<name>.<random>.tmp/<name>`` inside a fresh folder of mode 0700
    (created with ``mkdir``, which never follows a planted name), which only this user
    can enter.  When the ``with`` block ends normally the file replaces ``path``
    (`os.replace`) and the private folder is removed; on an error both are removed and
    ``path`` is unchanged.

    Raises
    ------
    BadInput
        ``path`` is a symlink (checked before and again at the rename).
    """
    path = Path(path)
    folder_fd = _open_folder(path.parent, True)
    try:
        _refuse_symlink(folder_fd, path)
        private_name = temporary_name(path.name)
        os.mkdir(private_name, 0o700, dir_fd=folder_fd)
        private = path.parent / private_name
        try:
            yield private / path.name
            _refuse_symlink(folder_fd, path)
            os.replace(private / path.name, path)
            os.rmdir(private_name, dir_fd=folder_fd)
            os.fsync(folder_fd)
        except BaseException:
            shutil.rmtree(private, ignore_errors=True)
            raise
    finally:
        os.close(folder_fd)


def check_output_file(option: str, path: Path) -> Path:
    """``path`` for ``option`` if it can be written as a file (not a directory or a symlink) in an existing, writable directory."""
    path = Path(path)
    if path.is_symlink():
        raise BadInput(f"{option} {path}: a symbolic link; refusing to write through it")
    if path.is_dir():
        raise BadInput(f"{option} {path}: is a directory")
    if not path.parent.is_dir():
        missing = f"{path.parent} is not a directory" if path.parent.exists() else f"directory {path.parent} does not exist"
        raise BadInput(f"{option} {path}: {missing}")
    if not _writable(path.parent):
        raise BadInput(f"{option} {path}: cannot write into {path.parent} (read-only or not permitted)")
    return path
