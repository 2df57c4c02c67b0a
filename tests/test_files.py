"""Output paths and the one atomic-write helper: never through a symlink, never half a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from bootstrap import files
from bootstrap.errors import BadInput


def test_write_atomically_writes_the_bytes_and_leaves_no_temporary(tmp_path: Path) -> None:
    """The target holds exactly the bytes, with the umask's mode, and nothing else is left in its folder."""
    target = tmp_path / "out.bin"
    files.write_atomically(target, b"first")
    files.write_atomically(target, b"second")
    assert target.read_bytes() == b"second"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]


def test_a_symlink_at_the_target_is_refused_and_its_victim_untouched(tmp_path: Path) -> None:
    """A symlink where the file goes is BadInput naming it; the file it points to keeps its bytes."""
    victim = tmp_path / "victim"
    victim.write_bytes(b"precious")
    target = tmp_path / "out.png"
    target.symlink_to(victim)
    with pytest.raises(BadInput, match="out.png.*symbolic link"):
        files.write_atomically(target, b"data")
    with pytest.raises(BadInput, match="out.png.*symbolic link"):
        with files.atomic_path(target):
            pass
    assert victim.read_bytes() == b"precious" and target.is_symlink()


def test_a_symlink_planted_at_thetemporary_name_is_never_followed(tmp_path: Path, monkeypatch) -> None:
    """If the temporary name were guessed and a symlink planted there, creating it fails (O_EXCL|O_NOFOLLOW)."""
    victim = tmp_path / "victim"
    victim.write_bytes(b"precious")
    monkeypatch.setattr(files, "temporary_name", lambda name: f".{name}.guessed.tmp")
    (tmp_path / ".out.npz.guessed.tmp").symlink_to(victim)
    with pytest.raises(FileExistsError):
        files.write_atomically(tmp_path / "out.npz", b"data")
    with pytest.raises(FileExistsError):
        with files.atomic_path(tmp_path / "out.npz"):
            pass
    assert victim.read_bytes() == b"precious"
    assert not (tmp_path / "out.npz").exists()


def test_a_symlinked_folder_is_refused_when_asked(tmp_path: Path) -> None:
    """With follow_folder_link=False a symlinked parent folder is refused (the run's telemetry/)."""
    real = tmp_path / "elsewhere"
    real.mkdir()
    (tmp_path / "telemetry").symlink_to(real)
    with pytest.raises(BadInput, match="telemetry.*symbolic link"):
        files.write_atomically(tmp_path / "telemetry" / "x.npz", b"data", follow_folder_link=False)
    assert list(real.iterdir()) == []
    files.write_atomically(tmp_path / "telemetry" / "x.npz", b"data")  # a folder the user named may be a link
    assert (real / "x.npz").read_bytes() == b"data"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path, monkeypatch) -> None:
    """An error mid-write (a full disk) keeps the previous file whole and removes the temporary."""
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")

    def full(fd, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "write", full)
    with pytest.raises(OSError, match="No space"):
        files.write_atomically(target, b"new")
    monkeypatch.undo()
    with pytest.raises(RuntimeError):
        with files.atomic_path(target) as temporary:
            temporary.write_bytes(b"half")
            raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]


def test_atomic_path_publishes_what_the_writer_wrote(tmp_path: Path) -> None:
    """A writer that needs a path (the video) writes a private temporary that replaces the target at the end."""
    target = tmp_path / "clip.mp4"
    with files.atomic_path(target) as temporary:
        assert temporary.parent != tmp_path and temporary.name == "clip.mp4"
        assert temporary.parent.stat().st_mode & 0o777 == 0o700
        temporary.write_bytes(b"frames")
        assert not target.exists()
    assert target.read_bytes() == b"frames"
    assert [p.name for p in tmp_path.iterdir()] == ["clip.mp4"]


def test_output_checks_refuse_a_symlink_they_would_write_through(tmp_path: Path) -> None:
    """--video refuses a symlink as the file (the writer would refuse it after the trial); --frames a dangling one."""
    victim = tmp_path / "victim.mp4"
    victim.write_bytes(b"precious")
    (tmp_path / "clip.mp4").symlink_to(victim)
    with pytest.raises(BadInput, match="--video .*clip.mp4.*symbolic link"):
        files.check_video_path(tmp_path / "clip.mp4")
    (tmp_path / "frames").symlink_to(tmp_path / "nowhere")
    with pytest.raises(BadInput, match="--frames .*frames.*symbolic link"):
        files.check_output_dir("--frames", tmp_path / "frames")
    (tmp_path / "linked").symlink_to(tmp_path)
    assert files.check_output_dir("--frames", tmp_path / "linked") == tmp_path / "linked"


def test_output_checks_need_a_writable_place(tmp_path: Path, monkeypatch) -> None:
    """A folder the process may not write into is BadInput naming the option and the path (nothing created)."""
    monkeypatch.setattr(files.os, "access", lambda path, mode: False)
    with pytest.raises(BadInput, match="--out .*cannot write"):
        files.check_output_dir("--out", tmp_path / "a" / "b")
    with pytest.raises(BadInput, match="--video .*cannot write"):
        files.check_video_path(tmp_path / "clip.mp4")
    assert list(tmp_path.iterdir()) == []
