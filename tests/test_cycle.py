"""The learning-cycle engine on a real run log: rows, resume, kill-and-resume equality (slow)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bootstrap.catalog import load_catalog
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.engine import run_objects
from bootstrap.cycle.results import TABLE_COLUMNS, table_rows
from bootstrap.cycle.records import ExecutionRecord, ExperimentRecord, GroundRecord, ModelRecord
from bootstrap.runlog import RunLog
from bootstrap.sim.world import WorldConfig
from conftest import stage_keys

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
CATALOG = load_catalog()
OBJECTS = ["sponge_s", "styrofoam_ball", "foam"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """A 3-object run from start to end, and its table."""
    run = tmp_path_factory.mktemp("runs") / "a"
    rows = run_objects(run, CATALOG, OBJECTS, seed=0)
    return run, rows


def test_rows_are_filled(uninterrupted):
    """Every row has the table's columns; a_hat and d_hat exist once two samples are grounded."""
    _, rows = uninterrupted
    assert [r["object"] for r in rows] == OBJECTS
    for row in rows:
        assert set(row) == set(TABLE_COLUMNS)
        for column in ("h_mm", "s", "a", "d", "d_truth", "periods", "trials"):
            assert row[column] is not None
    assert rows[0]["a_hat"] is None and rows[1]["a_hat"] is None  # fewer than two samples before them
    assert rows[2]["a_hat"] is not None and rows[2]["d_hat"] is not None


def test_execution_uses_the_refit_models_amplitude_and_is_not_grounded(uninterrupted):
    """The execution trial runs at the model stage's re-estimate (the first object: its grounded a), without adaptation."""
    run, rows = uninterrupted
    log = RunLog.read(run)
    try:
        for iteration, row in enumerate(rows, start=1):
            model = ModelRecord.load(log, row["object"], iteration)
            execution = ExecutionRecord.load(log, row["object"], iteration)
            samples = GroundRecord.load(log, row["object"], iteration).samples
            expected = model.amplitude_reestimate
            if expected is None:
                assert execution.amplitude_source == "grounded" and execution.amplitude == row["a"]
            else:
                assert execution.amplitude_source == "f_A" and execution.amplitude == expected
            trial = execution.execution
            assert trial.adapt is False
            assert trial.amplitude == pytest.approx(execution.amplitude, rel=1e-12)
            assert trial.amplitude_start == pytest.approx(execution.amplitude, rel=1e-12)
            assert execution.baseline.amplitude_start == 1.0 and execution.baseline.adapt is True
            assert {s.kind for s in samples} <= {"experiment", "exploration"}
            assert len(samples) == 1 + len(ExperimentRecord.load(log, row["object"], iteration).exploration)
    finally:
        log.close()
    assert rows[0]["a_hat"] is None


def test_repeating_does_no_work_and_logs_nothing_twice(uninterrupted):
    """Running the same objects again returns the same rows and logs no stage twice."""
    run, rows = uninterrupted
    before = stage_keys(run)
    assert len(before) == len(set(before))
    again = run_objects(run, CATALOG, OBJECTS, seed=0)
    assert again == rows
    assert stage_keys(run) == before


def test_the_cycle_command_prints_the_campaigns_row(uninterrupted, tmp_path, run):
    """`cycle sponge_s --json` on a new run prints the campaign's first row; run again, the same row and no new stage."""
    _, rows = uninterrupted
    folder = tmp_path / "cycle"
    command = ["cycle", "sponge_s", "--run", str(folder), "--json"]
    first = run(command, tmp_path)
    assert first.returncode == 0, first.stderr
    assert json.loads(first.stdout) == rows[0]
    keys = stage_keys(folder)
    again = run(command, tmp_path)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout) == rows[0] and stage_keys(folder) == keys


def test_table_reads_the_log(uninterrupted):
    """table_rows from a read-only log equals the rows the run returned."""
    run, rows = uninterrupted
    log = RunLog.read(run)
    try:
        assert table_rows(log) == rows
    finally:
        log.close()


def test_killed_and_resumed_equals_uninterrupted(uninterrupted, tmp_path):
    """SIGKILL in the middle of a campaign, then resume: the same table, no stage logged twice."""
    reference_run, reference_rows = uninterrupted
    run = tmp_path / "b"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, str(ROOT / "cli.py"), "campaign", "--run", str(run), "--objects", ",".join(OBJECTS), "--json"]
    for kill_after_stages in (3, 8, 10):  # killed in the first ground, the second ground, the second execution
        process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 120
        while time.time() < deadline and process.poll() is None:
            if (run / "log.sqlite").exists():
                try:
                    if len(stage_keys(run)) >= kill_after_stages:
                        break
                except sqlite3.OperationalError:
                    pass
            time.sleep(0.05)
        process.send_signal(signal.SIGKILL)
        process.wait()
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["rows"] == json.loads(json.dumps(reference_rows))
    keys = stage_keys(run)
    assert len(keys) == len(set(keys))
    assert keys == stage_keys(reference_run)
    resumed, reference = RunLog.read(run), RunLog.read(reference_run)
    try:
        for iteration, obj in enumerate(OBJECTS, start=1):
            assert resumed.get_stage(obj, iteration, "execution") == reference.get_stage(obj, iteration, "execution")
    finally:
        resumed.close()
        reference.close()


