"""The run folder's SQLite file: where it lives, its schema, and how it is opened.

A run folder holds ``log.sqlite`` and ``telemetry/``.  While a writer has the run open
the log is in SQLite's WAL journal mode (readers never block the writer), with its
``-wal`` and ``-shm`` files beside it; a writer that closes cleanly switches it back
to the rollback journal (`leave_wal`), so a finished run's log is one file, which a
read-only reader opens without creating any.  Schema (version 1)::

    meta    (key TEXT PRIMARY KEY, value TEXT)            -- schema_version
    config  (id = 1, json TEXT, created_at REAL)          -- the RunConfig, written once
    lease   (id = 1, pid, hostname, token, acquired_at, heartbeat_at)
    stages  (object, iteration, stage) PRIMARY KEY, seq UNIQUE (insertion order),
            payload TEXT (JSON), telemetry_file, telemetry_sha256, telemetry_bytes,
            recorded_at REAL

Times are wall-clock seconds since the epoch (`time.time`), shared by processes.

A folder is either a run (its ``log.sqlite`` is a regular file holding this schema)
or new (empty, or holding only the temporaries of a creation that crashed), and
`prepare_folder` refuses anything else with `BadInput` naming what it found: a 0-byte
or foreign ``log.sqlite``, a symlink, telemetry without its log, unrelated files.  A
new run's database is written whole, schema and config, under a temporary name and
renamed into place, so ``log.sqlite`` never exists without them (a writer killed as
it creates the run leaves a run that resumes).  Readers open it read-only
(`connect_read_only`).  Nothing here ever deletes or rewrites an existing file (but
for SQLite's own journal files, which it deletes when the writer closes).
"""

from __future__ import annotations

import os
import sqlite3
import stat
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from bootstrap.errors import BadInput
from bootstrap.files import is_temporary_of, temporary_name

DATABASE_NAME: str = "log.sqlite"
"""File name of a run's database inside its folder."""

TELEMETRY_DIR_NAME: str = "telemetry"
"""Folder (inside the run folder) of the telemetry ``.npz`` files."""

SCHEMA_VERSION: int = 1
"""Version of the schema below, stored in ``meta``."""

BUSY_TIMEOUT_S: float = 30.0
"""How long a connection waits for another one's write lock before failing."""

_SCHEMA: tuple[str, ...] = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    "CREATE TABLE config ("
    " id INTEGER PRIMARY KEY CHECK (id = 1),"
    " json TEXT NOT NULL,"
    " created_at REAL NOT NULL)",
    "CREATE TABLE lease ("
    " id INTEGER PRIMARY KEY CHECK (id = 1),"
    " pid INTEGER NOT NULL,"
    " hostname TEXT NOT NULL,"
    " token TEXT NOT NULL,"
    " acquired_at REAL NOT NULL,"
    " heartbeat_at REAL NOT NULL)",
    "CREATE TABLE stages ("
    " object TEXT NOT NULL,"
    " iteration INTEGER NOT NULL,"
    " stage TEXT NOT NULL,"
    " seq INTEGER NOT NULL UNIQUE,"
    " payload TEXT NOT NULL,"
    " telemetry_file TEXT UNIQUE,"
    " telemetry_sha256 TEXT,"
    " telemetry_bytes INTEGER,"
    " recorded_at REAL NOT NULL,"
    " PRIMARY KEY (object, iteration, stage))",
)

_COLUMNS: dict[str, frozenset[str]] = {
    "meta": frozenset({"key", "value"}),
    "config": frozenset({"id", "json", "created_at"}),
    "lease": frozenset({"id", "pid", "hostname", "token", "acquired_at", "heartbeat_at"}),
    "stages": frozenset(
        {
            "object",
            "iteration",
            "stage",
            "seq",
            "payload",
            "telemetry_file",
            "telemetry_sha256",
            "telemetry_bytes",
            "recorded_at",
        }
    ),
}


def database_path(run_dir: Path) -> Path:
    """``<run_dir>/log.sqlite``."""
    return Path(run_dir) / DATABASE_NAME


def check_run_folder(run_dir: Path | str) -> Path:
    """``--run`` of a reader as a `Path`; `BadInput` naming it when it is not a folder holding a readable run log."""
    folder = Path(run_dir)
    if os.path.lexists(folder) and not folder.is_dir():
        raise BadInput(f"--run {folder}: not a folder")
    info = check_readable(folder)
    if info is None or not stat.S_ISREG(info.st_mode):
        raise BadInput(f"--run {folder}: no run log there (expected {database_path(folder)})")
    if info.st_size == 0:
        raise damaged(database_path(folder), "empty file, 0 bytes")  # as a writer says it
    return folder


