"""One writer per run: a lease row with a heartbeat in the run's database.

The writer holds the single row of table ``lease`` (pid, hostname, a random token,
heartbeat time) and a daemon thread refreshes the heartbeat every
`HEARTBEAT_INTERVAL_S`.  `acquire` takes the lease when the row is absent or
*stale*: its heartbeat is older than `STALE_AFTER_S` **and** its pid is not alive on
this host (``os.kill(pid, 0)``; zombies count as dead).  Both conditions are needed
because each alone can mislead: a live holder's heartbeat stalls while it is
suspended or stuck in a long call that holds the GIL, and a live holder in another
pid namespace (a container with the same hostname) looks dead to ``os.kill``.  The
price is that a dead holder whose pid was reused is refused until that pid ends.
A holder on another host is judged by its heartbeat alone.

When the holder's pid is dead but its heartbeat is still fresh (a resume right after
a crash), `acquire` waits until the heartbeat goes stale, at most `STALE_AFTER_S`,
instead of refusing.  A live holder is refused at once with
``BadInput("run DIR is in use by pid N")`` (with " on HOST" when
the holder runs on another host).

The writer re-checks its token inside every write transaction
(`Lease.check`), so even a lease lost to a takeover can never let two writers
interleave stages.
"""

from __future__ import annotations

import atexit
import os
import secrets
import socket
import sqlite3
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.runlog.database import connect, database_path, ensure_schema

STALE_AFTER_S: float = 10.0
"""A lease whose heartbeat is older than this (s) may be taken over if its pid is dead."""

HEARTBEAT_INTERVAL_S: float = 2.0
"""How often (s) the holder refreshes its heartbeat."""

_POLL_S: float = 0.1


class LeaseLost(BootstrapError):
    """This process's lease was taken over (its heartbeat stalled); it must stop writing."""


@dataclass(frozen=True)
class LeaseHolder:
    """Who holds a run's lease, as stored in its ``lease`` row."""

    pid: int
    hostname: str
    token: str
    acquired_at: float
    heartbeat_at: float


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid exists on this host and is not a zombie."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by another user
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as stat:
            # Field 3 (after the parenthesised command name) is the state; Z = zombie.
            state = stat.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state not in ("Z", "X")


def read_holder(connection: sqlite3.Connection) -> LeaseHolder | None:
    """The current lease row, or None when the run is free."""
    row = connection.execute(
        "SELECT pid, hostname, token, acquired_at, heartbeat_at FROM lease WHERE id = 1"
    ).fetchone()
    return None if row is None else LeaseHolder(*row)


class Lease:
    """A held lease on one run; release it with `release` or use it as a context manager."""

    def __init__(
        self,
        run_dir: Path,
        holder: LeaseHolder,
        heartbeat_interval_s: float,
        took_over: LeaseHolder | None = None,
    ) -> None:
        self.run_dir = run_dir
        self.pid = holder.pid
        self.hostname = holder.hostname
        self.token = holder.token
        self.took_over = took_over
        """The dead holder whose stale lease this one replaced, or None if it was free."""
        self._db_path = database_path(run_dir).absolute()  # immune to a later chdir
        self._heartbeat_interval_s = heartbeat_interval_s
        self._stop = threading.Event()
        self._lost = threading.Event()
        self._thread = threading.Thread(
            target=self._beat, name=f"runlog-lease-{run_dir}", daemon=True
        )
        self._thread.start()
        # A writer that forgets to close still frees the run at a normal exit, so
        # the next one need not wait for the heartbeat to go stale.
        atexit.register(self.release)

    @property
    def held(self) -> bool:
        """True until `release` is called or the lease is found taken over."""
        return not self._stop.is_set() and not self._lost.is_set()

    def check(self, connection: sqlite3.Connection) -> None:
        """Raise `LeaseLost` unless the lease row is still ours.

        Call it inside a write transaction, so the answer holds until its COMMIT.
        """
        holder = read_holder(connection)
        if holder is None or holder.token != self.token:
            self._lost.set()
            taker = "nobody" if holder is None else f"pid {holder.pid} on {holder.hostname}"
            raise LeaseLost(
                f"run {self.run_dir}: this process (pid {self.pid}) lost its lease, now held "
                f"by {taker}; its heartbeat stalled for more than the stale limit"
            )
        if self._stop.is_set():
            raise LeaseLost(f"run {self.run_dir}: the lease was released; reopen the run")

    def _beat(self) -> None:
        connection = connect(self._db_path)
        try:
            while not self._stop.wait(self._heartbeat_interval_s):
                try:
                    updated = connection.execute(
                        "UPDATE lease SET heartbeat_at = ? WHERE id = 1 AND token = ?",
                        (time.time(), self.token),
                    ).rowcount
                except sqlite3.OperationalError:
                    continue  # locked for longer than the busy timeout: try next beat
                if updated == 0:
                    self._lost.set()
                    return
        finally:
            connection.close()

    def release(self) -> None:
        """Stop the heartbeat and delete the lease row if it is still ours (idempotent)."""
        if self._stop.is_set():
            return
        self._stop.set()
        atexit.unregister(self.release)
        self._thread.join()
        connection = connect(self._db_path)
        try:
            connection.execute("DELETE FROM lease WHERE id = 1 AND token = ?", (self.token,))
        finally:
            connection.close()

    def __enter__(self) -> Lease:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.release()