@pytest.mark.parametrize("fmt", ["markdown", "csv", "latex", "json"])
def test_table_formats(uninterrupted, fmt):
    """Every --format renders the run's rows; json is a list of objects with exactly the table's keys."""
    from bootstrap.report.table import format_table

    _, rows = uninterrupted
    text = format_table(rows, TABLE_COLUMNS, fmt)
    assert "styrofoam_ball" in text
    if fmt == "json":
        parsed = json.loads(text)
        assert [list(row) for row in parsed] == [list(TABLE_COLUMNS)] * len(rows)
    if fmt == "markdown":
        assert "nan" not in text


def test_plot_writes_the_figures(uninterrupted, tmp_path):
    """`plot` writes the phases and dirt figures per object and the predictions figure, as PNGs."""
    import cv2

    from bootstrap.report.plots import plot_run

    run, rows = uninterrupted
    written = plot_run(run, tmp_path / "plots")
    names = {path.name for path in written}
    for row in rows:
        assert f"phases_{row['object']}.png" in names and f"dirt_{row['object']}.png" in names
    assert "predictions.png" in names
    for path in written:
        image = cv2.imread(str(path))
        assert image is not None and image.shape[0] > 100 and image.std() > 1.0


def test_second_campaign_on_a_live_run_exits_2(tmp_path):
    """A campaign on a run that a live process holds exits 2 with 'run DIR is in use by pid N'."""
    run = tmp_path / "live"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # The whole default campaign (about 40 s): the holder is still at work when the second one asks.
    command = [sys.executable, str(ROOT / "cli.py"), "campaign", "--run", str(run), "--json"]
    holder = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (run / "log.sqlite").exists():
            time.sleep(0.05)
        time.sleep(0.5)
        second = subprocess.run(command, env=env, capture_output=True, text=True, timeout=60)
        assert holder.poll() is None, "the holder finished before the second campaign asked"
        assert second.returncode == 2
        assert f"run {run} is in use by pid {holder.pid}" in second.stderr
        assert len(second.stderr.strip().splitlines()) == 1
    finally:
        holder.kill()
        holder.wait()


def test_damaged_telemetry_gives_a_clear_error_and_deletes_nothing(uninterrupted, tmp_path):
    """A truncated telemetry file makes `plot` exit 2 naming the file; nothing is deleted."""
    import shutil

    run, _ = uninterrupted
    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    victim = sorted((copy / "telemetry").glob("*experiment*.npz"))[0]
    victim.write_bytes(victim.read_bytes()[:100])
    files_before = sorted(p.name for p in copy.rglob("*"))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "plot", "--run", str(copy), "--out", str(tmp_path / "p")],
        env=env, capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 2, result.stderr
    assert victim.name in result.stderr and "Traceback" not in result.stderr
    assert sorted(p.name for p in copy.rglob("*")) == files_before
    assert not (tmp_path / "p").exists()


def test_haptic_campaign_on_glass_learns_from_the_estimator(tmp_path):
    """--sensor haptic on glass completes; d is the estimator's reading; resuming on wood exits 2."""
    run = tmp_path / "glass"
    config = ExperimentConfig(sensor="haptic", world=WorldConfig(surface="glass"))
    rows = run_objects(run, CATALOG, ["sponge_s", "styrofoam_ball"], seed=0, config=config)
    assert [row["object"] for row in rows] == ["sponge_s", "styrofoam_ball"]
    for row in rows:
        assert row["d"] is not None and 0.0 <= row["d"] <= 1.0 and row["a"] > 0
    log = RunLog.read(run)
    try:
        experiment = ExperimentRecord.load(log, "sponge_s", 1)
    finally:
        log.close()
    readings = [p.dirt_haptic for p in experiment.main.per_period]
    assert experiment.main.dirt_level == readings[-1]
    assert all(p.dirt_camera is None for p in experiment.main.per_period)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    resumed = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "campaign", "--run", str(run), "--objects", "sponge_s",
         "--sensor", "haptic", "--surface", "wood"],
        env=env, capture_output=True, text=True, timeout=120,
    )
    assert resumed.returncode == 2
    assert "parameters.experiment.world.surface glass" in resumed.stderr
    assert "parameters.experiment.world.surface wood" in resumed.stderr
    assert "new --run" in resumed.stderr and len(resumed.stderr.strip().splitlines()) == 1
