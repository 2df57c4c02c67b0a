"""The paper-3 run with the quick preset: real physics, frames, CAE and MTRNN; tables, plots, kill and resume (slow)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from bootstrap.learned.results import TABLE_IV_COLUMNS, table_difference_rows, table_iv_rows, table_v_rows  # noqa: E402
from bootstrap.learned.keys import MODELS  # noqa: E402
from bootstrap.learned.run import MtrnnRun, Preset, run_mtrnn, training_ids  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.targets import load_targets  # noqa: E402
from conftest import stage_keys  # noqa: E402

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
TARGETS = load_targets()
TRAINING = [key for key, spec in TARGETS.items() if spec.role == "training"]
UNTRAINED = [key for key, spec in TARGETS.items() if spec.role == "untrained"]
GENERATION_BOUND = 0.35
"""Closed-loop joint RMS error (scaled units, range 1.8) the quick preset's full model stays below."""


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """A quick-preset run from start to end."""
    run = tmp_path_factory.mktemp("mtrnn") / "q"
    run_mtrnn(run, TARGETS, 0, "quick")
    return run


def test_cae_reconstructs_better_than_the_mean_image(quick):
    """The CAE's reconstruction error on the replay frames is below that of the mean frame."""
    log = RunLog.read(quick)
    try:
        cae = log.get_stage(MODELS, 1, "cae")
    finally:
        log.close()
    assert cae["reconstruction_error"] < cae["mean_image_error"]


def _mtrnn_stage(run: Path) -> tuple[dict, np.ndarray]:
    """The MTRNN stage's payload and its loss per iteration and kept model (iterations, 3)."""
    with RunLog.read(run) as log:
        return log.get_stage(MODELS, 1, "mtrnn"), log.load_telemetry(MODELS, 1, "mtrnn")["loss"]


def test_mtrnn_learns_and_its_closed_loop_error_is_bounded(quick):
    """Each MTRNN's loss falls by more than half, and the full model's closed-loop joint error is below the bound."""
    mtrnn, losses = _mtrnn_stage(quick)
    assert np.all(losses[-1] < 0.5 * losses[0])
    assert mtrnn["generation_joint_rmse"]["image_tactile_joint"] < GENERATION_BOUND


def test_the_selected_loss_is_the_kept_checkpoints(quick):
    """`selected_loss` is each input set's loss at the iteration its kept weights come from, not the last one's."""
    mtrnn, losses = _mtrnn_stage(quick)
    for m, name in enumerate(mtrnn["input_sets"]):
        assert mtrnn["selected_loss"][name] == losses[mtrnn["selected_iteration"][name] - 1, m]
        assert mtrnn["final_loss"][name] == losses[-1, m]


def test_the_kept_models_score_again_what_their_selection_recorded(quick):
    """`success_in_loop` on the validation keys gives each kept model the validation share its selection logged."""
    with RunLog.read(quick) as log:
        run = MtrnnRun(log, TARGETS, Preset(**log.config.parameters["preset"]))
        cae, models, scalers = run.models()
        data, refitted = run.training_data()
        again = run.success_in_loop(cae, models, scalers, training_ids(TARGETS), run.preset.validation_trials, "validation")
        payload = log.get_stage(MODELS, 1, "mtrnn")
    assert again.tolist() == [payload["validation_success"][name] for name in payload["input_sets"]]
    assert data.shape[1:] == (108, 34) and np.abs(data).max() <= 0.9 + 1e-9
    assert refitted.to_dict() == scalers.to_dict()


def test_a_generated_trial_touches_the_target(quick):
    """The learned policy, alone in the loop, presses the pad on the target (tactile above the 0.1 N rule)."""
    log = RunLog.read(quick)
    try:
        trials = [r.payload for r in log.stages() if r.stage == "exp2_image_tactile_joint"]
    finally:
        log.close()
    assert trials and max(t["contact_share"] for t in trials) > 0.05
    assert max(t["force_max_n"] for t in trials) > 0.1


def test_demonstrations_wipe_every_side(quick):
    """Every replayed demonstration wipes all three sides (the training data show the task)."""
    log = RunLog.read(quick)
    try:
        demos = [r.payload for r in log.stages(stage="demonstration")]
    finally:
        log.close()
    assert len(demos) == 8
    assert all(all(d["success"].values()) for d in demos)


