"""Untrained objects (issue 11): a new object a user adds runs the whole cycle, with its own haptic calibration."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from bootstrap.catalog import DEFAULT_CATALOG_DIR, load_catalog
from bootstrap.cycle.results import TABLE_COLUMNS
from bootstrap.cycle.evaluation import ROW_KEYS
from bootstrap.cycle.records import ExperimentRecord, ExploreRecord, HapticCalibrationRecord
from bootstrap.haptic.calibration import AbsorbCalibration, absorb_calibration, material_record
from bootstrap.runlog import RunLog
from conftest import run_process

ROOT = Path(__file__).resolve().parent.parent
NEW_OBJECT = """name = "test brick"
shape = "box"
size_mm = [90.0, 55.0, 65.0]
mass_kg = 0.4
youngs_modulus_pa = 5.0e9
poisson_ratio = 0.25
friction = 0.6
cleaning_efficacy = 0.2
"""


def _cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return run_process(args, cwd, timeout=600)


@pytest.fixture(scope="module")
def catalog_dir(tmp_path_factory) -> Path:
    """A catalog of the reference sponge and one object the test writes (a stiff brick, 5e9 Pa)."""
    directory = tmp_path_factory.mktemp("catalog")
    shutil.copy(DEFAULT_CATALOG_DIR / "sponge_s.toml", directory / "sponge_s.toml")
    (directory / "test_brick.toml").write_text(NEW_OBJECT)
    return directory


@pytest.fixture(scope="module")
def campaign(catalog_dir, tmp_path_factory):
    """A short campaign, sponge_s then the new object, camera sensor, seed 0."""
    run = tmp_path_factory.mktemp("runs") / "new"
    result = _cli(["campaign", "--run", str(run), "--catalog", str(catalog_dir), "--objects", "sponge_s,test_brick", "--json"], catalog_dir)
    return run, result


@pytest.mark.slow
def test_a_new_object_runs_the_cycle_to_the_end(campaign):
    """The campaign exits 0 and every row is filled, the new object's too."""
    run, result = campaign
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["rows"]
    assert [row["object"] for row in rows] == ["sponge_s", "test_brick"]
    for row in rows:
        assert set(row) == set(TABLE_COLUMNS)
        for column in ("h_mm", "s", "a", "d", "d_truth", "periods", "trials"):
            assert row[column] is not None, column
    assert rows[1]["s"] < 0.0005 and rows[1]["h_mm"] == pytest.approx(65.0, abs=0.01)


@pytest.mark.slow
def test_the_camera_teaches_touch_in_its_own_logged_stage(campaign):
    """Only the new object gets a haptic_calibration stage, with its provenance; its trials estimate with that model."""
    run, _ = campaign
    log = RunLog.read(run)
    try:
        assert HapticCalibrationRecord.load(log, "sponge_s", 1) is None
        record = HapticCalibrationRecord.load(log, "test_brick", 2)
        experiment = ExperimentRecord.load(log, "test_brick", 2)
        explore = ExploreRecord.load(log, "test_brick", 2)
        stages = [entry.stage for entry in log.stages(object="test_brick")]
    finally:
        log.close()
    assert stages[:3] == ["explore", "haptic_calibration", "experiment"]
    calibration = AbsorbCalibration.from_dict(record.calibration)
    assert list(calibration.models) == ["test_brick"] and record.physics_steps > 0
    provenance = calibration.provenance
    assert provenance["script"] == "cycle stage haptic_calibration" and provenance["run_object"] == "test_brick"
    assert [trial[0] for trial in provenance["fits"]["test_brick"]["camera"]] == [1, 3, 6]
    assert all(p.dirt_haptic is not None for p in experiment.main.per_period)
    assert explore.press is not None and explore.press.stiffness_n_per_m > 3000.0


@pytest.mark.slow
def test_evaluate_reads_the_new_run(campaign, catalog_dir):
    """evaluate --json gives rows with the issue's keys and the summary; the run's own sequential a_pred is its a_hat."""
    run, _ = campaign
    result = _cli(["evaluate", "--run", str(run), "--json"], catalog_dir)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert set(out) == {"rows", "summary"}
    assert [list(row) for row in out["rows"]] == [list(ROW_KEYS)] * 2
    assert "a_loo_median_rel" in out["summary"] and "d_loo_median_abs" in out["summary"]


