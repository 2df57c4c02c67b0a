"""How the command line fails: interrupts, OS and SQLite errors, hostile or read-only folders.

Every case checks the exit code (130 interrupted, 2 bad input, 1 anything else), one
line on stderr, no traceback, and what is left in the run folder.  Signals, namespaces,
mounts and crashes run the CLI as its own process; the rest run it in this one (the
``run`` fixture).  The runs are tiny (``--objects sponge_s``, about 4 s).
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, str(ROOT / "cli.py")]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
CAMPAIGN = ["campaign", "--objects", "sponge_s", "--json"]


def cli(args: list[str], prefix: list[str] = (), cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the CLI as its own process; ``prefix`` wraps it (``unshare ...``)."""
    return subprocess.run(
        [*prefix, *CLI, *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout
    )


def one_line(stderr: str) -> str:
    """The only line of ``stderr``; fails on a traceback or more lines."""
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    return lines[0]


def _without_wall_times(value: object) -> object:
    if isinstance(value, dict):
        return {k: _without_wall_times(v) for k, v in value.items() if not k.endswith("wall_s")}
    if isinstance(value, list):
        return [_without_wall_times(v) for v in value]
    return value


def stage_rows(run: Path) -> list[tuple]:
    """(object, iteration, stage, payload without wall times, telemetry sha256) per stage; [] before the log exists."""
    if not (run / "log.sqlite").is_file():
        return []
    try:
        with closing(sqlite3.connect(f"file:{run / 'log.sqlite'}?mode=ro", uri=True)) as db:
            rows = db.execute(
                "SELECT object, iteration, stage, payload, telemetry_sha256 FROM stages ORDER BY seq"
            ).fetchall()
    except sqlite3.OperationalError:  # being created, or no tables yet
        return []
    return [(o, i, s, _without_wall_times(json.loads(p)), h) for o, i, s, p, h in rows]


def lease_rows(run: Path) -> list[tuple]:
    with closing(sqlite3.connect(f"file:{run / 'log.sqlite'}?mode=ro", uri=True)) as db:
        return db.execute("SELECT pid FROM lease").fetchall()


def start_campaign(run: Path, prefix: list[str] = ()) -> subprocess.Popen:
    """A campaign in its own session (so a signal to its group reaches every process of it)."""
    return subprocess.Popen(
        [*prefix, *CLI, *CAMPAIGN, "--run", str(run)],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )


def wait_for_stages(run: Path, count: int, process: subprocess.Popen, timeout_s: float = 90.0) -> None:
    deadline = time.monotonic() + timeout_s
    while len(stage_rows(run)) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the campaign recorded no stage in time"
        time.sleep(0.05)


def tree(folder: Path) -> dict[str, object]:
    """Every entry below ``folder``: file bytes, link targets and folders (to prove nothing changed)."""
    entries: dict[str, object] = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            entries[key] = ("link", os.readlink(path))
        elif path.is_dir():
            entries[key] = "dir"
        else:
            entries[key] = path.read_bytes()
    return entries


def _works(command: list[str]) -> bool:
    try:
        return subprocess.run(command, capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def pid_namespace_prefix() -> list[str]:
    """``unshare`` into a new pid namespace (the command is pid 1 there), or skip."""
    for prefix in (["unshare", "-pf", "--mount-proc"], ["unshare", "-rpf", "--mount-proc"]):
        if _works([*prefix, "true"]):
            return prefix
    pytest.skip("no permission to create a pid namespace (unshare -pf --mount-proc)")


_READ_ONLY = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" && ! touch "$0/.probe" 2>/dev/null && exec "$@"'


def read_only_prefix(folder: Path) -> list[str]:
    """A prefix that runs a command with ``folder`` mounted read-only (a private mount namespace), or skip."""
    for unshare in (["unshare", "-m"], ["unshare", "-rm"]):
        prefix = [*unshare, "sh", "-c", _READ_ONLY, str(folder)]
        if _works([*prefix, "true"]):
            return prefix
    pytest.skip("no permission to mount a folder read-only (unshare -m)")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, list[dict]]:
    """An uninterrupted sponge_s campaign (seed 0) and its rows as `campaign --json` prints them."""
    sys.path.insert(0, str(ROOT))
    from bootstrap.catalog import load_catalog
    from bootstrap.cycle.engine import run_objects

    run = tmp_path_factory.mktemp("reference") / "run"
    rows = run_objects(run, load_catalog(), ["sponge_s"], seed=0)
    return run, json.loads(json.dumps(rows))


def assert_resumes_to(run: Path, reference: tuple[Path, list[dict]], prefix: list[str] | None = None, invoke=None) -> None:
    """Running the campaign again on ``run`` (a process, or ``invoke`` in this one) ends with the reference's rows and stages."""
    if invoke is None:
        resumed = cli([*CAMPAIGN, "--run", str(run)], prefix=prefix or [])
    else:
        resumed = invoke([*CAMPAIGN, "--run", str(run)], run.parent)
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads(resumed.stdout)["rows"] == reference[1]
    assert stage_rows(run) == stage_rows(reference[0])


# -- defect 1: interrupts ----------------------------------------------------------


def interrupt_campaign(run: Path, signum: int) -> None:
    """Start a campaign, send ``signum`` once it has recorded a stage; check exit 130, one line, the lease freed."""
    process = start_campaign(run)
    wait_for_stages(run, 1, process)
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert one_line(err) == "bootstrap: interrupted; run it again to resume"
    assert out == ""
    assert lease_rows(run) == []  # nothing for the next run to wait for
    assert 1 <= len(stage_rows(run)) < 6
    assert sorted(path.name for path in run.iterdir()) == ["log.sqlite", "telemetry"]  # closed: no -wal, -shm


def test_sigint_exits_130_with_one_line_and_releases_the_lease(tmp_path):
    """Ctrl-C mid-campaign exits 130 (not 0: `campaign && plot` must stop) with one line; the lease is released."""
    interrupt_campaign(tmp_path / "run", signal.SIGINT)


@pytest.mark.slow
def test_sigterm_releases_the_lease_and_the_resume_equals_an_uninterrupted_run(tmp_path, reference, run):
    """SIGTERM mid-campaign: exit 130, one line, the lease released, and the next run resumes to the uninterrupted result."""
    interrupt_campaign(tmp_path / "run", signal.SIGTERM)
    assert_resumes_to(tmp_path / "run", reference, invoke=run)


def test_an_interrupt_of_a_command_without_a_run_exits_130(tmp_path):
    """SIGINT during `wipe` exits 130 with one line that does not promise a resume."""
    frames = tmp_path / "frames"
    process = subprocess.Popen(
        [*CLI, "wipe", "sponge_s", "--periods", "6", "--frames", str(frames)],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )
    deadline = time.monotonic() + 60
    while not frames.exists():  # the command is running (its outputs are open)
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert one_line(err) == "bootstrap: interrupted"


def test_an_interrupt_while_the_command_starts_exits_130_in_one_line():
    """Ctrl-C during the command's imports (its first 0.2 s): exit 130, one line, no traceback.

    The interrupt is raised where the first heavy import would run, so the test does not race the clock.
    """
    starter = (
        "import builtins, runpy, sys\n"
        "real = builtins.__import__\n"
        "def interrupted(name, *args, **kwargs):\n"
        "    if name == 'typer':\n"
        "        raise KeyboardInterrupt\n"
        "    return real(name, *args, **kwargs)\n"
        "builtins.__import__ = interrupted\n"
        f"sys.argv = [{str(ROOT / 'cli.py')!r}, 'objects']\n"
        f"runpy.run_path({str(ROOT / 'cli.py')!r}, run_name='__main__')\n"
    )
    result = subprocess.run([sys.executable, "-c", starter], env=ENV, capture_output=True, text=True, timeout=60)
    assert result.returncode == 130, result.stderr
    assert one_line(result.stderr) == "bootstrap: interrupted"
    assert result.stdout == ""


# -- defect 2: a crashed holder in a pid namespace ------------------------------------


@pytest.mark.slow
def test_a_run_killed_as_pid_1_is_taken_over_by_the_next_pid_1(tmp_path, reference):
    """In a pid namespace every start is pid 1: a SIGKILLed run is resumed at the next start, not refused."""
    prefix = pid_namespace_prefix()
    run = tmp_path / "run"
    process = start_campaign(run, prefix)
    wait_for_stages(run, 1, process)
    os.killpg(process.pid, signal.SIGKILL)
    process.communicate(timeout=30)
    assert lease_rows(run) == [(1,)]  # the dead holder's row is left behind, with pid 1
    assert_resumes_to(run, reference, prefix)


# -- defect 3: a run folder is a run or new -------------------------------------------


@pytest.mark.parametrize("command", [CAMPAIGN, ["table"], ["mtrnn", "table"], ["evaluate"]])
def test_an_empty_log_is_refused_and_kept(tmp_path, run, command):
    """A 0-byte log.sqlite exits 2 with one line naming it as empty, writer and readers alike; nothing is written into the folder."""
    invoke, run = run, tmp_path / "run"
    run.mkdir()
    (run / "log.sqlite").write_bytes(b"")
    result = invoke([*command, "--run", str(run)], tmp_path)
    assert result.returncode == 2, result.stderr
    line = one_line(result.stderr)
    assert f"{run / 'log.sqlite'}: not a usable run log (empty file, 0 bytes)" in line
    assert line.endswith("move the file away or redo the run in a new folder"), line  # advice a reader can take too
    assert tree(run) == {"log.sqlite": b""}


def test_telemetry_without_its_log_is_refused_and_kept(tmp_path, run):
    """A run whose log.sqlite is gone (telemetry/ left) is not restarted over: exit 2, its files untouched."""
    invoke, run = run, tmp_path / "run"
    (run / "telemetry").mkdir(parents=True)
    (run / "telemetry" / "sponge_s_1_experiment.npz").write_bytes(b"old run's data")
    before = tree(run)
    result = invoke([*CAMPAIGN, "--run", str(run), "--seed", "7"], tmp_path)
    assert result.returncode == 2, result.stderr
    assert "telemetry" in one_line(result.stderr)
    assert tree(run) == before


# -- defect 4: a read-only run ------------------------------------------------------


@pytest.mark.slow
def test_a_read_only_run_can_be_read(tmp_path, reference):
    """`table` and `plot` read a run on a read-only mount (immutable fallback); writing there exits 2."""
    import shutil

    run = tmp_path / "run"
    shutil.copytree(reference[0], run)
    prefix = read_only_prefix(run)
    table = cli(["table", "--run", str(run), "--format", "json"], prefix=prefix)
    assert table.returncode == 0, table.stderr
    assert json.loads(table.stdout)[0]["a"] == pytest.approx(reference[1][0]["a"])
    plot = cli(["plot", "--run", str(run), "--out", str(tmp_path / "plots")], prefix=prefix)
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "plots" / "predictions.png").is_file()
    into_run = cli(["plot", "--run", str(run)], prefix=prefix)
    assert into_run.returncode == 2
    assert "--out" in one_line(into_run.stderr)
    resume = cli([*CAMPAIGN, "--run", str(run)], prefix=prefix)
    assert resume.returncode == 2
    assert str(run) in one_line(resume.stderr)