def test_tables_have_every_trial(quick, run):
    """Table IV has each untrained target x method plus the paper's rows; Table V each method; every format renders."""
    log = RunLog.read(quick)
    try:
        rows_iv = table_iv_rows(log)
        rows_v, columns = table_v_rows(log)
    finally:
        log.close()
    ours = [r for r in rows_iv if r["method"] != "paper"]
    assert len(ours) == 4 * 3 and set(TABLE_IV_COLUMNS) <= set(ours[0])
    assert [r["method"] for r in rows_v][:5] == ["image_tactile_joint", "image_joint", "tactile_joint", "teacher", "replay"]
    assert len(columns) == 2 + 12 + 1
    for fmt in ("markdown", "csv", "latex", "json"):
        result = run(["mtrnn", "table", "--run", str(quick), "--format", fmt], ROOT)
        assert result.returncode == 0, result.stderr
    parsed = json.loads(run(["mtrnn", "table", "--run", str(quick), "--format", "json"], ROOT).stdout)
    assert set(parsed) == {"table_iv", "table_v", "differences"}


def test_plot_writes_the_figures(quick, run, tmp_path):
    """`mtrnn plot --video --cae` writes the PCA, trajectory, tactile, loss and CAE figures and the video."""
    result = run(["mtrnn", "plot", "--run", str(quick), "--out", str(tmp_path), "--video", "--cae"], ROOT)
    assert result.returncode == 0, result.stderr
    names = {Path(line).name for line in result.stdout.split()}
    assert {"loss.png", "cs_pca.png", "cae.png", "joints_untrained_1.png", "tactile_untrained_4.png", "trial_untrained_1.mp4"} <= names
    assert all((tmp_path / name).stat().st_size > 1000 for name in names if not name.endswith(".csv"))
    rows = (tmp_path / "cae.csv").read_text().splitlines()
    assert rows[0] == "target,sequence,reconstruction_error" and [r.split(",")[0] for r in rows[1:]] == [*TRAINING, *UNTRAINED]


def test_the_cae_figure_shows_every_target_with_its_own_error(quick):
    """`cae_reconstructions`: one demonstration per training target and experiment 1's first trial per untrained
    target, their frames as logged and reconstructions that err as `reconstruction_error` says (on the training
    targets below the mean training image's error)."""
    from bootstrap.learned.cae import reconstruction_error
    from bootstrap.learned.keys import CAE_FIGURE_STEPS
    from bootstrap.learned.run import cae_reconstructions, load_cae

    with RunLog.read(quick) as log:
        items = cae_reconstructions(log)
        model, payload = load_cae(log), log.get_stage(MODELS, 1, "cae")
        demo = log.load_telemetry("big_cube", 1, "demonstration")["demo_images"]
    assert [i["target"] for i in items] == [*TRAINING, *UNTRAINED]
    cube = items[[i["target"] for i in items].index("big_cube")]
    assert np.array_equal(cube["frames"], demo[list(CAE_FIGURE_STEPS)])
    assert cube["error"] == pytest.approx(reconstruction_error(model, demo))
    shown = ((cube["reconstructions"] / 255.0 - cube["frames"] / 255.0) ** 2).mean()
    assert shown == pytest.approx(reconstruction_error(model, cube["frames"]), abs=1e-4)  # uint8 rounding only
    assert all(i["error"] < payload["mean_image_error"] for i in items if i["target"] in TRAINING)


def test_evaluate_meets_fresh_placements_of_every_target_and_leaves_the_run_alone(quick, run):
    """`mtrnn evaluate`: the teacher wipes every side of every target at placements up to +-12 mm; the placements
    are one seeded stream scaled by the jitter (6 mm gives half of 12 mm's), the same with the untrained targets
    alone (``only``); the run folder is not modified."""
    from bootstrap.learned.run import evaluate_run

    before = {p: p.stat().st_mtime_ns for p in quick.rglob("*")}
    result = run(["mtrnn", "evaluate", "--run", str(quick), "--methods", "teacher", "--trials", "1", "--jitter-mm", "12",
                  "--format", "json"], ROOT)
    assert result.returncode == 0, result.stderr
    output = json.loads(result.stdout)
    [wide] = output["runs"]
    assert [row["method"] for row in output["rows"]] == ["teacher"]
    assert output["rows"][0]["training"] == 100.0 and output["rows"][0]["untrained"] == 100.0
    offsets = np.array([xy for placements in wide["placements"].values() for xy in placements])
    assert offsets.shape == (8, 2) and np.abs(offsets).max() <= 0.012 and np.abs(offsets).max() > 0.005
    with RunLog.read(quick) as log:
        narrow = evaluate_run(log, TARGETS, 0.006, 1, ("teacher",))
        untrained = evaluate_run(log, TARGETS, 0.006, 1, ("teacher",), only="untrained")
    assert wide["redrawn"] == narrow["redrawn"] == 0
    assert np.allclose(np.array([xy for p in narrow["placements"].values() for xy in p]), offsets / 2)
    assert untrained["targets"] == {"training": [], "untrained": UNTRAINED} and untrained["trials"]["training"] == 0
    assert set(untrained["success"]["teacher"]) == set(untrained["placements"]) == set(UNTRAINED)
    assert all(untrained["placements"][t] == narrow["placements"][t] for t in UNTRAINED)
    assert {p: p.stat().st_mtime_ns for p in quick.rglob("*")} == before


