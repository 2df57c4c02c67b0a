"""Tests of the resumable run log: config, stages, crash safety, lease, damage, seeds."""

from __future__ import annotations

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from contextlib import closing
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.runlog import (
    RunConfig,
    RunLog,
    StageAlreadyRecorded,
    acquire,
    compare,
)
from bootstrap.seeding import stage_seed

ROOT = Path(__file__).resolve().parent.parent


def make_config(**changes: object) -> RunConfig:
    config = RunConfig(
        seed=0,
        catalog_hash="3fa29c1d0b2e" + "0" * 52,
        sensor="camera",
        parameters={"d_eps": 0.01, "wipe": {"max_periods": 8}},
        package_version="0.1.0",
    )
    return replace(config, **changes)


def run_python(
    code: str, *args: str, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter with the repository on its path."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *args],
        capture_output=True,
        text=True,
        env=environment,
        timeout=60,
    )


def start_lease_holder(run_dir: Path) -> subprocess.Popen:
    """A second process that takes the run's lease and holds it until its stdin closes."""
    code = """
        import sys
        from bootstrap.runlog import acquire
        lease = acquire(sys.argv[1])
        print("held", flush=True)
        sys.stdin.readline()
        lease.release()
    """
    process = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code), str(run_dir)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert process.stdout.readline().strip() == "held"
    return process


def stop(process: subprocess.Popen, kill: bool = False) -> None:
    """End a `start_lease_holder` process (releasing, or by SIGKILL) and reap it."""
    if kill:
        process.kill()
    process.stdin.close()
    process.wait(timeout=30)
    process.stdout.close()


def sql(run_dir: Path, statement: str, *arguments: object) -> list[tuple]:
    """Run one statement on the run's database behind the log's back; return its rows."""
    with closing(sqlite3.connect(run_dir / "log.sqlite")) as db, db:
        return db.execute(statement, arguments).fetchall()


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return tmp_path / "runs" / "a"


@pytest.fixture
def live_holder(run_dir: Path) -> Iterator[subprocess.Popen]:
    run_dir.mkdir(parents=True)
    process = start_lease_holder(run_dir)
    yield process
    stop(process)


def test_config_json_round_trip_and_compare_names_each_setting() -> None:
    """RunConfig survives JSON, and compare names exactly the settings that differ."""
    config = make_config(parameters={"d_eps": 0.01, "wipe": {"max_periods": (8, 9)}})
    assert RunConfig.from_json(config.to_json()) == config
    assert compare(config, RunConfig.from_json(config.to_json())) == []
    other = make_config(
        seed=1,
        catalog_hash="f" * 64,
        sensor="haptic",
        parameters={"d_eps": 0.02, "wipe": {"max_periods": 8}, "extra": True},
        package_version="0.2.0",
    )
    assert compare(make_config(), other) == [
        "seed",
        "catalog",
        "sensor",
        "package_version",
        "parameters.d_eps",
        "parameters.extra",
    ]
    with pytest.raises(BadInput, match="seed"):
        make_config(seed=-1)
    with pytest.raises(BadInput, match="missing seed"):
        RunConfig.from_json(json.dumps({"sensor": "camera"}))


