"""Sweeps that run: 2 seeds x 2 sensors x 3 objects on the local pool, killed and resumed, on Ray, with a failing point (slow)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

import bootstrap
from bootstrap import api
from bootstrap.errors import BadInput
from bootstrap.runlog import RunLog
from bootstrap.sweep.manifest import sweep_status

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, str(ROOT / "cli.py")]

SMALL = """
[grid]
seed = "0..1"
sensor = ["camera", "haptic"]

[fixed]
objects = "three"
cycle.max_periods = 3
cycle.execution_periods = 1

[lists]
three = ["sponge_s", "metal_can", "foam"]
"""
"""The issue's small sweep (4 campaigns of 3 objects), its trials shortened to keep the suite within minutes."""


def sweep_cli(args: list[str], cwd: Path, **kwargs) -> subprocess.Popen | subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if kwargs.pop("background", False):
        return subprocess.Popen(CLI + args, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                start_new_session=True)
    return subprocess.run(CLI + args, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


def table_json(sweep_dir: Path) -> dict:
    result = sweep_cli(["sweep", "table", str(sweep_dir), "--format", "json"], sweep_dir)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def fingerprint(run_dir: Path) -> dict[tuple, tuple]:
    """Every logged stage: its payload without wall-clock figures and its telemetry's sha256."""
    def strip(value):
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if not k.endswith("wall_s")}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    log = RunLog.read(run_dir)
    try:
        return {r.key: (json.dumps(strip(r.payload), sort_keys=True), r.telemetry_sha256) for r in log.stages()}
    finally:
        log.close()


def stage_counts(run_dir: Path) -> tuple[int, int]:
    """(rows, distinct keys) of a run's stage table."""
    log = RunLog.read(run_dir)
    try:
        keys = [r.key for r in log.stages()]
    finally:
        log.close()
    return len(keys), len(set(keys))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The small sweep, uninterrupted, on the local engine with 2 workers."""
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "small.toml").write_text(SMALL)
    result = sweep_cli(["sweep", "run", "small.toml", "--out", "out", "--workers", "2", "--json"], folder)
    assert result.returncode == 0, result.stderr
    status = json.loads(result.stdout)
    assert status["counts"] == {"done": 4, "failed": 0, "running": 0, "pending": 0}
    return folder / "out"


def test_every_point_is_done_and_its_objects_are_rows(reference):
    """All 4 points are done; load_sweep has 12 rows with the spec's settings, load_run a run's 3 objects."""
    frame = bootstrap.load_sweep(reference)
    assert len(frame) == 12
    assert sorted(frame["point"].unique()) == sorted(p.name for p in sweep_status(reference).points)
    assert set(frame["sensor"]) == {"camera", "haptic"} and set(frame["seed"]) == {0, 1}
    assert (frame["objects"] == "three").all() and (frame["cycle.max_periods"] == 3).all()
    assert frame["a"].notna().all() and frame["grasp_z_mm"].notna().all()
    run = bootstrap.load_run(reference / "runs" / "sensor-haptic__seed-1")
    assert list(run["object"]) == ["sponge_s", "metal_can", "foam"]
    assert run["grasp.enabled"].all() and (run["seed"] == 1).all()
    periods = bootstrap.load_run(reference / "runs" / "sensor-haptic__seed-1", per_period=True)
    assert {"main", "execution", "adaptation"} <= set(periods["trial"]) and periods["dirt_truth"].between(0, 1).all()


def test_the_table_is_the_t_interval_over_seeds(reference):
    """Each object's row holds n, the mean, sd and 95 % t-interval of its values over the seeds (an oracle by hand)."""
    frame = bootstrap.load_sweep(reference)
    objects, conditions = api.sweep_tables(reference)
    values = frame[(frame["sensor"] == "camera") & (frame["object"] == "foam")]["a"].to_numpy()
    row = objects[(objects["sensor"] == "camera") & (objects["object"] == "foam")].iloc[0]
    half = 12.706204736174698 * values.std(ddof=1) / 2 ** 0.5  # t(0.975, 1 degree of freedom)
    assert row["n"] == 2 and row["a_mean"] == pytest.approx(values.mean())
    assert (row["a_ci_low"], row["a_ci_high"]) == pytest.approx((values.mean() - half, values.mean() + half))
    assert row["a_cv"] == pytest.approx(values.std(ddof=1) / values.mean())
    assert list(conditions["sensor"]) == ["camera", "haptic"] and (conditions["runs"] == 2).all()
    assert conditions["camera_error_median"].notna().tolist() == [True, False]
    with pytest.raises(BadInput, match="'sensr' is not a setting of this sweep"):
        api.sweep_tables(reference, ["sensr"])


def test_seeds_differ_because_the_grasp_differs(reference):
    """Two seeds of one condition hold each object differently and reach different amplitudes."""
    frame = bootstrap.load_sweep(reference)
    camera = frame[frame["sensor"] == "camera"].pivot(index="object", columns="seed", values=["a", "grasp_z_mm"])
    assert (camera["a"][0] != camera["a"][1]).all()
    assert (camera["grasp_z_mm"][0] != camera["grasp_z_mm"][1]).all()