# -- defect 5: the reference object ---------------------------------------------------


@pytest.mark.parametrize(
    "command",
    [["campaign", "--objects", "foam", "--run", "RUN"], ["cycle", "foam", "--run", "RUN"], ["wipe", "foam"]],
    ids=["campaign", "cycle", "wipe"],
)
def test_a_catalog_without_the_reference_object_is_refused_first(tmp_path, run, command):
    """A catalog lacking sponge_s (which grounds the action) exits 2 naming it, before a run is created."""
    invoke, run = run, tmp_path / "run"
    catalog = tmp_path / "catalog"
    catalog.mkdir()
    (catalog / "foam.toml").write_bytes((ROOT / "objects" / "foam.toml").read_bytes())
    args = [str(run) if arg == "RUN" else arg for arg in command]
    result = invoke([*args, "--catalog", str(catalog)], tmp_path)
    assert result.returncode == 2, result.stderr
    line = one_line(result.stderr)
    assert "sponge_s" in line and "catalog" in line
    assert not run.exists()


# -- defect 6: values that pass validation break the simulator -----------------------------


@pytest.mark.parametrize(
    "key, value",
    [("youngs_modulus_pa", "1e308"), ("size_mm", "[1e308, 60.0, 79.0]")],
    ids=["modulus", "size"],
)
def test_huge_catalog_values_exit_2_not_in_the_simulator(tmp_path, key, value):
    """A modulus or size of 1e308 exits 2 naming the key and its bound (it segfaulted or overflowed PyBullet)."""
    catalog = tmp_path / "catalog"
    catalog.mkdir()
    text = (ROOT / "objects" / "sponge_s.toml").read_text()
    lines = [f"{key} = {value}" if line.startswith(f"{key} =") else line for line in text.splitlines()]
    (catalog / "sponge_s.toml").write_text("\n".join(lines) + "\n")
    result = cli(["wipe", "sponge_s", "--periods", "1", "--no-camera", "--catalog", str(catalog)], timeout=60)
    assert result.returncode == 2, (result.returncode, result.stderr)
    line = one_line(result.stderr)
    assert key in line and "1e+308" in line and "<=" in line


