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


def test_the_prediction_panel_says_why_it_is_empty_and_keeps_a_lone_point_off_its_frame():
    """No a_hat (a run of one or two objects): a text says why; one point: strictly inside equal limits, the diagonal y = x across them."""
    import matplotlib.pyplot as plt

    from bootstrap.report.plots import _prediction_panel

    fig, (empty, single) = plt.subplots(1, 2)
    _prediction_panel(empty, [(None, 0.97, "sponge_s"), (None, 0.86, "foam")], "a_hat", "a", "amplitude")
    assert any("no a_hat yet" in text.get_text() for text in empty.texts) and not empty.collections
    _prediction_panel(single, [(0.897, 0.858, "foam")], "a_hat", "a", "amplitude")
    (x_lo, x_hi), (y_lo, y_hi) = single.get_xlim(), single.get_ylim()
    assert (x_lo, x_hi) == (y_lo, y_hi)
    assert x_lo < 0.858 < 0.897 < x_hi
    diagonal = single.lines[0]
    assert list(diagonal.get_xdata()) == list(diagonal.get_ydata()) == [x_lo, x_hi]
    plt.close(fig)


def test_a_phase_has_one_colour_in_the_force_and_the_dirt_panel():
    """As `plot` draws them (learning, which has no dirt readings, first): a phase's force curve and its sensors' dirt curves share one colour; the phases differ."""
    import matplotlib.pyplot as plt
    import numpy as np

    from bootstrap.cycle.records import PeriodSummary
    from bootstrap.report.plots import _phase

    periods = tuple(PeriodSummary(1.0, 25.0, 1.0, 0.5 - 0.1 * i, dirt_camera=None, dirt_haptic=0.4 - 0.1 * i) for i in range(3))
    arrays = {}
    for prefix in ("learning", "main", "execution"):
        arrays.update({f"{prefix}_t_s": np.arange(30) * 0.1, f"{prefix}_force_n": np.ones((30, 3)), f"{prefix}_period": np.repeat(np.arange(3), 10)})
    fig, (ax_force, ax_dirt) = plt.subplots(1, 2)
    t0 = _phase(ax_force, ax_dirt, arrays, "learning", "learning", 0.0, None)
    t0 = _phase(ax_force, ax_dirt, arrays, "main", "adaptation", t0, periods)
    _phase(ax_force, ax_dirt, arrays, "execution", "execution", t0, periods)
    colours = {}
    for ax in (ax_force, ax_dirt):
        for line in ax.lines:
            phase, _, what = line.get_label().partition(" ")
            if what != "(truth)":
                colours.setdefault(phase, set()).add(line.get_color())
    assert set(colours) == {"learning", "adaptation", "execution"}
    assert all(len(c) == 1 for c in colours.values()) and len(set.union(*colours.values())) == 3
    plt.close(fig)


def test_load_run_of_a_paper3_run_says_which_kind_it_is(tmp_path):
    """load_run on a learned-policy (mtrnn) run: BadInput naming the kind and the commands that read it, not a version complaint."""
    import bootstrap
    from bootstrap import api
    from bootstrap.learned.keys import RUN_KIND
    from bootstrap.runlog import RunConfig, RunLog

    run = tmp_path / "m"
    with RunLog.open(run, RunConfig(seed=0, catalog_hash="0" * 64, sensor=RUN_KIND, parameters={}, package_version=bootstrap.__version__)):
        pass
    with pytest.raises(BadInput, match=f"--run {run}: a paper-3 \\(mtrnn\\) run, not a learning-cycle run; read it with `bootstrap mtrnn table`"):
        api.load_run(run)


def test_sweep_figures_draw_no_legend_entry_for_a_metric_no_run_has_and_count_objects_in_whole_numbers():
    """A sweep of two objects has no a_hat: amplitude.png shows a alone; the learning curve's index axis has integer ticks only."""
    import math

    import matplotlib.pyplot as plt
    import pandas as pd

    from bootstrap.report.sweep_plots import _bars, _draw_learning_curve

    nan = math.nan
    stats = pd.DataFrame({
        "sensor": ["camera", "camera"], "object": ["sponge_s", "foam"],
        "a_mean": [0.98, 0.88], "a_ci_low": [0.97, 0.87], "a_ci_high": [0.99, 0.89],
        "a_hat_mean": [nan, nan], "a_hat_ci_low": [nan, nan], "a_hat_ci_high": [nan, nan],
    })
    fig, (bars, curve) = plt.subplots(1, 2)
    _bars(bars, stats, ["sensor"], ("a", "a_hat"), ["sponge_s", "foam"])
    assert [t.get_text() for t in bars.get_legend().get_texts()] == ["a (sensor=camera)"]
    steps = pd.DataFrame({
        "sensor": ["camera", "camera"], "iteration": [1, 2], "n": [1, 1],
        "execution_mean": [76.0, nan], "execution_ci_low": [nan, nan], "execution_ci_high": [nan, nan],
        "adaptation_mean": [76.0, 121.0], "adaptation_ci_low": [nan, nan], "adaptation_ci_high": [nan, nan],
    })
    _draw_learning_curve(curve, steps, ["sensor"])
    fig.canvas.draw()
    ticks = [t for t in curve.get_xticks() if curve.get_xlim()[0] <= t <= curve.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    plt.close(fig)


@pytest.mark.parametrize("fmt", ["csv", "latex"])
def test_csv_and_latex_output_ends_with_one_newline(tmp_path, run, fmt):
    """`table --format csv` read by the csv module has no empty last record; LaTeX ends at its \\end{tabular} line."""
    import csv
    import io

    from bootstrap.cycle.results import TABLE_COLUMNS
    from bootstrap.report.table import format_table

    row = {"object": "sponge_s", "h_mm": 79.0, "s": 0.034, "a": 0.98, "d": 0.05, "d_truth": 0.052, "periods": 5, "trials": 3}
    assert not format_table([row], TABLE_COLUMNS, fmt).endswith("\n")
    folder = _run(tmp_path / "run", {})
    out = run(["table", "--run", str(folder), "--format", fmt], tmp_path).stdout
    assert out.endswith("\n") and not out.endswith("\n\n")
    if fmt == "csv":
        assert list(csv.reader(io.StringIO(out))) == [list(TABLE_COLUMNS)]
