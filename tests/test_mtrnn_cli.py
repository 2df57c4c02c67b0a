"""The `mtrnn` commands' boundary: the missing extra and bad options exit 2 with one line (no torch needed)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_without_torch_a_mtrnn_command_exits_2(run, monkeypatch, tmp_path):
    """With no PyTorch installed, `mtrnn run` exits 2 with one line naming the install command."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    result = run(["mtrnn", "run", "--run", str(tmp_path / "r")], ROOT)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1
    assert "pip install torch==2.13.0 && pip install -e '.[learned]'" in result.stderr
    assert not (tmp_path / "r").exists()


def test_the_cae_figure_without_torch_names_the_option_and_the_install(run, monkeypatch, tmp_path):
    """`mtrnn plot --cae` runs the CAE, so without PyTorch it exits 2 naming --cae and the install command (nothing written)."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    result = run(["mtrnn", "plot", "--run", str(tmp_path / "r"), "--cae"], ROOT)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "bootstrap: --cae: PyTorch is not installed; install the learned extra: pip install torch==2.13.0 && pip install -e '.[learned]'"]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["table", "plot"])
def test_reading_a_run_needs_no_torch(run, monkeypatch, tmp_path, command):
    """Without PyTorch, `mtrnn table` and `mtrnn plot` still read runs: a folder without a log is named as such."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    result = run(["mtrnn", command, "--run", str(tmp_path / "none")], ROOT)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"bootstrap: --run {tmp_path / 'none'}: no run log there (expected {tmp_path / 'none' / 'log.sqlite'})"]


def test_unknown_preset_and_missing_run_exit_2(run, tmp_path):
    """An unknown --preset and a --run without a log exit 2 naming the option."""
    pytest.importorskip("torch")  # without it the missing extra answers first (tested above)
    result = run(["mtrnn", "run", "--run", str(tmp_path / "r"), "--preset", "huge"], ROOT)
    assert result.returncode == 2 and "--preset huge: must be one of paper, quick" in result.stderr
    assert not (tmp_path / "r").exists()
    result = run(["mtrnn", "table", "--run", str(tmp_path / "none")], ROOT)
    assert result.returncode == 2 and "no run log there" in result.stderr


def test_a_target_the_arm_cannot_wipe_exits_2_before_the_run(run, tmp_path):
    """A valid but unreachable target (a 160 mm dome with a 100 mm rim) exits 2 naming its file; no run folder is made."""
    pytest.importorskip("torch")
    targets = tmp_path / "targets"
    targets.mkdir()
    for name in ("big_cube", "small_bowl"):
        (targets / f"{name}.toml").write_text((ROOT / "objects" / "targets" / f"{name}.toml").read_text())
    (targets / "tall_dome.toml").write_text(
        'name = "tall dome"\nprofile = "dome"\nrole = "untrained"\nbottom_width_mm = 100.0\n'
        "upper_width_mm = 60.0\nheight_mm = 160.0\ndepth_mm = 150.0\nfriction = 0.5\n"
    )
    result = run(["mtrnn", "run", "--run", str(tmp_path / "r"), "--targets", str(targets), "--preset", "quick"], ROOT)
    assert result.returncode == 2, result.stderr
    [line] = result.stderr.strip().splitlines()
    assert "tall_dome.toml: the arm cannot wipe this dome (100/60/160 mm" in line
    assert not (tmp_path / "r").exists()


def test_a_folder_that_is_not_a_run_answers_before_the_progress_display(run, tmp_path):
    """`mtrnn run` on a non-empty folder without a log prints one line (no progress bar) and exits 2; the folder is unchanged."""
    pytest.importorskip("torch")
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "x.txt").write_text("mine")
    result = run(["mtrnn", "run", "--run", str(folder), "--preset", "quick"], ROOT)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [result.stderr.strip()] and "is not empty" in result.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["x.txt"]