# -- defect 7: --periods is bounded ---------------------------------------------------------


def test_periods_are_capped_and_the_cap_is_in_the_help(tmp_path, run):
    """--periods 1000000 exits 2 at once naming the cap of 50, which `wipe --help` states."""
    result = run(["wipe", "sponge_s", "--no-camera", "--periods", "1000000"], tmp_path)
    assert result.returncode == 2, result.stderr
    line = one_line(result.stderr)
    assert "--periods" in line and "1000000" in line and "50" in line
    help_text = run(["wipe", "--help"], tmp_path).stdout
    assert "50" in " ".join(help_text.split())


# -- defect 8: OS and SQLite errors ----------------------------------------------------------


@pytest.mark.parametrize("where", ["under_a_file", "in_proc"])
def test_a_run_that_cannot_be_created_is_one_line(tmp_path, run, where):
    """--run under a file or in /proc exits 2 with one line naming it, before any simulation."""
    invoke = run
    if where == "under_a_file":
        (tmp_path / "afile").write_text("x")
        run = tmp_path / "afile" / "run"
    else:
        run = Path("/proc") / f"bootstrap-test-{os.getpid()}" / "run"
    result = invoke([*CAMPAIGN, "--run", str(run)], tmp_path)
    assert result.returncode == 2, result.stderr
    assert str(run) in one_line(result.stderr)