def _in_use(run_dir: Path | str, holder: LeaseHolder, hostname: str) -> BadInput:
    where = "" if holder.hostname == hostname else f" on {holder.hostname}"
    return BadInput(f"run {run_dir} is in use by pid {holder.pid}{where}")


def acquire(
    run_dir: Path | str,
    *,
    stale_after_s: float = STALE_AFTER_S,
    heartbeat_interval_s: float = HEARTBEAT_INTERVAL_S,
) -> Lease:
    """Take the run's writer lease, creating the run's database schema if needed.

    Parameters
    ----------
    run_dir
        The run folder (must exist); named as given in the refusal message.
    stale_after_s
        Heartbeat age (s) after which a lease whose pid is dead may be taken over.
    heartbeat_interval_s
        Period (s) of this holder's heartbeat; must be below ``stale_after_s``.

    Raises
    ------
    BadInput
        ``run DIR is in use by pid N`` when a live process holds the lease; the run
        folder does not exist; its database is damaged.
    """
    if not 0 < heartbeat_interval_s < stale_after_s:
        raise ValueError(
            f"heartbeat_interval_s = {heartbeat_interval_s}, stale_after_s = {stale_after_s}: "
            "need 0 < heartbeat_interval_s < stale_after_s"
        )
    folder = Path(run_dir)
    if not folder.is_dir():
        raise BadInput(f"run {run_dir}: no such folder")
    db_path = database_path(folder)
    connection = connect(db_path)
    try:
        ensure_schema(connection, db_path)
        hostname = socket.gethostname()
        first_seen: LeaseHolder | None = None
        # A fresh heartbeat goes stale within stale_after_s; the margin covers polling.
        deadline = time.monotonic() + stale_after_s + 10 * _POLL_S
        while True:
            taken, holder, previous = _take_if_free(connection, hostname, stale_after_s)
            if taken:
                return Lease(folder, holder, heartbeat_interval_s, took_over=previous)
            # A dead pid with a fresh heartbeat: its process crashed moments ago, or it
            # lives in another pid namespace.  Wait for the heartbeat to go stale; a
            # heartbeat that moves meanwhile proves a live holder.
            first_seen = first_seen or holder
            dead_here = holder.hostname == hostname and not pid_alive(holder.pid)
            moved = holder != first_seen
            if not dead_here or moved or time.monotonic() > deadline:
                raise _in_use(run_dir, holder, hostname)
            time.sleep(_POLL_S)
    finally:
        connection.close()


def _take_if_free(
    connection: sqlite3.Connection, hostname: str, stale_after_s: float
) -> tuple[bool, LeaseHolder, LeaseHolder | None]:
    """One attempt in one transaction: (taken?, current holder, replaced stale holder)."""
    connection.execute("BEGIN IMMEDIATE")
    try:
        now = time.time()
        holder = read_holder(connection)
        if holder is not None and not _stale(holder, now, hostname, stale_after_s):
            connection.execute("ROLLBACK")
            return False, holder, None
        mine = LeaseHolder(os.getpid(), hostname, secrets.token_hex(16), now, now)
        connection.execute(
            "INSERT OR REPLACE INTO lease"
            " (id, pid, hostname, token, acquired_at, heartbeat_at) VALUES (1, ?, ?, ?, ?, ?)",
            (mine.pid, mine.hostname, mine.token, mine.acquired_at, mine.heartbeat_at),
        )
        connection.execute("COMMIT")
        return True, mine, holder
    except BaseException:
        if connection.in_transaction:
            connection.execute("ROLLBACK")
        raise


def _stale(holder: LeaseHolder, now: float, hostname: str, stale_after_s: float) -> bool:
    if now - holder.heartbeat_at <= stale_after_s:
        return False
    if holder.hostname != hostname:
        return True  # no way to ask another host; its heartbeat has stopped
    return not pid_alive(holder.pid)