@pytest.mark.slow
def test_resuming_with_other_features_names_the_setting(campaign, catalog_dir):
    """A resume with --features press of a paper run exits 2 in one line naming the features setting."""
    run, _ = campaign
    result = _cli(["campaign", "--run", str(run), "--catalog", str(catalog_dir), "--objects", "sponge_s", "--features", "press"], catalog_dir)
    assert result.returncode == 2
    assert "parameters.experiment.features" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_haptic_on_glass_with_a_new_tool_names_the_way_out(catalog_dir, tmp_path):
    """--sensor haptic on glass, a tool without a model: exit 2, one line naming calibrate-haptic; no run folder."""
    run = tmp_path / "glass"
    result = _cli(
        ["campaign", "--run", str(run), "--catalog", str(catalog_dir), "--objects", "sponge_s,test_brick",
         "--sensor", "haptic", "--surface", "glass"],
        catalog_dir,
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    line, = result.stderr.strip().splitlines()
    assert "test_brick" in line and f"bootstrap calibrate-haptic test_brick --catalog {catalog_dir}" in line
    assert "--haptic-calibration FILE" in line
    assert not run.exists()


def test_haptic_absorb_with_a_new_tool_needs_the_reference_object(tmp_path):
    """`haptic absorb` of a tool without a model, from a catalog without sponge_s: exit 2 naming --catalog, before any trial."""
    catalog = tmp_path / "c"
    catalog.mkdir()
    (catalog / "wooden_block.toml").write_text((ROOT / "examples" / "objects" / "wooden_block.toml").read_text())
    result = _cli(["haptic", "absorb", "--tool", "wooden_block", "--catalog", str(catalog)], tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    line, = result.stderr.strip().splitlines()
    assert line.startswith("bootstrap: --catalog c lacks the reference object sponge_s"), line


def test_the_new_object_is_not_in_the_shipped_calibration(catalog_dir):
    """The test object is untrained: the shipped haptic calibration does not know it, the catalog loads it."""
    assert "test_brick" in load_catalog(catalog_dir) and not absorb_calibration().covers("test_brick")


@pytest.mark.slow
def test_calibrate_haptic_feeds_wipe_on_glass(catalog_dir, tmp_path):
    """calibrate-haptic --out writes a file that wipe on glass accepts for the new tool; without it wood calibrates first."""
    path = tmp_path / "brick.json"
    calibrated = _cli(["calibrate-haptic", "test_brick", "--catalog", str(catalog_dir), "--out", str(path)], catalog_dir)
    assert calibrated.returncode == 0, calibrated.stderr
    written = json.loads(path.read_text())
    assert "test_brick" in written["models"]
    assert written["provenance"]["materials"] == {"test_brick": material_record(load_catalog(catalog_dir)["test_brick"])}
    edited = tmp_path / "edited"
    shutil.copytree(catalog_dir, edited)
    brick = edited / "test_brick.toml"
    brick.write_text(brick.read_text().replace("friction = ", "friction = 1.9\n# was: friction = ", 1))
    stale = _cli(["wipe", "test_brick", "--catalog", str(edited), "--surface", "glass", "--haptic-calibration", str(path)], edited)
    assert stale.returncode == 2 and stale.stdout == ""
    assert stale.stderr.count("\n") == 1 and "test_brick was calibrated as another object (friction" in stale.stderr
    glass = _cli(
        ["wipe", "test_brick", "--catalog", str(catalog_dir), "--surface", "glass", "--periods", "3",
         "--haptic-calibration", str(path), "--json"],
        catalog_dir,
    )
    assert glass.returncode == 0, glass.stderr
    assert all(level is not None for level in json.loads(glass.stdout)["dirt_haptic_per_period"])
    wood = _cli(["wipe", "test_brick", "--catalog", str(catalog_dir), "--periods", "3", "--json"], catalog_dir)
    assert wood.returncode == 0, wood.stderr
    assert "calibrating one from 3 camera-observed trials" in wood.stderr
    assert f"(`bootstrap calibrate-haptic test_brick --catalog {catalog_dir} --out FILE` keeps one)" in wood.stderr
    assert json.loads(wood.stdout)["dirt_haptic"] is not None


TALL_BALL = """name = "tall ball"
shape = "sphere"
size_mm = [150.0]
mass_kg = 0.3
youngs_modulus_pa = 1.0e9
poisson_ratio = 0.4
friction = 0.5
cleaning_efficacy = 0.3
"""


@pytest.mark.slow
def test_a_tall_stiff_object_wipes_until_its_force_settles(catalog_dir, tmp_path):
    """The tallest safe object starts at 100-300 N: eq. (1) may not stop its trial before the force holds its band."""
    catalog = tmp_path / "catalog"
    shutil.copytree(catalog_dir, catalog)
    (catalog / "tall_ball.toml").write_text(TALL_BALL)
    result = _cli(["wipe", "tall_ball", "--catalog", str(catalog), "--periods", "8", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    periods = json.loads(result.stdout)["per_period"]
    assert periods[0]["force_mean_n"] > 100.0 and periods[0]["force_in_band"] == 0.0
    assert periods[-1]["force_in_band"] >= 0.5
    assert abs(periods[-1]["force_mean_n"] - 25.0) < 2.5
