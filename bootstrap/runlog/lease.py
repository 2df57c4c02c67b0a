"""One writer per run: a kernel lock on the run folder, and a lease row naming its holder.

The writer holds ``flock(LOCK_EX)`` on the run folder itself (an open descriptor of
the directory) for as long as it writes.  The kernel releases the lock when the
process ends in any way (a normal exit, SIGKILL, a segfault, a container's restart), so
a run is never refused because of a dead holder and the next writer never waits.
Liveness is the kernel's word, not a pid's: pids repeat (every start of a container is
pid 1, pids are reused), so "is pid N alive?" cannot tell whether the holder is.  The
lock is on the folder, not on a file in it, so there is no lock file to plant, to
create on first use or to leave behind.  Run folders must be on a local filesystem,
which SQLite's WAL journal requires anyway (its readers and writer share memory).

The single row of table ``lease`` (pid, hostname, a random token, the time it was
taken) is for people and for a second line of defence: a refused writer reads it to
say ``run DIR is in use by pid N`` (" on HOST" when it is another host), it is replaced
when a writer takes the lock (a row left by a crash is the ``took_over`` holder), and
deleted on release.  The writer re-checks its token inside every write transaction
(`Lease.check`), so even a lock defeated by hand (the folder renamed and recreated)
can never let two writers interleave stages.

A forked child inherits the locked descriptor; only children started with ``spawn`` or
``exec`` (which close it) may outlive their parent without holding the run.
"""

from __future__ import annotations

import atexit
import fcntl
import os
import secrets
import socket
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.runlog.database import (
    connect,
    connect_read_only,
    database_path,
    leave_wal,
    prepare_folder,
    reported_as_damage,
)


class LeaseLost(BootstrapError):
    """This process's lease row was replaced or released; it must stop writing."""


@dataclass(frozen=True)
class LeaseHolder:
    """Who holds (or last held) a run's lease, as stored in its ``lease`` row."""

    pid: int
    hostname: str
    token: str
    acquired_at: float
    heartbeat_at: float
    """Equal to ``acquired_at``: schema version 1 keeps the column of the former heartbeat."""


def read_holder(connection: sqlite3.Connection) -> LeaseHolder | None:
    """The current lease row, or None when there is none."""
    row = connection.execute(
        "SELECT pid, hostname, token, acquired_at, heartbeat_at FROM lease WHERE id = 1"
    ).fetchone()
    return None if row is None else LeaseHolder(*row)


class Lease:
    """A held lease on one run; release it with `release` or use it as a context manager."""

    def __init__(
        self, run_dir: Path, descriptor: int, holder: LeaseHolder, took_over: LeaseHolder | None
    ) -> None:
        self.run_dir = run_dir
        self.pid = holder.pid
        self.hostname = holder.hostname
        self.token = holder.token
        self.took_over = took_over
        """The row of an earlier holder (one that crashed) that this lease replaced, or None."""
        self._db_path = database_path(run_dir).absolute()  # immune to a later chdir
        self._descriptor: int | None = descriptor
        # A writer that forgets to close still deletes its row at a normal exit.
        atexit.register(self.release)

    @property
    def held(self) -> bool:
        """True until `release` is called."""
        return self._descriptor is not None

    def check(self, connection: sqlite3.Connection) -> None:
        """Raise `LeaseLost` unless this lease is held and the lease row is still ours.

        Call it inside a write transaction, so the answer holds until its COMMIT.
        """
        if not self.held:
            raise LeaseLost(f"run {self.run_dir}: the lease was released; reopen the run")
        holder = read_holder(connection)
        if holder is None or holder.token != self.token:
            taker = "nobody" if holder is None else f"pid {holder.pid} on {holder.hostname}"
            raise LeaseLost(
                f"run {self.run_dir}: this process (pid {self.pid}) lost its lease row, now held "
                f"by {taker}; was the run folder replaced while it ran?"
            )

    def release(self) -> None:
        """Delete the lease row if it is still ours, leave the WAL journal, then unlock the folder (idempotent).

        The row is deleted and the log switched back to the rollback journal
        (`bootstrap.runlog.database.leave_wal`) on a best-effort basis (a full disk, an
        open reader may refuse them): the lock, which is what keeps other writers out,
        is released in any case.
        """
        if self._descriptor is None:
            return
        atexit.unregister(self.release)
        try:
            connection = connect(self._db_path)
            try:
                connection.execute("DELETE FROM lease WHERE id = 1 AND token = ?", (self.token,))
                leave_wal(connection)
            finally:
                connection.close()
        except (sqlite3.Error, OSError):
            pass  # the next writer replaces a row left behind
        finally:
            descriptor, self._descriptor = self._descriptor, None
            os.close(descriptor)  # releases the flock

    def __enter__(self) -> Lease:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.release()


def acquire(run_dir: Path | str, config_json: str | None = None) -> Lease:
    """Take the run's writer lease; check the run, or create a new run's database.

    Parameters
    ----------
    run_dir
        The run folder (must exist); named as given in the refusal message.
    config_json
        The config a new run's database is created with (`prepare_folder`); unused
        when the run exists.

    Raises
    ------
    BadInput
        ``run DIR is in use by pid N`` when another process (or another `Lease` of this
        one) holds it; the folder does not exist, is neither a run nor empty, or its
        database is damaged (see `bootstrap.runlog.database.prepare_folder`).
    """
    folder = Path(run_dir)
    if not folder.is_dir():
        raise BadInput(f"run {run_dir}: no such folder")
    descriptor = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise _in_use(run_dir, _holder_for_message(folder)) from None
        prepare_folder(folder, config_json)
        db_path = database_path(folder)
        connection = connect(db_path)
        try:
            with reported_as_damage(db_path):
                holder, previous = _write_row(connection)
        finally:
            connection.close()
    except BaseException:
        os.close(descriptor)
        raise
    return Lease(folder, descriptor, holder, took_over=previous)


def _write_row(connection: sqlite3.Connection) -> tuple[LeaseHolder, LeaseHolder | None]:
    """Replace the lease row by this process's (one transaction): (ours, the one replaced)."""
    connection.execute("BEGIN IMMEDIATE")
    try:
        previous = read_holder(connection)
        now = time.time()
        mine = LeaseHolder(os.getpid(), socket.gethostname(), secrets.token_hex(16), now, now)
        connection.execute(
            "INSERT OR REPLACE INTO lease"
            " (id, pid, hostname, token, acquired_at, heartbeat_at) VALUES (1, ?, ?, ?, ?, ?)",
            (mine.pid, mine.hostname, mine.token, mine.acquired_at, mine.heartbeat_at),
        )
        connection.execute("COMMIT")
        return mine, previous
    except BaseException:
        if connection.in_transaction:
            connection.execute("ROLLBACK")
        raise


def _holder_for_message(folder: Path) -> LeaseHolder | None:
    """The lease row of a locked run, read-only, or None (not written yet, or unreadable)."""
    db_path = database_path(folder)
    if not db_path.is_file():
        return None
    try:
        connection = connect_read_only(db_path)
        try:
            return read_holder(connection)
        finally:
            connection.close()
    except (sqlite3.Error, BootstrapError):
        return None


def _in_use(run_dir: Path | str, holder: LeaseHolder | None) -> BadInput:
    if holder is None:
        return BadInput(f"run {run_dir} is in use by another process")
    where = "" if holder.hostname == socket.gethostname() else f" on {holder.hostname}"
    return BadInput(f"run {run_dir} is in use by pid {holder.pid}{where}")