def test_a_refused_resume_leaves_the_run_byte_for_byte(run_dir: Path) -> None:
    """A reopen with other settings is refused before the lease is taken (its row would be a write): the folder's
    files and their bytes stay as they were."""
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("sponge_s", 1, "explore", {"s": 0.1}, {"x": np.arange(3.0)})
    before = {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    with pytest.raises(BadInput, match="was started with seed 0; you asked for seed 1"):
        RunLog.open(run_dir, make_config(seed=1))
    assert {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == before


def test_config_written_once_and_checked_on_reopen(run_dir: Path) -> None:
    """The config is stored once; a reopen with other settings names each one."""
    RunLog.open(run_dir, make_config()).close()
    RunLog.open(run_dir, make_config()).close()  # same settings: resumes
    with pytest.raises(BadInput) as error:
        RunLog.open(run_dir, make_config(seed=1))
    assert str(error.value) == (
        f"run {run_dir} was started with seed 0; you asked for seed 1: "
        "use the same settings or a new --run DIR"
    )
    with pytest.raises(BadInput) as error:
        RunLog.open(run_dir, make_config(sensor="haptic", parameters={"d_eps": 0.05}))
    message = str(error.value)
    for fragment in (
        "sensor camera",
        "you asked for sensor haptic",
        "parameters.d_eps 0.01",
        "parameters.d_eps 0.05",
        "parameters.wipe.max_periods 8",
        "no parameters.wipe.max_periods",
    ):
        assert fragment in message
    rows = sql(run_dir, "SELECT json FROM config")
    assert [RunConfig.from_json(row[0]) for row in rows] == [make_config()]
    # A refused resume leaves the lease free for the right settings.
    with RunLog.open(run_dir, make_config()) as log:
        assert log.config == make_config()


def test_another_catalog_is_named_as_a_hash_of_its_files(run_dir: Path) -> None:
    """A resume with another catalog says that the figures it names are hashes of the catalogs' object files, and which folder to give."""
    RunLog.open(run_dir, make_config()).close()
    with pytest.raises(BadInput) as error:
        RunLog.open(run_dir, make_config(catalog_hash="f" * 64))
    assert str(error.value) == (
        f"run {run_dir} was started with a catalog whose object files hash to 3fa29c1d0b2e; "
        "you asked for a catalog whose object files hash to ffffffffffff: use the same settings (the --catalog DIR it "
        "was made with, or a copy of its files) or a new --run DIR"
    )


def test_record_has_get_round_trip(run_dir: Path) -> None:
    """Recorded payloads and telemetry read back equal, in insertion order, also read-only."""
    force_n = np.linspace(0.0, 25.0, 300).reshape(100, 3)
    with RunLog.open(run_dir, make_config()) as log:
        assert not log.has_stage("sponge_s", 1, "experiment")
        assert log.get_stage("sponge_s", 1, "experiment") is None
        record = log.record_stage(
            "sponge_s", 1, "experiment", {"a": 1.0, "d": [0.5, 0.2], "n": np.int64(3)},
            telemetry={"force_n": force_n, "period": np.arange(100, dtype=np.int32)},
        )
        log.record_stage("sponge_s", 1, "ground", {"s": 0.013, "h": 0.079, "a": 1.0, "d": 0.2})
        log.record_stage("metal_can", 2, "ground", {"s": 0.0, "h": 0.086, "a": 0.4, "d": 0.6})
        assert log.has_stage("sponge_s", 1, "experiment")
        assert log.get_stage("sponge_s", 1, "experiment") == {"a": 1.0, "d": [0.5, 0.2], "n": 3}
        assert record.telemetry_file == "telemetry/sponge_s_1_experiment.npz"
    with RunLog.read(run_dir) as log:
        telemetry = log.load_telemetry("sponge_s", 1, "experiment")
        assert set(telemetry) == {"force_n", "period"}
        np.testing.assert_array_equal(telemetry["force_n"], force_n)
        assert telemetry["period"].dtype == np.int32
        assert log.load_telemetry("sponge_s", 1, "ground") == {}
        assert log.load_telemetry("sponge_s", 9, "ground") is None
        assert [r.key for r in log.stages()] == [
            ("sponge_s", 1, "experiment"),
            ("sponge_s", 1, "ground"),
            ("metal_can", 2, "ground"),
        ]
        assert [r.seq for r in log.stages()] == [1, 2, 3]
        assert [r.key for r in log.stages("metal_can")] == [("metal_can", 2, "ground")]
        assert [r.payload["a"] for r in log.stages(stage="ground")] == [1.0, 0.4]
        assert log.objects_done("ground") == ["sponge_s", "metal_can"]
        assert log.objects_done("experiment") == ["sponge_s"]
        with pytest.raises(BootstrapError, match="read-only"):
            log.record_stage("foam", 3, "ground", {})


def test_repeat_never_duplicates_or_overwrites(run_dir: Path) -> None:
    """Recording an existing key raises and leaves the row and its telemetry file as they were."""
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("foam", 1, "experiment", {"a": 1.0}, {"force_n": np.ones(10)})
        telemetry_file = run_dir / "telemetry" / "foam_1_experiment.npz"
        before = telemetry_file.read_bytes()
        with pytest.raises(StageAlreadyRecorded, match="already recorded"):
            log.record_stage("foam", 1, "experiment", {"a": 2.0}, {"force_n": np.zeros(10)})
        assert telemetry_file.read_bytes() == before
        assert len(log.stages()) == 1
        assert log.get_stage("foam", 1, "experiment") == {"a": 1.0}


def test_colliding_telemetry_names_never_replace_a_file(run_dir: Path) -> None:
    """Two keys with the same telemetry file name: the second is refused, the first kept."""
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("a_1", 2, "x", {}, {"force_n": np.ones(3)})
        with pytest.raises(ValueError, match="already belongs to stage"):
            log.record_stage("a", 1, "2_x", {}, {"force_n": np.zeros(3)})
        assert not log.has_stage("a", 1, "2_x")
        np.testing.assert_array_equal(log.load_telemetry("a_1", 2, "x")["force_n"], np.ones(3))


def test_sigkill_mid_stage_loses_only_that_stage(run_dir: Path) -> None:
    """A process killed after B's telemetry is written but before COMMIT keeps A and lacks B."""
    code = """
        import os, signal, sys
        import numpy as np
        from bootstrap.runlog import RunConfig, RunLog
        log = RunLog.open(sys.argv[1], RunConfig.from_json(sys.argv[2]))
        log.record_stage("sponge_s", 1, "experiment", {"a": 1.0}, {"force_n": np.arange(50.0)})
        # Stage B: BEGIN IMMEDIATE, telemetry renamed into place, row inserted, then death.
        RunLog._commit = lambda self: os.kill(os.getpid(), signal.SIGKILL)
        log.record_stage("sponge_s", 1, "ground", {"a": 1.0}, {"force_n": np.full(50, 9.0)})
        print("not reached")
    """
    child = run_python(code, str(run_dir), make_config().to_json())
    assert child.returncode == -signal.SIGKILL, child.stderr
    assert "not reached" not in child.stdout
    orphan = run_dir / "telemetry" / "sponge_s_1_ground.npz"
    assert orphan.exists()  # written before the commit that never came; kept
    with RunLog.open(run_dir, make_config()) as log:
        assert log.has_stage("sponge_s", 1, "experiment")
        np.testing.assert_array_equal(
            log.load_telemetry("sponge_s", 1, "experiment")["force_n"], np.arange(50.0)
        )
        assert not log.has_stage("sponge_s", 1, "ground")
        log.record_stage("sponge_s", 1, "ground", {"a": 1.0}, {"force_n": np.full(50, 2.0)})
        np.testing.assert_array_equal(
            log.load_telemetry("sponge_s", 1, "ground")["force_n"], np.full(50, 2.0)
        )
        assert [r.seq for r in log.stages()] == [1, 2]


def test_a_writer_killed_as_it_creates_the_run_leaves_a_run_that_resumes(run_dir: Path) -> None:
    """SIGKILL right after the new log is renamed into place: the log already holds its config, so readers and the resume accept it."""
    code = """
        import os, signal, sys
        from bootstrap.runlog import RunConfig, RunLog, lease
        lease._write_row = lambda connection: os.kill(os.getpid(), signal.SIGKILL)
        RunLog.open(sys.argv[1], RunConfig.from_json(sys.argv[2]))
        print("not reached")
    """
    child = run_python(code, str(run_dir), make_config().to_json())
    assert child.returncode == -signal.SIGKILL, child.stderr
    assert (run_dir / "log.sqlite").is_file()
    with RunLog.read_existing(run_dir) as existing:
        assert existing.config == make_config() and existing.stages() == []
    with pytest.raises(BadInput, match="was started with seed 0; you asked for seed 1"):
        RunLog.open(run_dir, make_config(seed=1))
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("sponge_s", 1, "ground", {"a": 1.0})
    with RunLog.read(run_dir) as log:
        assert [record.key for record in log.stages()] == [("sponge_s", 1, "ground")]


def test_live_lease_is_refused_with_its_pid(run_dir: Path, live_holder: subprocess.Popen) -> None:
    """A run whose lease another live process holds is refused: "run DIR is in use by pid N"."""
    expected = f"run {run_dir} is in use by pid {live_holder.pid}"
    with pytest.raises(BadInput) as error:
        acquire(run_dir)
    assert str(error.value) == expected
    with pytest.raises(BadInput) as error:
        RunLog.open(run_dir, make_config())
    assert str(error.value) == expected


@pytest.mark.parametrize(
    "tamper",
    ["UPDATE lease SET heartbeat_at = 0, acquired_at = 0", "UPDATE lease SET pid = 999999999", "DELETE FROM lease"],
    ids=["old-heartbeat", "dead-pid", "no-row"],
)
def test_a_live_holder_keeps_the_run_whatever_its_row_says(
    run_dir: Path, live_holder: subprocess.Popen, tamper: str
) -> None:
    """The kernel lock, not the lease row, decides: a live holder is refused however its row was altered."""
    sql(run_dir, tamper)
    with pytest.raises(BadInput, match=f"^run {run_dir} is in use by "):
        acquire(run_dir)


def test_a_killed_holder_is_taken_over_at_once(run_dir: Path) -> None:
    """A lease left by a SIGKILLed process is taken at once (the kernel released its lock), and its row replaced."""
    run_dir.mkdir(parents=True)
    holder = start_lease_holder(run_dir)
    stop(holder, kill=True)
    assert sql(run_dir, "SELECT pid FROM lease") == [(holder.pid,)]
    started = time.monotonic()
    with acquire(run_dir) as lease:
        assert time.monotonic() - started < 2.0
        assert sql(run_dir, "SELECT pid, token FROM lease") == [(os.getpid(), lease.token)]
        assert lease.took_over is not None and lease.took_over.pid == holder.pid


@pytest.mark.parametrize("pid", ["self", 1], ids=["own-pid", "pid-1"])
def test_a_left_row_naming_a_live_pid_does_not_block_the_run(run_dir: Path, pid: object) -> None:
    """A crashed holder's row naming a pid that is alive now (its own restart as pid 1 in a container) is taken over."""
    RunLog.open(run_dir, make_config()).close()
    pid = os.getpid() if pid == "self" else pid
    sql(
        run_dir,
        "INSERT INTO lease (id, pid, hostname, token, acquired_at, heartbeat_at) VALUES (1, ?, ?, 'old', 0, 0)",
        pid, socket.gethostname(),
    )
    with RunLog.open(run_dir, make_config()) as log:
        assert log.writable


def test_release_frees_the_run_and_a_second_open_in_the_same_process_is_refused(run_dir: Path) -> None:
    """While held, even this process cannot take the run twice; after release the next writer gets it."""
    run_dir.mkdir(parents=True)
    lease = acquire(run_dir)
    assert sql(run_dir, "SELECT pid, token FROM lease") == [(os.getpid(), lease.token)]
    with pytest.raises(BadInput, match=f"in use by pid {os.getpid()}"):
        acquire(run_dir)
    lease.release()
    assert sql(run_dir, "SELECT pid FROM lease") == []
    acquire(run_dir).release()


def _files(run_dir: Path) -> dict[str, bytes]:
    """Every file directly in the run folder and its bytes."""
    return {path.name: path.read_bytes() for path in sorted(run_dir.iterdir()) if path.is_file()}


def test_a_closed_run_is_one_file_that_readers_leave_as_it_was(run_dir: Path) -> None:
    """A writer's log is in WAL mode while it is open; closed (new or resumed), it is log.sqlite alone, which a reader does not change."""
    for resumes in range(2):
        with RunLog.open(run_dir, make_config()) as log:
            log.record_stage("sponge_s", resumes + 1, "ground", {"a": 1.0})
            assert {"log.sqlite-wal", "log.sqlite-shm"} <= set(_files(run_dir))
            with RunLog.read(run_dir) as live:  # a reader of the live run sees its stages
                assert len(live.stages()) == resumes + 1
        assert set(_files(run_dir)) == {"log.sqlite"}
        before = _files(run_dir)
        with RunLog.read(run_dir) as log:
            assert [r.key for r in log.stages()][-1] == ("sponge_s", resumes + 1, "ground")
        assert _files(run_dir) == before


def test_a_reader_open_when_the_writer_closes_keeps_the_wal_for_the_next_writer(run_dir: Path) -> None:
    """A reader still open when the writer closes keeps the log in WAL mode (readable); the next writer's close makes it one file."""
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("sponge_s", 1, "ground", {"a": 1.0})
        reader = RunLog.read(run_dir)
    try:
        assert [r.key for r in reader.stages()] == [("sponge_s", 1, "ground")]
    finally:
        reader.close()
    with RunLog.read(run_dir) as log:
        assert len(log.stages()) == 1
    RunLog.open(run_dir, make_config()).close()
    assert set(_files(run_dir)) == {"log.sqlite"}


def _empty_log(run: Path) -> None:
    run.mkdir(parents=True)
    (run / "log.sqlite").write_bytes(b"")


def _telemetry_without_log(run: Path) -> None:
    (run / "telemetry").mkdir(parents=True)
    (run / "telemetry" / "sponge_s_1_experiment.npz").write_bytes(b"an old run's arrays")


def _wal_without_log(run: Path) -> None:
    run.mkdir(parents=True)
    (run / "log.sqlite-wal").write_bytes(b"committed pages")


def _unrelated_files(run: Path) -> None:
    (run / "thesis").mkdir(parents=True)
    (run / "thesis" / "chapter1.tex").write_text("\\section{Wiping}")
    (run / "notes.txt").write_text("mine")


def _symlinked_log(run: Path) -> None:
    run.mkdir(parents=True)
    other = run.parent / "other"
    RunLog.open(other, make_config()).close()
    (run / "log.sqlite").symlink_to(other / "log.sqlite")


def _symlinked_telemetry(run: Path) -> None:
    RunLog.open(run, make_config()).close()
    (run / "telemetry").rmdir()
    (run.parent / "victims").mkdir()
    (run / "telemetry").symlink_to(run.parent / "victims")


@pytest.mark.parametrize(
    "make, fragment",
    [
        (_empty_log, "log.sqlite: not a usable run log (empty file"),
        (_telemetry_without_log, "telemetry"),
        (_wal_without_log, "log.sqlite-wal"),
        (_unrelated_files, "notes.txt"),
        (_symlinked_log, "log.sqlite: not a usable run log (a symbolic link"),
        (_symlinked_telemetry, "telemetry: a symbolic link"),
    ],
    ids=["empty-log", "telemetry-without-log", "wal-without-log", "unrelated-files", "symlinked-log", "symlinked-telemetry"],
)
def test_a_folder_that_is_neither_a_run_nor_new_is_refused_and_kept(
    run_dir: Path, make, fragment: str
) -> None:
    """A writer opens a valid run or an empty/new folder; anything else is BadInput and stays byte for byte."""
    make(run_dir)
    snapshot = _tree(run_dir.parent)
    with pytest.raises(BadInput) as error:
        RunLog.open(run_dir, make_config())
    assert fragment in str(error.value)
    assert "\n" not in str(error.value)
    assert _tree(run_dir.parent) == snapshot


def _tree(folder: Path) -> dict[str, object]:
    return {
        str(p.relative_to(folder)): ("link", os.readlink(p)) if p.is_symlink() else "dir" if p.is_dir() else p.read_bytes()
        for p in sorted(folder.rglob("*"))
    }


def test_telemetry_never_follows_a_symlink_planted_at_the_old_temporary_name(run_dir: Path) -> None:
    """A symlink at the predictable .NAME.PID.tmp of old is never written through; the victim keeps its bytes."""
    RunLog.open(run_dir, make_config()).close()
    victim = run_dir.parent / "victim"
    victim.write_bytes(b"precious")
    (run_dir / "telemetry" / f".foam_1_experiment.npz.{os.getpid()}.tmp").symlink_to(victim)
    with RunLog.open(run_dir, make_config()) as log:
        log.record_stage("foam", 1, "experiment", {"a": 1.0}, {"force_n": np.arange(5.0)})
        np.testing.assert_array_equal(log.load_telemetry("foam", 1, "experiment")["force_n"], np.arange(5.0))
    assert victim.read_bytes() == b"precious"


def test_a_symlink_at_a_telemetry_file_is_refused_and_its_victim_untouched(run_dir: Path) -> None:
    """A symlink planted where a stage's telemetry goes is BadInput naming it; the stage is not recorded."""
    RunLog.open(run_dir, make_config()).close()
    victim = run_dir.parent / "victim"
    victim.write_bytes(b"precious")
    (run_dir / "telemetry" / "foam_1_experiment.npz").symlink_to(victim)
    with RunLog.open(run_dir, make_config()) as log:
        with pytest.raises(BadInput, match="foam_1_experiment.npz.*symbolic link"):
            log.record_stage("foam", 1, "experiment", {"a": 1.0}, {"force_n": np.arange(5.0)})
        assert not log.has_stage("foam", 1, "experiment")
    assert victim.read_bytes() == b"precious"


def test_truncated_telemetry_is_bad_input_and_kept(run_dir: Path) -> None:
    """A truncated telemetry file gives BadInput naming it; the file and the row stay."""
    with RunLog.open(run_dir, make_config()) as log:
        force_n = np.random.default_rng(0).normal(size=1000)
        log.record_stage("foam", 1, "experiment", {"a": 1.0}, {"force_n": force_n})
    path = run_dir / "telemetry" / "foam_1_experiment.npz"
    truncated = path.read_bytes()[:100]
    path.write_bytes(truncated)
    with RunLog.read(run_dir) as log:
        with pytest.raises(BadInput) as error:
            log.load_telemetry("foam", 1, "experiment")
        assert str(path) in str(error.value)
        assert "nothing was deleted" in str(error.value)
        assert log.has_stage("foam", 1, "experiment")
    assert path.read_bytes() == truncated


@pytest.mark.parametrize(
    "contents",
    [b"not a database, just text\n" * 200, "sqlite_without_our_tables"],
    ids=["garbage", "foreign-sqlite"],
)
def test_damaged_database_is_bad_input_and_kept(run_dir: Path, contents: bytes | str) -> None:
    """A log.sqlite that is not a run log gives BadInput naming it; nothing changes or goes."""
    run_dir.mkdir(parents=True)
    db_path = run_dir / "log.sqlite"
    if contents == "sqlite_without_our_tables":
        sql(run_dir, "CREATE TABLE results (x REAL)")
    else:
        db_path.write_bytes(contents)
    before = db_path.read_bytes()
    for open_log in (lambda: RunLog.open(run_dir, make_config()), lambda: RunLog.read(run_dir)):
        with pytest.raises(BadInput) as error:
            open_log()
        assert str(error.value).startswith(f"{db_path}: not a usable run log")
        assert "nothing was deleted" in str(error.value)
    assert db_path.read_bytes() == before
    assert sorted(p.name for p in run_dir.iterdir()) == ["log.sqlite"]


def test_a_log_damaged_inside_is_bad_input_for_writer_and_readers_and_kept(run_dir: Path) -> None:
    """A run log with a garbled page (not a kill's doing: a disk, a copy) is refused before anything writes to it, by readers too."""
    with RunLog.open(run_dir, make_config()) as log:
        for index in range(12):
            log.record_stage("sponge_s", index + 1, "experiment", {"note": "x" * 3000, "index": index})
    db_path = run_dir / "log.sqlite"
    data = bytearray(db_path.read_bytes())
    page = 4096
    assert len(data) >= 8 * page
    data[len(data) - 2 * page : len(data) - 2 * page + 512] = b"\xff" * 512  # one page of the stages' payloads
    db_path.write_bytes(bytes(data))
    for open_log in (lambda: RunLog.open(run_dir, make_config()), lambda: RunLog.read(run_dir)):
        with pytest.raises(BadInput) as error:
            open_log().close()
        assert str(error.value).startswith(f"{db_path}: not a usable run log")
        assert "nothing was deleted" in str(error.value)
        assert db_path.read_bytes() == bytes(data)
    assert sorted(p.name for p in run_dir.iterdir()) == ["log.sqlite", "telemetry"]


def test_missing_run_without_create_is_bad_input(run_dir: Path) -> None:
    """Opening a run that does not exist with create=False fails and creates nothing."""
    with pytest.raises(BadInput, match="does not exist"):
        RunLog.open(run_dir, make_config(), create=False)
    with pytest.raises(BadInput, match="does not exist"):
        RunLog.read(run_dir)
    assert not run_dir.exists()


def test_stage_seeds_are_stable_across_processes() -> None:
    """stage_seed is equal in processes with different hash salts, and differs per key."""
    keys = [
        (0, "sponge_s", 1, "experiment"),
        (0, "sponge_s", 2, "experiment"),
        (0, "metal_can", 1, "experiment"),
        (0, "sponge_s", 1, "explore"),
        (1, "sponge_s", 1, "experiment"),
    ]
    code = """
        import json, sys
        from bootstrap.seeding import stage_seed
        keys = json.loads(sys.argv[1])
        print(json.dumps([stage_seed(*key).generate_state(4).tolist() for key in keys]))
    """
    here = [stage_seed(*key).generate_state(4).tolist() for key in keys]
    for salt in ("1", "2"):
        child = run_python(code, json.dumps(keys), env={"PYTHONHASHSEED": salt})
        assert child.returncode == 0, child.stderr
        assert json.loads(child.stdout) == here
    assert len({tuple(state) for state in here}) == len(keys)
    draws = np.random.default_rng(stage_seed(*keys[0])).random(3)
    np.testing.assert_array_equal(draws, np.random.default_rng(stage_seed(*keys[0])).random(3))
