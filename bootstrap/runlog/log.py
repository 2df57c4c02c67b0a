"""The resumable experiment log of one run: its config, finished stages and telemetry.

One run is one folder (``runs/a``) holding ``log.sqlite`` (schema in
`bootstrap.runlog.database`) and ``telemetry/`` with one compressed numpy file per
stage that has telemetry.  The learning cycle records every finished stage of an
object's iteration as one transaction keyed by (object, iteration, stage), so

* a crash loses at most the stage in flight: its row is committed or absent;
* repeating a command never duplicates work: the engine asks `RunLog.has_stage` and
  skips what is recorded, and recording a key twice raises `StageAlreadyRecorded`;
* models are refit on resume from the logged payloads (`RunLog.stages`); nothing is
  pickled, every payload is JSON;
* each stage draws from `stage_seed` (run seed, object, iteration, stage), so a
  resumed run draws the same numbers as an uninterrupted one.

A stage's telemetry file is written to a temporary name and renamed into place
before the row is committed, with its sha256 in the row (`bootstrap.files.write_atomically`:
never through a symlink).  A crash or a full disk between the two leaves an
unreferenced file that the next recording of that stage replaces.
`RunLog.load_telemetry` checks the hash; nothing in this module deletes a file.

A writer opens only a valid run or an empty/new folder (`bootstrap.runlog.database`);
readers (`RunLog.read`) open the database read-only and work on a read-only mount.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
import sqlite3
import stat
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.files import write_atomically
from bootstrap.runlog.config import ABSENT, RunConfig, compare
from bootstrap.runlog.database import (
    TELEMETRY_DIR_NAME,
    check_readable,
    check_schema,
    connect,
    connect_read_only,
    damaged,
    database_path,
    reported_as_damage,
)
from bootstrap.runlog.lease import Lease, acquire
from bootstrap.seeding import check_stage_key, stage_seed

TELEMETRY_KEY_PATTERN: re.Pattern[str] = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,99}")
"""Allowed telemetry array names."""

_RESERVED_TELEMETRY_KEYS = frozenset({"file", "allow_pickle"})  # np.savez_compressed's own

_STAGE_COLUMNS = (
    "seq, object, iteration, stage, payload,"
    " telemetry_file, telemetry_sha256, telemetry_bytes, recorded_at"
)


class StageAlreadyRecorded(BootstrapError):
    """A stage key was recorded a second time; finished stages are never overwritten."""


@dataclass(frozen=True)
class StageRecord:
    """One finished stage as stored in the log.

    Attributes
    ----------
    seq
        Insertion order within the run, 1, 2, ...
    object, iteration, stage
        The key.
    payload
        The stage's JSON payload, as it reads back (tuples are lists).
    telemetry_file
        Path of the telemetry file relative to the run folder, or None.
    telemetry_sha256, telemetry_bytes
        Hash and size of that file as written, or None.
    recorded_at
        Wall-clock commit time (s since the epoch); differs between a resumed and an
        uninterrupted run, everything else is equal.
    """

    seq: int
    object: str
    iteration: int
    stage: str
    payload: dict[str, Any]
    telemetry_file: str | None
    telemetry_sha256: str | None
    telemetry_bytes: int | None
    recorded_at: float

    @property
    def key(self) -> tuple[str, int, str]:
        """(object, iteration, stage)."""
        return (self.object, self.iteration, self.stage)


def _json_value(value: Any, where: str) -> Any:
    """``value`` as plain JSON types (numpy scalars unwrapped, tuples as lists), or raise."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        value = value.item()
        if not isinstance(value, (bool, int, float, str)):
            raise TypeError(f"{where}: numpy scalar of type {type(value).__name__} is not JSON")
        return _json_value(value, where)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where} = {value}: not finite; JSON has no NaN/inf (use None)")
        return float(value)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: key {key!r} must be a string")
            out[key] = _json_value(item, f"{where}[{key!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [_json_value(item, f"{where}[{index}]") for index, item in enumerate(value)]
    if isinstance(value, np.ndarray):
        raise TypeError(f"{where}: numpy array in a payload; pass arrays as telemetry")
    raise TypeError(f"{where}: {type(value).__name__} is not JSON (payloads are JSON, no pickles)")


def _check_telemetry(
    telemetry: Mapping[str, Any] | None, where: str
) -> dict[str, np.ndarray]:
    if telemetry is None:
        return {}
    arrays: dict[str, np.ndarray] = {}
    for name, value in telemetry.items():
        if (
            not isinstance(name, str)
            or TELEMETRY_KEY_PATTERN.fullmatch(name) is None
            or name in _RESERVED_TELEMETRY_KEYS
        ):
            raise ValueError(
                f"{where}: telemetry name {name!r}: must be an identifier of letters, digits "
                f"and '_', not {', '.join(sorted(_RESERVED_TELEMETRY_KEYS))}"
            )
        array = np.asarray(value)
        if array.dtype.hasobject:
            raise TypeError(f"{where}: telemetry {name!r} has dtype object (would need a pickle)")
        arrays[name] = array
    return arrays


def _rollback(connection: sqlite3.Connection) -> None:
    """Roll back an open transaction, if any; a failing rollback (a full disk) must not hide the first error."""
    try:
        if connection.in_transaction:
            connection.execute("ROLLBACK")
    except sqlite3.Error:
        pass  # SQLite rolls back by itself when it cannot go on, and the connection is closed next


def _reason(error: BaseException) -> str:
    if isinstance(error, OSError) and error.strerror:
        return f"{error.strerror} ({error.filename})" if error.filename else error.strerror
    return str(error)


def _describe(name: str, value: Any) -> str:
    if value is ABSENT:
        return f"no {name}"
    if name == "catalog" and isinstance(value, str):
        return f"a catalog whose object files hash to {value[:12]}"
    if isinstance(value, str):
        return f"{name} {value}"
    return f"{name} {json.dumps(value, sort_keys=True)}"


class RunLog:
    """The log of one run folder.  Open it with `RunLog.open` (writer) or `RunLog.read`.

    One instance is used from one thread.  A writer holds the run's lease until
    `close` (or the end of a ``with`` block).
    """

    def __init__(
        self,
        run_dir: Path,
        connection: sqlite3.Connection,
        config: RunConfig,
        lease: Lease | None,
    ) -> None:
        self.run_dir = run_dir
        self.config = config
        self._root = run_dir.absolute()
        self._db_path = database_path(run_dir)
        self._connection = connection
        self._lease = lease
        self._closed = False

    # -- opening -------------------------------------------------------------------

    @classmethod
    def open(cls, run_dir: Path | str, config: RunConfig, *, create: bool = True) -> RunLog:
        """Open a run for writing: take its lease, create it or check its config.

        Parameters
        ----------
        run_dir
            The run folder; created (with its parents) on first use when ``create``.  An
            existing folder must be a run or empty (`bootstrap.runlog.database.prepare_folder`).
        config
            The settings of this invocation.  Written once when the run is created;
            on every later open it must equal the stored config.
        create
            Whether a run that does not exist yet may be created.

        Raises
        ------
        BadInput
            The run exists with other settings (each differing setting named with
            its stored and requested value), does not exist and ``create`` is False,
            cannot be read, created or written (a read-only mount, under a file), is in use by
            another process, is neither a run nor empty, or its database is damaged.
        """
        folder = Path(run_dir)
        db_path = database_path(folder)
        if folder.exists() and not folder.is_dir():
            raise BadInput(f"run {folder}: not a folder")
        existing = check_readable(folder) if folder.is_dir() else None
        if not create and existing is None:
            raise BadInput(f"run {folder} does not exist (no {db_path})")
        if not folder.exists():
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise BadInput(f"run {folder}: cannot create the folder ({error.strerror or error})") from None
        if not os.access(folder, os.R_OK | os.W_OK | os.X_OK) or (existing is not None and not os.access(db_path, os.W_OK)):
            readable = " (its log can still be read)" if existing is not None else ""
            raise BadInput(
                f"run {folder}: cannot write into it (read-only or not permitted); give another --run DIR{readable}"
            )
        if existing is not None:
            _refuse_other_settings(folder, db_path, config)  # before the lease, whose row is a write
        lease = acquire(folder, config.to_json())
        connection: sqlite3.Connection | None = None
        try:
            connection = connect(db_path)
            stored = _write_or_check_config(connection, folder, db_path, config)
            (folder / TELEMETRY_DIR_NAME).mkdir(exist_ok=True)
        except BaseException:
            if connection is not None:
                connection.close()
            lease.release()
            raise
        return cls(folder, connection, stored, lease)

    @classmethod
    def read(cls, run_dir: Path | str) -> RunLog:
        """Open an existing run read-only (no lease; safe while a writer runs).

        Raises
        ------
        BadInput
            No run log in ``run_dir``, an unreadable or a damaged one.
        """
        folder = Path(run_dir)
        db_path = database_path(folder)
        info = check_readable(folder)
        if info is None or not stat.S_ISREG(info.st_mode):
            raise BadInput(f"run {folder} does not exist (no {db_path})")
        connection = connect_read_only(db_path)
        try:
            check_schema(connection, db_path)
            with reported_as_damage(db_path):
                row = connection.execute("SELECT json FROM config WHERE id = 1").fetchone()
            if row is None:
                raise damaged(db_path, "no run config in table config")
            stored = RunConfig.from_json(row[0], source=f"{db_path}: table config")
        except BaseException:
            connection.close()
            raise
        return cls(folder, connection, stored, None)

    @classmethod
    def read_existing(cls, run_dir: Path | str) -> RunLog | None:
        """`read` the run a writer is about to `open`, to check what it is; None when there is no log to read yet.

        None also for a ``log.sqlite`` that is a symbolic link, not a regular file or
        empty: `open` refuses those, naming what it found.

        Raises
        ------
        BadInput
            The log cannot be read (`bootstrap.runlog.database.check_readable`) or is damaged.
        """
        folder = Path(run_dir)
        if not folder.is_dir():
            return None
        info = check_readable(folder)
        if info is None or not stat.S_ISREG(info.st_mode) or info.st_size == 0 or os.path.islink(database_path(folder)):
            return None
        return cls.read(folder)

    # -- reading -------------------------------------------------------------------

    @contextmanager
    def decoding(self) -> Iterator[None]:
        """Report a stage payload of the wrong shape, met by a reader, as a damaged log.

        Readers (the results table, the plots) take payloads apart by their schema; a
        payload that is JSON but not of that shape (a list where a record belongs, a
        missing key, a string for a number) surfaces as one of the errors caught here,
        which become `BadInput` naming the log.
        """
        try:
            yield
        except (AttributeError, IndexError, KeyError, TypeError, ValueError) as exc:
            reason = f"a stage payload has the wrong shape: {type(exc).__name__}: {exc}"
            raise damaged(self._db_path, reason) from exc

    @property
    def writable(self) -> bool:
        """Whether this instance holds the run's lease (opened with `open`, not closed)."""
        return self._lease is not None and not self._closed

    def has_stage(self, object: str, iteration: int, stage: str) -> bool:
        """Whether the stage (object, iteration, stage) is recorded."""
        return self._fetch(check_stage_key(object, iteration, stage)) is not None

    def get_stage(self, object: str, iteration: int, stage: str) -> dict[str, Any] | None:
        """The recorded stage's JSON payload, or None when it is not recorded."""
        record = self._fetch(check_stage_key(object, iteration, stage))
        return None if record is None else record.payload

    def stages(self, object: str | None = None, stage: str | None = None) -> list[StageRecord]:
        """Recorded stages in insertion order, optionally only one object's or one stage's."""
        where, arguments = [], []
        if object is not None:
            where.append("object = ?")
            arguments.append(object)
        if stage is not None:
            where.append("stage = ?")
            arguments.append(stage)
        clause = f" WHERE {' AND '.join(where)}" if where else ""
        rows = self._query(
            f"SELECT {_STAGE_COLUMNS} FROM stages{clause} ORDER BY seq", tuple(arguments)
        )
        return [self._record(row) for row in rows]

    def objects_done(self, final_stage: str) -> list[str]:
        """Objects with a recorded ``final_stage`` (any iteration), in order of completion."""
        rows = self._query(
            "SELECT object FROM stages WHERE stage = ? GROUP BY object ORDER BY MIN(seq)",
            (final_stage,),
        )
        return [row[0] for row in rows]

    def load_telemetry(
        self, object: str, iteration: int, stage: str
    ) -> dict[str, np.ndarray] | None:
        """The stage's telemetry arrays after checking the file's sha256.

        Returns None when the stage is not recorded and ``{}`` when it was recorded
        without telemetry.

        Raises
        ------
        BadInput
            The file is missing, truncated, damaged or not readable by this process
            (named; nothing is deleted).
        """
        key = check_stage_key(object, iteration, stage)
        record = self._fetch(key)
        if record is None:
            return None
        if record.telemetry_file is None:
            return {}
        shown = self.run_dir / record.telemetry_file
        try:
            data = (self._root / record.telemetry_file).read_bytes()
        except FileNotFoundError:
            raise BadInput(
                f"{shown}: telemetry of stage {key} is missing; nothing was deleted: "
                "restore the file or redo the run in a new folder"
            ) from None
        except PermissionError as error:
            raise BadInput(f"--run {self.run_dir}: cannot read {shown}: {error.strerror or error}") from None
        if hashlib.sha256(data).hexdigest() != record.telemetry_sha256:
            raise BadInput(
                f"{shown}: telemetry of stage {key} is truncated or damaged ({len(data)} bytes, "
                f"the log recorded {record.telemetry_bytes} bytes and another sha256); nothing "
                "was deleted: restore the file or redo the run in a new folder"
            )
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}

    def stage_seed(self, object: str, iteration: int, stage: str) -> np.random.SeedSequence:
        """`stage_seed` with this run's seed."""
        return stage_seed(self.config.seed, object, iteration, stage)

    # -- writing -------------------------------------------------------------------

    def record_stage(
        self,
        object: str,
        iteration: int,
        stage: str,
        payload: Mapping[str, Any],
        telemetry: Mapping[str, np.ndarray] | None = None,
    ) -> StageRecord:
        """Record one finished stage in one transaction; return the stored row.

        The telemetry arrays (if any) are written to
        ``telemetry/<object>_<iteration>_<stage>.npz`` (``np.savez_compressed``,
        byte-identical for identical arrays) and renamed into place before the row
        commits.  Use the returned record's ``payload`` downstream: it is the JSON
        reading that a resumed run gets from `get_stage` (tuples become lists).

        Raises
        ------
        StageAlreadyRecorded
            The key is already recorded (nothing is changed).
        LeaseLost
            Another process took the run over.
        BootstrapError
            The telemetry file or the row could not be written (a full disk, an I/O
            error): the stage is not recorded, the log is as it was before the call.
        BadInput
            A symlink sits where the telemetry file goes.
        TypeError, ValueError
            A bad key, a payload that is not JSON, or telemetry that is not numeric arrays.
        """
        key = check_stage_key(object, iteration, stage)
        where = f"stage {key}"
        if not isinstance(payload, Mapping):
            raise TypeError(f"{where}: payload must be a dict, got {type(payload).__name__}")
        normalized = _json_value(payload, f"{where}: payload")
        payload_json = json.dumps(normalized, allow_nan=False)
        arrays = _check_telemetry(telemetry, where)
        lease = self._writer()
        try:
            recorded_at, seq, telemetry_file, sha256, size = self._insert(lease, key, where, payload_json, arrays)
        except (OSError, sqlite3.OperationalError) as exc:
            raise BootstrapError(
                f"run {self.run_dir}: {where} was not recorded: {_reason(exc)}; the log is "
                "consistent: fix the cause and run it again to resume"
            ) from exc
        return StageRecord(
            seq, *key, json.loads(payload_json), telemetry_file, sha256, size, recorded_at
        )

    def _insert(
        self, lease: Lease, key: tuple[str, int, str], where: str, payload_json: str, arrays: dict[str, np.ndarray]
    ) -> tuple[float, int, str | None, str | None, int | None]:
        """The transaction of `record_stage`: (recorded_at, seq, telemetry file, sha256, bytes)."""
        connection = self._connection
        with reported_as_damage(self._db_path):
            connection.execute("BEGIN IMMEDIATE")
            try:
                lease.check(connection)
                existing = self._fetch(key)
                if existing is not None:
                    raise StageAlreadyRecorded(
                        f"run {self.run_dir}: {where} is already recorded (row {existing.seq}); "
                        "finished stages are never overwritten: skip it with has_stage()"
                    )
                telemetry_file = sha256 = size = None
                if arrays:
                    telemetry_file, sha256, size = self._write_telemetry(connection, key, arrays)
                seq = connection.execute(
                    "SELECT COALESCE(MAX(seq), 0) + 1 FROM stages"
                ).fetchone()[0]
                recorded_at = time.time()
                connection.execute(
                    f"INSERT INTO stages ({_STAGE_COLUMNS}) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (seq, *key, payload_json, telemetry_file, sha256, size, recorded_at),
                )
                self._commit()
            except BaseException:
                _rollback(connection)
                raise
        return recorded_at, seq, telemetry_file, sha256, size

    def _write_telemetry(
        self,
        connection: sqlite3.Connection,
        key: tuple[str, int, str],
        arrays: dict[str, np.ndarray],
    ) -> tuple[str, str, int]:
        relative = f"{TELEMETRY_DIR_NAME}/{key[0]}_{key[1]}_{key[2]}.npz"
        # Underscores may occur in names, so two keys can share a file name; never
        # let the second replace a file the first still refers to.
        other = connection.execute(
            "SELECT object, iteration, stage FROM stages WHERE telemetry_file = ?", (relative,)
        ).fetchone()
        if other is not None:
            raise ValueError(
                f"stage {key}: its telemetry file {relative} already belongs to stage "
                f"{tuple(other)}; choose names that do not collide"
            )
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        data = buffer.getvalue()
        write_atomically(self._root / relative, data, follow_folder_link=False)
        return relative, hashlib.sha256(data).hexdigest(), len(data)

    def _commit(self) -> None:
        self._connection.execute("COMMIT")

    # -- plumbing ------------------------------------------------------------------

    def _writer(self) -> Lease:
        if self._closed:
            raise BootstrapError(f"run {self.run_dir}: the log is closed")
        if self._lease is None:
            raise BootstrapError(
                f"run {self.run_dir}: opened read-only with RunLog.read; use RunLog.open to write"
            )
        return self._lease

    def _query(self, sql: str, arguments: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
        if self._closed:
            raise BootstrapError(f"run {self.run_dir}: the log is closed")
        with reported_as_damage(self._db_path):
            return self._connection.execute(sql, arguments).fetchall()

    def _fetch(self, key: tuple[str, int, str]) -> StageRecord | None:
        rows = self._query(
            f"SELECT {_STAGE_COLUMNS} FROM stages WHERE object = ? AND iteration = ? AND stage = ?",
            key,
        )
        return self._record(rows[0]) if rows else None

    def _record(self, row: tuple[Any, ...]) -> StageRecord:
        seq, object_id, iteration, stage, payload, telemetry_file, sha256, size, recorded_at = row
        try:
            data = json.loads(payload)
        except ValueError as exc:
            raise damaged(self._db_path, f"row {seq}: payload is not JSON ({exc})") from None
        return StageRecord(
            seq, object_id, iteration, stage, data, telemetry_file, sha256, size, recorded_at
        )

    def close(self) -> None:
        """Close the database and release the lease (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._connection.close()
        if self._lease is not None:
            self._lease.release()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        mode = "writer" if self.writable else "closed" if self._closed else "reader"
        return f"RunLog({str(self.run_dir)!r}, {mode})"


def _write_or_check_config(
    connection: sqlite3.Connection, run_dir: Path, db_path: Path, requested: RunConfig
) -> RunConfig:
    """Store ``requested`` in a new run, or check it equals the stored config."""
    with reported_as_damage(db_path):
        connection.execute("BEGIN IMMEDIATE")
        try:
            row = connection.execute("SELECT json FROM config WHERE id = 1").fetchone()
            if row is None:
                recorded = connection.execute("SELECT COUNT(*) FROM stages").fetchone()[0]
                if recorded:
                    raise damaged(db_path, f"{recorded} stages recorded but no run config")
                connection.execute(
                    "INSERT INTO config (id, json, created_at) VALUES (1, ?, ?)",
                    (requested.to_json(), time.time()),
                )
                connection.execute("COMMIT")
                return requested
            connection.execute("ROLLBACK")
        except BaseException:
            if connection.in_transaction:
                connection.execute("ROLLBACK")
            raise
    stored = RunConfig.from_json(row[0], source=f"{db_path}: table config")
    _check_same_settings(run_dir, stored, requested)
    return stored


def _check_same_settings(run_dir: Path, stored: RunConfig, requested: RunConfig) -> None:
    """BadInput naming each setting in which ``requested`` differs from the run's ``stored`` config."""
    differing = compare(stored, requested)
    if differing:
        old, new = stored.settings(), requested.settings()
        was = ", ".join(_describe(name, old.get(name, ABSENT)) for name in differing)
        asked = ", ".join(_describe(name, new.get(name, ABSENT)) for name in differing)
        same = "the same settings (the --catalog DIR it was made with, or a copy of its files)" if "catalog" in differing else (
            "the same settings")
        raise BadInput(f"run {run_dir} was started with {was}; you asked for {asked}: use {same} or a new --run DIR")


def _refuse_other_settings(run_dir: Path, db_path: Path, requested: RunConfig) -> None:
    """`_check_same_settings` on a read-only look at the stored config, so that a refused resume writes nothing.

    Anything unusual (no config yet, a file that is not a run log) is left to the check
    under the lease, which names it.
    """
    try:
        connection = connect_read_only(db_path)
    except BadInput:
        return
    try:
        row = connection.execute("SELECT json FROM config WHERE id = 1").fetchone()
    except sqlite3.Error:
        return
    finally:
        connection.close()
    if row is not None:
        _check_same_settings(run_dir, RunConfig.from_json(row[0], source=f"{db_path}: table config"), requested)