def _run_until(folder: Path, out: Path, objects_done: int) -> subprocess.Popen:
    """Start the small sweep in the background and return once its points have finished ``objects_done`` objects."""
    process = sweep_cli(["sweep", "run", "small.toml", "--out", "out", "--workers", "2", "--json"], folder, background=True)
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.5)
        if (out / "sweep.json").exists() and sum(p.objects_done for p in sweep_status(out).points) >= objects_done:
            break
    return process


def lease_rows(run_dir: Path) -> int:
    with sqlite3.connect(run_dir / "log.sqlite") as connection:
        return connection.execute("SELECT COUNT(*) FROM lease").fetchone()[0]


def test_an_interrupted_then_killed_sweep_resumes_to_the_same_table(reference, tmp_path):
    """Ctrl-C exits 130 with every lease released; then SIGKILL of the sweep and its workers part-way; a rerun
    gives the same table and the same stages as an uninterrupted sweep, none logged twice."""
    (tmp_path / "small.toml").write_text(SMALL)
    out = tmp_path / "out"
    process = _run_until(tmp_path, out, 1)
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(timeout=120) == 130
    assert "bootstrap: interrupted" in process.stderr.read().decode()
    assert all(lease_rows(run_dir) == 0 for run_dir in (out / "runs").iterdir())
    process = _run_until(tmp_path, out, 4)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    for _ in range(40):  # the killed workers vanish once their parent, init, has reaped them
        partial = sweep_status(out)
        if partial.counts["running"] == 0:
            break
        time.sleep(0.25)
    assert partial.counts["done"] < 4 and partial.counts["running"] == 0
    result = sweep_cli(["sweep", "run", "small.toml", "--out", "out", "--workers", "2", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    assert table_json(out) == table_json(reference)
    for point in sweep_status(reference).points:
        rows, keys = stage_counts(out / point.run)
        assert rows == keys
        assert fingerprint(out / point.run) == fingerprint(reference / point.run)


def test_more_seeds_run_only_the_new_points_and_a_changed_spec_is_refused(reference, tmp_path, monkeypatch):
    """Seeds 0..2 on the finished folder submit only the two seed-2 points; another sensor list is refused."""
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    submitted = []
    monkeypatch.setattr("bootstrap.sweep.local.run_local", lambda tasks, *args: submitted.extend(t.name for t in tasks))
    (tmp_path / "more.toml").write_text(SMALL.replace('"0..1"', '"0..2"'))
    status = bootstrap.run_sweep(tmp_path / "more.toml", out, workers=2)
    assert sorted(submitted) == ["sensor-camera__seed-2", "sensor-haptic__seed-2"]
    assert status.counts == {"done": 4, "failed": 0, "running": 0, "pending": 2}
    (tmp_path / "other.toml").write_text(SMALL.replace('["camera", "haptic"]', '["camera"]'))
    with pytest.raises(BadInput, match=r'\[grid\] sensor = \["camera"\]'):
        bootstrap.run_sweep(tmp_path / "other.toml", out, workers=2)


def test_the_ray_engine_gives_the_same_run_folders(reference, tmp_path):
    """The same sweep as Ray tasks on ray.init(num_cpus=2) equals the local pool's, stage for stage."""
    ray = pytest.importorskip("ray")
    (tmp_path / "small.toml").write_text(SMALL)
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=100 * 1024 * 1024, log_to_driver=False)
    try:
        status = bootstrap.run_sweep(tmp_path / "small.toml", tmp_path / "out", engine="ray")
    finally:
        ray.shutdown()
    assert status.counts["done"] == 4
    assert table_json(tmp_path / "out") == table_json(reference)
    for point in status.points:
        assert fingerprint(tmp_path / "out" / point.run) == fingerprint(reference / point.run)


def test_a_failing_point_leaves_the_others_done_and_says_why(tmp_path):
    """A point whose run log is damaged fails with that reason; the other finishes; status and exit code tell."""
    from bootstrap.sweep.grid import points
    from bootstrap.sweep.manifest import open_sweep
    from bootstrap.sweep.spec import load_spec

    (tmp_path / "fail.toml").write_text(
        '[grid]\nseed = [0, 1]\n[fixed]\nobjects = "two"\ncycle.max_periods = 3\ncycle.execution_periods = 1\n'
        'sensor = "haptic"\n[lists]\ntwo = ["sponge_s", "foam"]\n'
    )
    spec = load_spec(tmp_path / "fail.toml")  # a spec's values are checked at load: the failure is planted in a run folder
    open_sweep(tmp_path / "out", spec, points(spec))
    (tmp_path / "out" / "runs" / "seed-1").mkdir(parents=True)
    (tmp_path / "out" / "runs" / "seed-1" / "log.sqlite").write_bytes(b"not a database" * 100)
    result = sweep_cli(["sweep", "run", "fail.toml", "--out", "out", "--workers", "2", "--json"], tmp_path)
    assert result.returncode == 1
    assert "1 point(s) failed" in result.stderr
    status = {p["name"]: p for p in json.loads(result.stdout)["points"]}
    assert status["seed-0"]["status"] == "done" and status["seed-0"]["objects_done"] == 2
    assert status["seed-1"]["status"] == "failed" and "log.sqlite" in status["seed-1"]["reason"], status["seed-1"]
    shown = sweep_cli(["sweep", "status", "out", "--json"], tmp_path)
    assert json.loads(shown.stdout)["counts"] == {"done": 1, "failed": 1, "running": 0, "pending": 0}