def check_readable(folder: Path) -> os.stat_result | None:
    """The status of ``folder``'s ``log.sqlite`` (None when there is none), checked readable by opening it.

    Opening for reading changes nothing (``O_NONBLOCK``: a FIFO planted there does not block).

    Raises
    ------
    BadInput
        ``--run DIR: cannot read DIR/log.sqlite: Permission denied`` (or the system's other
        reason), when the log, or the folder itself, may not be read by this process.
    """
    db_path = database_path(folder)
    try:
        descriptor = os.open(db_path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as error:
        raise BadInput(f"--run {folder}: cannot read {db_path}: {error.strerror or error}") from None
    try:
        return os.fstat(descriptor)
    finally:
        os.close(descriptor)


def damaged(db_path: Path, reason: str) -> BadInput:
    """The one-line error for a database that is not a usable run log."""
    return BadInput(
        f"{db_path}: not a usable run log ({reason}); nothing was deleted: "
        "move the file away or redo the run in a new folder"
    )


@contextmanager
def reported_as_damage(db_path: Path) -> Iterator[None]:
    """Turn SQLite's "this file is not what it should be" errors into `BadInput`.

    Only corruption and missing tables or columns count; a busy lock or a full disk
    stays a `sqlite3.OperationalError` (the run is fine, the machine is not).
    """
    try:
        yield
    except sqlite3.OperationalError as exc:
        message = str(exc)
        if message.startswith(("no such table", "no such column")):
            raise damaged(db_path, message) from None
        raise
    except sqlite3.DatabaseError as exc:
        if type(exc) is sqlite3.DatabaseError:  # "file is not a database", "malformed"
            raise damaged(db_path, str(exc)) from None
        raise


def connect(db_path: Path) -> sqlite3.Connection:
    """Open a run database for writing: autocommit, fsync on every commit.

    SQLite creates the file if it is absent: call it on a database that exists
    (`prepare_folder` creates a new run's).

    The connection runs in autocommit mode (``isolation_level=None``): callers open
    their own ``BEGIN IMMEDIATE`` ... ``COMMIT`` transactions.  ``synchronous=FULL``
    makes a committed stage survive a power cut or reboot, not only a crash.  The
    WAL journal mode is set by `prepare_folder`, once the file is known to be a run
    log, so that opening a foreign file never changes it.
    """
    connection = sqlite3.connect(
        str(db_path), timeout=BUSY_TIMEOUT_S, isolation_level=None, check_same_thread=True
    )
    try:
        with reported_as_damage(db_path):
            connection.execute("PRAGMA synchronous=FULL")
    except BaseException:
        connection.close()
        raise
    return connection


def _tables(connection: sqlite3.Connection) -> set[str]:
    return {
        row[0] for row in connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
    }


def _is_creation_temporary(name: str) -> bool:
    """Whether ``name`` is a new run's database while it is written (`_create`), or its journal: left only by a crash."""
    return is_temporary_of(name.removesuffix("-journal"), DATABASE_NAME)


def prepare_folder(folder: Path, config_json: str | None = None) -> None:
    """Make ``folder`` ready for its writer: check the run it holds, or create a new run's database.

    Call it holding the run's lease.  An existing ``log.sqlite`` must be a regular,
    non-empty file with the run-log schema, and ``telemetry/`` (if present) a real
    folder.  A folder without ``log.sqlite`` must be empty (but for crashed creations'
    temporaries): then the schema and ``config_json`` (the new run's config, if given)
    are written to a temporary file, fsynced and renamed to ``log.sqlite``, so that a
    writer killed at any moment leaves no log without its config.  Either way the log
    is then switched to the WAL journal, for the time the writer has it open
    (`leave_wal` switches it back).

    Raises
    ------
    BadInput
        The folder is neither a run nor new; nothing in it was changed.
    """
    db_path = database_path(folder)
    entries = sorted(os.listdir(folder))
    if DATABASE_NAME not in entries:
        foreign = [name for name in entries if not _is_creation_temporary(name)]
        if foreign:
            shown = ", ".join(foreign[:4]) + (f" and {len(foreign) - 4} more" if len(foreign) > 4 else "")
            raise BadInput(
                f"run {folder}: holds no {DATABASE_NAME} but is not empty ({shown}); refusing to "
                "adopt it as a run, nothing was changed: give a new or empty --run DIR"
            )
        _create(db_path, config_json)
    else:
        _check_existing(folder, db_path)
    connection = connect(db_path)
    try:
        with reported_as_damage(db_path):
            check_schema(connection, db_path)
            mode = connection.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise damaged(db_path, f"journal mode {mode!r} could not be set to WAL")
    finally:
        connection.close()


def _check_existing(folder: Path, db_path: Path) -> None:
    """`BadInput` unless ``log.sqlite`` is a regular non-empty file and ``telemetry/`` (if any) a real folder."""
    info = os.lstat(db_path)
    if stat.S_ISLNK(info.st_mode):
        raise damaged(db_path, "a symbolic link")
    if not stat.S_ISREG(info.st_mode):
        raise damaged(db_path, "not a file")
    if info.st_size == 0:
        raise damaged(db_path, "empty file, 0 bytes")
    telemetry = folder / TELEMETRY_DIR_NAME
    if telemetry.is_symlink() or (telemetry.exists() and not telemetry.is_dir()):
        kind = "a symbolic link" if telemetry.is_symlink() else "not a folder"
        raise BadInput(
            f"{telemetry}: {kind}, not the run's own telemetry folder; nothing was changed: "
            "restore it or redo the run in a new folder"
        )


def leave_wal(connection: sqlite3.Connection) -> bool:
    """Switch the writer's log back to the rollback journal; whether it was switched.

    Call it on the writer's last connection, holding the lease.  SQLite checkpoints the
    ``-wal`` into the log and deletes the ``-wal`` and ``-shm`` files, so that a finished
    run is one file and a ``mode=ro`` reader of it creates none.  SQLite refuses at once
    (no wait) while another connection is open, a reader's of this run: the log then
    stays in WAL mode, and its side files stay for the readers and the next writer.
    """
    try:
        mode = connection.execute("PRAGMA journal_mode=DELETE").fetchone()[0]
    except sqlite3.OperationalError:  # "database is locked": a reader has it open
        return False
    return str(mode).lower() == "delete"


def _create(db_path: Path, config_json: str | None) -> None:
    """Write a new run database (with its config row, if given) under a fresh temporary name, fsync it, rename it to ``db_path``."""
    temporary = db_path.with_name(temporary_name(db_path.name))
    os.close(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666))
    try:
        connection = sqlite3.connect(str(temporary), isolation_level=None)
        try:
            connection.execute("BEGIN IMMEDIATE")
            for statement in _SCHEMA:
                connection.execute(statement)
            connection.execute(
                "INSERT INTO meta (key, value) VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),)
            )
            if config_json is not None:
                connection.execute(
                    "INSERT INTO config (id, json, created_at) VALUES (1, ?, ?)", (config_json, time.time())
                )
            connection.execute("COMMIT")
        finally:
            connection.close()
        descriptor = os.open(temporary, os.O_RDONLY | os.O_NOFOLLOW)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)
        os.replace(temporary, db_path)  # under the lease: no other writer can create it
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    folder = os.open(db_path.parent, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


def connect_read_only(db_path: Path) -> sqlite3.Connection:
    """Open a run database for reading only: it never writes the log.

    ``mode=ro`` first.  A finished run's log (its writer closed cleanly, `leave_wal`)
    is read without creating a file.  A log in WAL mode (its writer still running, or
    killed) is read through the writer's ``-wal`` and ``-shm`` files, which SQLite may
    update; where it cannot open the shared-memory file (a read-only mount, another
    user's run folder) it falls back to ``immutable=1``, which reads the main file as
    it stands: there, stages still in the ``-wal`` of a writer that crashed are not seen.

    Raises
    ------
    BadInput
        The file is not SQLite.
    """
    uri = Path(db_path).absolute().as_uri()
    first_error: sqlite3.OperationalError | None = None
    for query in ("mode=ro", "immutable=1"):
        connection = sqlite3.connect(
            f"{uri}?{query}", uri=True, timeout=BUSY_TIMEOUT_S, isolation_level=None
        )
        try:
            with reported_as_damage(db_path):
                connection.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return connection
        except sqlite3.OperationalError as exc:
            connection.close()
            first_error = first_error or exc
        except BaseException:
            connection.close()
            raise
    raise first_error


def check_schema(connection: sqlite3.Connection, db_path: Path) -> None:
    """Check, without writing, that the database holds a run log's schema, every page of it intact."""
    with reported_as_damage(db_path):
        _check_tables(connection, db_path, _tables(connection))
        _check_pages(connection, db_path)


def _check_pages(connection: sqlite3.Connection, db_path: Path) -> None:
    """`damaged` unless SQLite's ``quick_check`` finds every page well formed (a run log is small: milliseconds).

    A garbled or truncated page is not something a kill leaves (SQLite's journal covers
    that); it is found here, before a writer changes anything, not when a query meets it.
    """
    problems = [row[0] for row in connection.execute("PRAGMA quick_check").fetchall()]
    if problems != ["ok"]:
        shown = "; ".join(problems[:2]) + (f" and {len(problems) - 2} more" if len(problems) > 2 else "")
        raise damaged(db_path, f"integrity check: {shown}")


def _check_tables(connection: sqlite3.Connection, db_path: Path, tables: set[str]) -> None:
    if not tables:
        raise damaged(db_path, "no tables")
    missing = sorted(set(_COLUMNS) - tables)
    if missing:
        raise damaged(db_path, f"missing tables {', '.join(missing)}")
    for table, expected in _COLUMNS.items():
        columns = {row[1] for row in connection.execute(f"PRAGMA table_info({table})")}
        if not expected <= columns:
            raise damaged(
                db_path, f"table {table} lacks columns {', '.join(sorted(expected - columns))}"
            )
    row = connection.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    if row is None:
        raise damaged(db_path, "no schema_version in table meta")
    try:
        version = int(row[0])
    except ValueError:
        raise damaged(db_path, f"schema_version = {row[0]!r}: must be an integer") from None
    if version > SCHEMA_VERSION:
        raise BadInput(
            f"{db_path}: schema_version = {version}: this wipe-bootstrap reads "
            f"versions <= {SCHEMA_VERSION}; open the run with a newer version"
        )