@pytest.mark.parametrize(
    "args",
    [
        ["wipe", "sponge_s", "--periods", "1", "--frames", "RO/frames"],
        ["wipe", "sponge_s", "--periods", "1", "--video", "RO/clip.mp4"],
        ["haptic", "absorb", "--plot", "RO/plots"],
        [*CAMPAIGN, "--run", "RO/run"],
    ],
    ids=["frames", "video", "plot", "run"],
)
def test_an_output_on_a_read_only_mount_exits_2_before_simulating(tmp_path, args):
    """--frames, --video, --plot and --run on a read-only mount exit 2 with one line (checked before any simulation)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    prefix = read_only_prefix(folder)
    result = cli([arg.replace("RO", str(folder)) for arg in args], prefix=prefix, timeout=60)
    assert result.returncode == 2, result.stderr
    assert str(folder) in one_line(result.stderr)
    assert list(folder.iterdir()) == []


def _fail_at_second_call(monkeypatch, owner, name: str, error: BaseException) -> None:
    """Make ``owner.name`` raise ``error`` on its second call (the first runs as usual)."""
    original, calls = getattr(owner, name), []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise error
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, failing)


@pytest.mark.slow
@pytest.mark.parametrize("where", ["telemetry", "commit"])
def test_a_full_disk_is_one_line_and_the_resume_equals_an_uninterrupted_run(tmp_path, reference, run, monkeypatch, where):
    """ENOSPC at the second telemetry write or SQLite commit: exit 1, one line, a consistent log, an exact resume."""
    from bootstrap.runlog import log

    if where == "telemetry":
        _fail_at_second_call(monkeypatch, log, "write_atomically", OSError(28, "No space left on device", "x.npz"))
    else:
        _fail_at_second_call(monkeypatch, log.RunLog, "_commit", sqlite3.OperationalError("database or disk is full"))
    invoke, run = run, tmp_path / "run"
    failed = invoke([*CAMPAIGN, "--run", str(run)], tmp_path)
    assert failed.returncode == 1, failed.stderr
    line = one_line(failed.stderr)
    assert ("No space left on device" in line) or ("disk is full" in line), line
    assert str(run) in line and "run it again to resume" in line
    kept, complete = stage_rows(run), stage_rows(reference[0])
    assert 1 <= len(kept) < len(complete) and kept == complete[: len(kept)]
    monkeypatch.undo()
    assert_resumes_to(run, reference, invoke=invoke)


_TMPFS = """
set -e
mount -t tmpfs -o size=160k tmpfs "$MNT"
set +e
"$@" --run "$MNT/run" > "$OUT/first.out" 2> "$OUT/first.err"; echo $? > "$OUT/first.rc"
cp -a "$MNT/run" "$OUT/after_failure"
mount -o remount,size=16m "$MNT"
"$@" --run "$MNT/run" > "$OUT/second.out" 2> "$OUT/second.err"; echo $? > "$OUT/second.rc"
cp -a "$MNT/run" "$OUT/resumed"
"""


@pytest.mark.slow
def test_a_real_full_disk_leaves_a_consistent_log_that_resumes_exactly(tmp_path, reference):
    """A campaign on a 160 KiB tmpfs fails with one line, exit 1; after growing it, the resume equals the uninterrupted run."""
    unshare = next((u for u in (["unshare", "-m"], ["unshare", "-rm"]) if _works([*u, "sh", "-c", "mount -t tmpfs tmpfs /mnt"])), None)
    if unshare is None:
        pytest.skip("no permission to mount a tmpfs (unshare -m)")
    mount_point, out = tmp_path / "mnt", tmp_path / "out"
    mount_point.mkdir()
    out.mkdir()
    subprocess.run(
        [*unshare, "sh", "-c", _TMPFS, "sh", *CLI, *CAMPAIGN],
        env={**ENV, "MNT": str(mount_point), "OUT": str(out)}, check=True, timeout=300,
    )
    assert (out / "first.rc").read_text().strip() == "1", (out / "first.err").read_text()
    line = one_line((out / "first.err").read_text())
    assert "No space left on device" in line or "disk is full" in line, line
    kept = stage_rows(out / "after_failure")
    assert kept == stage_rows(reference[0])[: len(kept)]  # a prefix of the uninterrupted run's stages
    assert (out / "second.rc").read_text().strip() == "0", (out / "second.err").read_text()
    assert json.loads((out / "second.out").read_text())["rows"] == reference[1]
    assert stage_rows(out / "resumed") == stage_rows(reference[0])


# -- defect 9: symlinks planted in outputs ---------------------------------------------------


@pytest.mark.slow
def test_plot_refuses_to_write_through_a_planted_symlink(tmp_path, reference, run):
    """A symlink planted where `plot` writes a PNG exits 2 naming it; the file it points to is untouched."""
    out = tmp_path / "plots"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "predictions.png").symlink_to(victim)
    result = run(["plot", "--run", str(reference[0]), "--out", str(out)], tmp_path)
    assert result.returncode == 2, result.stderr
    assert "predictions.png" in one_line(result.stderr)
    assert victim.read_text() == "precious"


# -- defect 11: a payload of the wrong shape ------------------------------------------------


@pytest.mark.parametrize("command", ["table", "plot"])
def test_a_payload_of_the_wrong_shape_is_a_damaged_log(tmp_path, run, command):
    """A stage payload that is JSON of the wrong structure makes `table`/`plot` exit 2 naming the log, not crash."""
    from bootstrap.catalog import load_catalog
    from bootstrap.cycle.config import ExperimentConfig
    from bootstrap.cycle.engine import run_config
    from bootstrap.runlog import RunLog

    invoke, run = run, tmp_path / "run"
    with RunLog.open(run, run_config(load_catalog(), 0, ExperimentConfig())) as log:
        log.record_stage("sponge_s", 1, "explore", {"softness_m": 0.03})
        log.record_stage("sponge_s", 1, "experiment", {"main": [1, 2, 3], "exploration": 7})
        log.record_stage("sponge_s", 1, "execution", {"execution": "none"})
    before = tree(run)
    result = invoke([command, "--run", str(run), *(["--out", str(tmp_path / "p")] if command == "plot" else [])], tmp_path)
    assert result.returncode == 2, result.stderr
    line = one_line(result.stderr)
    assert str(run / "log.sqlite") in line and "payload" in line
    assert tree(run) == before


# -- defect 12: --run edge cases ------------------------------------------------------------


@pytest.mark.parametrize("command", [CAMPAIGN, ["cycle", "sponge_s"], ["table"], ["plot"]], ids=lambda c: c[0])
def test_an_empty_run_path_is_bad_input(tmp_path, run, command):
    """`--run ''` exits 2 with one line instead of meaning the current directory; nothing is written there."""
    result = run([*command, "--run", ""], tmp_path)
    assert result.returncode == 2, result.stderr
    assert "--run ''" in one_line(result.stderr)
    assert list(tmp_path.iterdir()) == []


def test_a_run_path_with_a_newline_keeps_the_error_on_one_line(tmp_path, run):
    """A --run path holding a newline (or an escape code) is shown escaped, on one line."""
    for name in ("a\nb", "a\x1b[31mred"):
        result = run(["table", "--run", str(tmp_path / name)], tmp_path)
        assert result.returncode == 2, result.stderr
        line = one_line(result.stderr)
        assert "\x1b" not in line and ("\\n" in line or "\\x1b" in line), line


# -- readers change nothing; unreadable runs ---------------------------------------------------


@pytest.mark.slow
def test_readers_leave_a_resumed_run_byte_for_byte(tmp_path, reference, run):
    """A resumed campaign's folder is its files alone; `table`, `evaluate`, `plot --out` elsewhere and a refusing reader change none."""
    import shutil

    invoke, folder = run, tmp_path / "run"
    shutil.copytree(reference[0], folder)
    resumed = invoke([*CAMPAIGN, "--run", str(folder)], tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    before = tree(folder)
    assert [name for name in before if not name.startswith("telemetry")] == ["log.sqlite"]
    for command, code in (
        (["table"], 0), (["evaluate"], 0), (["plot", "--out", str(tmp_path / "plots")], 0), (["mtrnn", "table"], 2),
    ):
        result = invoke([*command, "--run", str(folder)], tmp_path)
        assert result.returncode == code, (command, result.stderr)
        assert tree(folder) == before, command


@pytest.mark.slow
def test_a_live_run_can_be_read_and_its_writer_leaves_one_file(tmp_path):
    """`table` reads a campaign while it runs; once the campaign ends its log is one file again (no -wal, -shm)."""
    folder = tmp_path / "run"
    process = start_campaign(folder)
    wait_for_stages(folder, 1, process)
    assert {"log.sqlite-wal", "log.sqlite-shm"} <= {path.name for path in folder.iterdir()}
    table = cli(["table", "--run", str(folder), "--format", "json"])
    assert table.returncode == 0, table.stderr
    _, err = process.communicate(timeout=120)
    assert process.returncode == 0, err
    assert sorted(path.name for path in folder.iterdir()) == ["log.sqlite", "telemetry"]


def as_another_user() -> list[str]:
    """A prefix that runs a command as a user whom file permissions bind: nobody when this is root (setpriv), or skip."""
    if os.geteuid() != 0:
        return []
    prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    if _works([*prefix, "true"]):
        return prefix
    pytest.skip("running as root without setpriv: file permissions cannot be tested")


@pytest.fixture
def shared_dir() -> Path:
    """A folder another user may enter (tmp_path's parents are private to this one)."""
    import shutil
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="wipe-bootstrap-test-"))
    folder.chmod(0o777)
    yield folder
    for path in [folder, *folder.rglob("*")]:
        path.chmod(0o777 if path.is_dir() else 0o666)
    shutil.rmtree(folder)


