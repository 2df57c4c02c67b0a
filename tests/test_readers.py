"""The readers of runs (table, evaluate, plot, load_run) on runs a researcher leaves behind: killed part-way, empty, of the other kind.

Runs are small logs written through `RunLog` (no simulation): stage payloads are empty
where the reader under test does not decode them.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bootstrap.cycle.config import ExperimentConfig
from bootstrap.errors import BadInput

CYCLE_STAGES = ("explore", "experiment", "ground", "model", "execution")


def _run(run: Path, stages: dict[tuple[str, int], tuple[str, ...]], sensor_config: ExperimentConfig | None = None) -> Path:
    """A default-settings run (seed 0) whose log holds ``stages`` per (object, iteration), empty payloads, ground_action first."""
    from bootstrap.catalog import load_catalog
    from bootstrap.cycle.engine import run_config
    from bootstrap.runlog import RunLog

    with RunLog.open(run, run_config(load_catalog(), 0, sensor_config or ExperimentConfig())) as log:
        log.record_stage("sponge_s", 1, "ground_action", {})
        for (object_id, iteration), names in stages.items():
            for stage in names:
                log.record_stage(object_id, iteration, stage, {})
    return run


def _note(run: Path) -> str | None:
    from bootstrap.cycle.results import missing_note
    from bootstrap.runlog import RunLog

    with RunLog.read(run) as log:
        return missing_note(log)


def test_a_killed_runs_readers_name_the_object_they_leave_out(tmp_path):
    """A run killed after foam's explore and experiment: the note names foam and its iteration, and says one finished object is shown."""
    run = _run(tmp_path / "run", {("sponge_s", 1): CYCLE_STAGES, ("foam", 2): ("explore", "experiment")})
    note = _note(run)
    assert note is not None and "\n" not in note
    assert f"run {run}: foam (iteration 2) started but not finished, left out (1 finished object shown)" in note
    assert "running it again resumes" in note


def test_a_finished_run_has_no_note_and_a_run_with_nothing_started_says_so(tmp_path):
    """Every started object finished: no note; only the grounding logged: 'no object started yet'."""
    assert _note(_run(tmp_path / "done", {("sponge_s", 1): CYCLE_STAGES})) is None
    assert _note(_run(tmp_path / "new", {})) == f"run {tmp_path / 'new'}: no object started yet, nothing to show"


@pytest.mark.parametrize("fmt", ["markdown", "csv", "latex", "json"])
def test_table_of_a_run_with_nothing_finished_prints_its_header_and_the_note(tmp_path, run, fmt):
    """`table` on a run killed in its first object: exit 0, the (empty) table on stdout in the format asked, one line on stderr naming the object."""
    folder = _run(tmp_path / "run", {("sponge_s", 1): ("explore",)})
    result = run(["table", "--run", str(folder), "--format", fmt], tmp_path)
    assert result.returncode == 0, result.stderr
    if fmt == "json":
        assert json.loads(result.stdout) == []
    else:
        assert "d_truth" in result.stdout
    assert result.stderr.count("\n") == 1
    assert "sponge_s (iteration 1) started but not finished" in result.stderr


def test_plot_of_a_run_with_nothing_finished_is_refused_and_writes_nothing(tmp_path, run):
    """`plot` with no finished object: exit 2, one line, and --out is not created (no empty figures)."""
    folder = _run(tmp_path / "run", {("sponge_s", 1): ("explore", "experiment")})
    result = run(["plot", "--run", str(folder), "--out", str(tmp_path / "plots")], tmp_path)
    assert result.returncode == 2
    assert result.stderr == f"bootstrap: run {folder}: no object finished yet; nothing to plot\n"
    assert not (tmp_path / "plots").exists()