def test_evaluate_meets_targets_of_the_users_own_in_place_of_the_runs_untrained_ones(quick, run, tmp_path):
    """`mtrnn evaluate --untrained DIR`: the new targets (any role in their files) replace the run's untrained
    ones; the teacher wipes every side of them, the learned policy runs on them, and the run is not modified."""
    import re

    novel = tmp_path / "novel"
    novel.mkdir()
    for name, source, sizes in (
        ("low_ridge", "untrained_2", {"bottom_width_mm": 230, "height_mm": 110}),
        ("squat_dome", "big_bowl", {"bottom_width_mm": 250, "upper_width_mm": 130, "height_mm": 96}),
    ):
        text = (ROOT / "objects" / "targets" / f"{source}.toml").read_text()
        for key, value in sizes.items():
            text = re.sub(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
        (novel / f"{name}.toml").write_text(text)
    before = {p: p.stat().st_mtime_ns for p in quick.rglob("*")}
    result = run(["mtrnn", "evaluate", "--run", str(quick), "--untrained", str(novel), "--methods", "teacher,image_tactile_joint",
                  "--trials", "1", "--format", "json"], ROOT)
    assert result.returncode == 0, result.stderr
    output = json.loads(result.stdout)
    [one] = output["runs"]
    assert one["targets"]["untrained"] == ["low_ridge", "squat_dome"] and one["untrained_from"] == str(novel)
    assert set(one["success"]["image_tactile_joint"]) == {*TRAINING, "low_ridge", "squat_dome"}
    teacher = {row["method"]: row for row in output["rows"]}["teacher"]
    assert teacher["low_ridge"] == teacher["squat_dome"] == 100.0
    assert {p: p.stat().st_mtime_ns for p in quick.rglob("*")} == before
    text = run(["mtrnn", "evaluate", "--run", str(quick), "--untrained", str(novel), "--methods", "teacher", "--trials", "1"], ROOT).stdout
    assert f"untrained targets from {novel}, in place of the run's" in text.splitlines()[0]


def test_evaluate_answers_a_damaged_run_before_any_trial_and_writes_nothing(quick, run, tmp_path):
    """`mtrnn evaluate` on a copy of the run without its weights folder, and on one with a damaged demonstration
    (read by the replay), exits 2 with one line and no progress display; the weights folder is not made again."""
    import shutil

    no_weights = tmp_path / "no_weights"
    shutil.copytree(quick, no_weights)
    shutil.rmtree(no_weights / "weights")
    result = run(["mtrnn", "evaluate", "--run", str(no_weights), "--methods", "teacher"], ROOT)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "cannot read the weights" in result.stderr
    assert not (no_weights / "weights").exists()
    damaged = tmp_path / "damaged"
    shutil.copytree(quick, damaged)
    [telemetry] = [p for p in (damaged / "telemetry").iterdir() if p.name.startswith("big_cube_1_demonstration")]
    telemetry.write_bytes(telemetry.read_bytes()[:100])
    result = run(["mtrnn", "evaluate", "--run", str(damaged), "--methods", "replay"], ROOT)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr


def test_killed_in_training_and_in_an_experiment_then_resumed_equals_uninterrupted(quick, tmp_path):
    """SIGKILL while the MTRNNs train and during experiment 2, then resume: the same tables and stage keys."""
    reference = quick
    run = tmp_path / "k"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, str(ROOT / "cli.py"), "mtrnn", "run", "--run", str(run), "--preset", "quick", "--json"]
    demos = 8
    for kill_after in (demos + 1, demos + 2 + 12 + 3):  # CAE logged: MTRNN in training; a few trials into experiment 2
        process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 240
        while time.time() < deadline and process.poll() is None:
            try:
                if (run / "log.sqlite").exists() and len(stage_keys(run)) >= kill_after:
                    time.sleep(0.3 if kill_after == demos + 1 else 0.0)
                    break
            except sqlite3.OperationalError:
                pass
            time.sleep(0.05)
        assert process.poll() is None, "the run ended before it could be killed"
        process.send_signal(signal.SIGKILL)
        process.wait()
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    resumed = json.loads(result.stdout)
    assert stage_keys(run) == stage_keys(reference)
    log = RunLog.read(reference)
    try:
        assert resumed["table_iv"] == json.loads(json.dumps(table_iv_rows(log)))
        assert resumed["table_v"] == json.loads(json.dumps(table_v_rows(log)[0]))
        assert resumed["differences"] == json.loads(json.dumps(table_difference_rows(log)))
        for obj, k, stage in stage_keys(reference):
            if stage in ("cae", "mtrnn"):
                a = RunLog.read(run)
                try:
                    assert a.get_stage(obj, k, stage)["sha256"] == log.get_stage(obj, k, stage)["sha256"]
                finally:
                    a.close()
    finally:
        log.close()