def _small_run(folder: Path, sensor: str = "camera") -> Path:
    """A run log with a config and no stages (enough for the checks that come before reading stages)."""
    from bootstrap.runlog import RunConfig, RunLog

    RunLog.open(folder, RunConfig(0, "catalog", sensor, {}, "test")).close()
    return folder


@pytest.mark.parametrize("what", ["log", "folder"])
def test_an_unreadable_run_is_bad_input_naming_its_log(shared_dir, what):
    """A log.sqlite (or run folder) the user may not read: readers and writers exit 2 with `--run X: cannot read X/log.sqlite: Permission denied`."""
    prefix = as_another_user()
    folder = _small_run(shared_dir / "run")
    (folder / "log.sqlite" if what == "log" else folder).chmod(0)
    env_dir = shared_dir / "home"
    env_dir.mkdir(mode=0o777)
    env_dir.chmod(0o777)
    env = {**ENV, "HOME": str(env_dir), "MPLCONFIGDIR": str(env_dir)}
    commands = [["table"], ["mtrnn", "table"], ["campaign", "--objects", "sponge_s"]]
    for command in commands:
        result = subprocess.run(
            [*prefix, *CLI, *command, "--run", "run"], cwd=shared_dir, env=env, capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 2, (command, result.stderr)
        assert one_line(result.stderr) == "bootstrap: --run run: cannot read run/log.sqlite: Permission denied", command


def test_a_run_that_cannot_be_written_says_whether_it_can_still_be_read(shared_dir):
    """A writer on a run folder it may not write into exits 2; it says the log can still be read only where there is one."""
    prefix = as_another_user()
    _small_run(shared_dir / "run").chmod(0o555)
    (shared_dir / "empty").mkdir(mode=0o555)
    (shared_dir / "empty").chmod(0o555)
    for name, hint in (("run", True), ("empty", False)):
        result = subprocess.run(
            [*prefix, *CLI, *CAMPAIGN, "--run", name], cwd=shared_dir, env=ENV, capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 2, result.stderr
        line = one_line(result.stderr)
        assert line.startswith(f"bootstrap: run {name}: cannot write into it") and ("can still be read" in line) == hint, line


def test_an_unreadable_telemetry_file_is_bad_input_naming_it(shared_dir):
    """A stage's telemetry the user may not read: `load_telemetry` is BadInput `--run X: cannot read X/telemetry/...`."""
    from bootstrap.runlog import RunConfig, RunLog

    prefix = as_another_user()
    with RunLog.open(shared_dir / "run", RunConfig(0, "catalog", "camera", {}, "test")) as log:
        log.record_stage("sponge_s", 1, "explore", {"s": 0.1}, {"x": np.arange(3.0)})
    telemetry = next((shared_dir / "run" / "telemetry").iterdir())
    telemetry.chmod(0)
    code = (
        "from bootstrap.errors import BadInput\nfrom bootstrap.runlog import RunLog\n"
        "log = RunLog.read('run')\ntry:\n    log.load_telemetry('sponge_s', 1, 'explore')\nexcept BadInput as error:\n    print(error)\n"
    )
    result = subprocess.run([*prefix, sys.executable, "-c", code], cwd=shared_dir, env=ENV, capture_output=True, text=True, timeout=120)
    assert result.stdout.strip() == f"--run run: cannot read run/telemetry/{telemetry.name}: Permission denied", result.stderr
