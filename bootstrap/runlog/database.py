"""The run folder's SQLite file: where it lives, its schema, and how it is opened.

A run folder holds ``log.sqlite`` (WAL journal, so readers never block the writer)
and ``telemetry/``.  Schema (version 1)::

    meta    (key TEXT PRIMARY KEY, value TEXT)            -- schema_version
    config  (id = 1, json TEXT, created_at REAL)          -- the RunConfig, written once
    lease   (id = 1, pid, hostname, token, acquired_at, heartbeat_at)
    stages  (object, iteration, stage) PRIMARY KEY, seq UNIQUE (insertion order),
            payload TEXT (JSON), telemetry_file, telemetry_sha256, telemetry_bytes,
            recorded_at REAL

Times are wall-clock seconds since the epoch (`time.time`), shared by processes.
A file that is not SQLite, or lacks these tables, is reported as `BadInput` naming
the file; nothing here ever deletes or rewrites an existing file.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from bootstrap.errors import BadInput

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


def damaged(db_path: Path, reason: str) -> BadInput:
    """The one-line error for a database that is not a usable run log."""
    return BadInput(
        f"{db_path}: not a usable run log ({reason}); nothing was deleted: "
        "move the file away or start a new --run DIR"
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
    """Open (creating if absent) a run database: autocommit, fsync on every commit.

    The connection runs in autocommit mode (``isolation_level=None``): callers open
    their own ``BEGIN IMMEDIATE`` ... ``COMMIT`` transactions.  ``synchronous=FULL``
    makes a committed stage survive a power cut or reboot, not only a crash.  The
    WAL journal mode is set by `ensure_schema`, once the file is known to be a run
    log (or empty), so that opening a foreign file never changes it.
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


def ensure_schema(connection: sqlite3.Connection, db_path: Path) -> None:
    """Create the schema in an empty database (one transaction); check it otherwise.

    Everything is read and checked before the first write, so a file that is not a
    run log is left byte for byte as it was.

    Raises
    ------
    BadInput
        The file is not SQLite, lacks some of the tables or columns, or was written
        by a newer schema version.
    """
    with reported_as_damage(db_path):
        tables = _tables(connection)
        if tables:
            _check_tables(connection, db_path, tables)
        mode = connection.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise damaged(db_path, f"journal mode {mode!r} could not be set to WAL")
        connection.execute("BEGIN IMMEDIATE")
        try:
            tables = _tables(connection)  # another process may have created it meanwhile
            if not tables:
                for statement in _SCHEMA:
                    connection.execute(statement)
                connection.execute(
                    "INSERT INTO meta (key, value) VALUES ('schema_version', ?)",
                    (str(SCHEMA_VERSION),),
                )
            else:
                _check_tables(connection, db_path, tables)
            connection.execute("COMMIT")
        except BaseException:
            if connection.in_transaction:
                connection.execute("ROLLBACK")
            raise


def check_schema(connection: sqlite3.Connection, db_path: Path) -> None:
    """Check, without writing, that the database holds a run log's schema."""
    with reported_as_damage(db_path):
        _check_tables(connection, db_path, _tables(connection))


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