def test_evaluate_refuses_bad_options_and_unfinished_runs_with_one_line(run, tmp_path):
    """`mtrnn evaluate`: a jitter, trial count, method, set of targets or format outside what is allowed, other
    targets, an --untrained folder that is missing, names a training target or holds a target out of reach,
    --only a set the run lacks, a run whose models are not trained yet and a learning-cycle run each exit 2 with
    one line; nothing is written."""
    pytest.importorskip("torch")
    from bootstrap.learned.run import PRESETS, run_config
    from bootstrap.runlog import RunConfig, RunLog
    from bootstrap.targets import load_targets

    untrained = tmp_path / "untrained"
    with RunLog.open(untrained, run_config(load_targets(), 0, PRESETS["quick"])):
        pass
    other = tmp_path / "other"
    with RunLog.open(other, RunConfig(0, "other targets", "mtrnn", {"preset": {"name": "quick"}}, "test")):
        pass
    cycle = tmp_path / "cycle"
    with RunLog.open(cycle, RunConfig(0, "catalog", "camera", {}, "test")):
        pass
    damaged = tmp_path / "damaged"
    config = run_config(load_targets(), 0, PRESETS["quick"])
    config.parameters["preset"]["jitter_m"] = None
    with RunLog.open(damaged, config):
        pass
    clash, unreachable, cubes = tmp_path / "clash", tmp_path / "unreachable", tmp_path / "cubes"
    clash.mkdir(), unreachable.mkdir(), cubes.mkdir()
    (clash / "big_cube.toml").write_text((ROOT / "objects" / "targets" / "big_cube.toml").read_text())
    (cubes / "big_cube.toml").write_text((ROOT / "objects" / "targets" / "big_cube.toml").read_text())
    trained_alone = tmp_path / "trained_alone"
    with RunLog.open(trained_alone, run_config(load_targets(cubes), 0, PRESETS["quick"])):
        pass
    dome = (ROOT / "objects" / "targets" / "untrained_4.toml").read_text()
    for key, value in (("bottom_width_mm", 100), ("upper_width_mm", 60), ("height_mm", 160)):
        dome = re.sub(rf"^{key} = .*$", f"{key} = {value}", dome, flags=re.M)
    (unreachable / "high_dome.toml").write_text(dome)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    evaluate = ["mtrnn", "evaluate", "--run", str(untrained)]
    cases = [
        ([*evaluate, "--jitter-mm", "31"], "--jitter-mm 31: must be 0-30 mm"),
        ([*evaluate, "--jitter-mm", "30.00001"], "--jitter-mm 30.00001: must be 0-30 mm"),
        ([*evaluate, "--jitter-mm", "-1"], "--jitter-mm -1: must be 0-30 mm"),
        ([*evaluate, "--jitter-mm", "nan"], "--jitter-mm nan: must be 0-30 mm"),
        ([*evaluate, "--trials", "0"], "--trials 0: must be an integer from 1 to 100 per target"),
        ([*evaluate, "--methods", "teacher,dmp"], "--methods teacher,dmp: each must be one of image_tactile_joint, image_joint"),
        ([*evaluate, "--methods", "teacher,teacher,dmp"], "--methods teacher,teacher,dmp: each must be one of"),
        ([*evaluate, "--methods", "teacher,teacher"], "--methods teacher,teacher: names a method twice"),
        ([*evaluate, "--format", "yaml"], "--format yaml"),
        ([*evaluate, "--only", "novel"], "--only novel: must be one of training, untrained (default: both)"),
        (["mtrnn", "evaluate", "--run", str(trained_alone), "--targets", str(cubes), "--only", "untrained"],
         "--only untrained: the run has no untrained targets"),
        (evaluate, f"--run {untrained}: its models are not trained yet; finish it first"),
        ([*evaluate, "--untrained", str(tmp_path / "none")], f"--untrained {tmp_path / 'none'}: no such directory"),
        ([*evaluate, "--untrained", str(clash)], "big_cube.toml: big_cube is a training target of the run"),
        ([*evaluate, "--untrained", str(unreachable)], "high_dome.toml: the arm cannot wipe this dome (100/60/160 mm, placed +0/+0 mm)"),
        (["mtrnn", "evaluate", "--run", str(other)], f"--targets {ROOT / 'objects' / 'targets'}: not the targets run {other} was made with"),
        (["mtrnn", "evaluate", "--run", str(damaged)], "not a usable run log (a stage payload has the wrong shape: TypeError"),
        (["mtrnn", "evaluate", "--run", str(cycle)], "a learning-cycle run (camera sensor), not a paper-3 run"),
        (["mtrnn", "evaluate", "--run", ""], "--run '': must name a run folder"),
        ([*evaluate, "--run", str(untrained)], f"--run {untrained}: given twice (--run {untrained})"),
    ]
    for command, words in cases:
        result = run(command, ROOT)
        assert result.returncode == 2 and result.stderr.count("\n") == 1 and words in result.stderr, (command, result.stderr)
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before


def test_other_targets_than_the_runs_are_refused_naming_the_runs_own(run, tmp_path):
    """`mtrnn run` (resuming) and `mtrnn evaluate` on a run made with a user's --targets, given other targets
    (the shipped ones by default), exit 2 with one line naming the targets in the run's log; nothing is written."""
    pytest.importorskip("torch")
    from bootstrap.learned.run import PRESETS, run_config
    from bootstrap.runlog import RunLog
    from bootstrap.targets import load_targets

    mine = tmp_path / "mine"
    mine.mkdir()
    for name in ("big_cube", "untrained_2"):
        (mine / f"{name}.toml").write_text((ROOT / "objects" / "targets" / f"{name}.toml").read_text())
    (mine / "crate.toml").write_text((ROOT / "objects" / "targets" / "small_cube.toml").read_text().replace('"small cube"', '"crate"'))
    made = tmp_path / "made"
    with RunLog.open(made, run_config(load_targets(mine), 0, PRESETS["quick"])) as log:
        log.record_stage("crate", 1, "demonstration", {"style": {}}, None)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    expected = f"--targets {ROOT / 'objects' / 'targets'}: not the targets run {made} was made with (targets in its log: crate); give the --targets DIR it ran on"
    for command in (["mtrnn", "run", "--run", str(made), "--preset", "quick"], ["mtrnn", "evaluate", "--run", str(made)]):
        result = run(command, ROOT)
        assert result.returncode == 2, result.stderr
        assert result.stderr.strip().splitlines() == [f"bootstrap: {expected}"], result.stderr
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before
