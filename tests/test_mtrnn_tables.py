"""Tables IV and V pooled over several runs of one study: rates over every run's trials, the runs' spread (no torch needed)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from bootstrap.learned.results import table_iv_rows, table_v_rows
from bootstrap.runlog import RunConfig, RunLog

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = {"preset": {"name": "paper"}}


def _run(folder: Path, seed: int, wiped: dict[str, list[tuple[bool, bool, bool]]], settings=SETTINGS) -> Path:
    """A run log holding experiment-2 and -1 trials of the full model with the given (left, upper, right) successes."""
    with RunLog.open(folder, RunConfig(seed, "targets", "mtrnn", settings, "test")) as log:
        for target, trials in wiped.items():
            experiment = "exp1" if target.startswith("untrained") else "exp2"
            for k, (left, upper, right) in enumerate(trials, start=1):
                success = {"left": left, "upper": upper, "right": right}
                log.record_stage(target, k, f"{experiment}_image_tactile_joint", {"success": success})
    return folder


def test_pooled_rates_are_over_every_runs_trials_and_the_sd_over_the_runs_means(tmp_path):
    """Two runs pool their trials per side; `mean sd` is the sd (ddof 1) of each run's mean over the sides."""
    first = _run(tmp_path / "a", 0, {"cube": [(True, True, False), (True, True, True)], "untrained_1": [(True, False, True)]})
    second = _run(tmp_path / "b", 1, {"cube": [(True, False, False), (True, True, False)], "untrained_1": [(True, True, True)]})
    logs = [RunLog.read(first), RunLog.read(second)]
    try:
        rows, columns = table_v_rows(logs)
        iv = table_iv_rows(logs)
    finally:
        for log in logs:
            log.close()
    assert columns[-2:] == ("runs", "mean sd")
    (row,) = rows
    assert row["trials"] == 4 and row["runs"] == 2
    assert (row["cube L"], row["cube U"], row["cube R"]) == (100.0, 75.0, 25.0)
    means = [100 * (2 + 2 + 1) / 6, 100 * (2 + 1 + 0) / 6]
    assert np.isclose(row["mean"], np.mean(means)) and np.isclose(row["mean sd"], np.std(means, ddof=1))
    assert [(r["trials"], r["left"], r["upper"], r["right"]) for r in iv if r["method"] != "paper"] == [(2, 100.0, 50.0, 100.0)]


def _trials(folder: Path, seed: int, experiment: str, wiped: dict[str, list[float]]) -> Path:
    """A run log whose methods each wiped, on one target of ``experiment``, the given share of its three sides per trial."""
    with RunLog.open(folder, RunConfig(seed, "targets", "mtrnn", SETTINGS, "test")) as log:
        for method, shares in wiped.items():
            for k, share in enumerate(shares, start=1):
                n = round(3 * share)
                success = dict(zip(("left", "upper", "right"), [True] * n + [False] * (3 - n)))
                log.record_stage("target", k, f"{experiment}_{method}", {"success": success})
    return folder


def test_paired_differences_are_per_run_then_a_t_interval_over_the_runs(run, tmp_path):
    """Each run's difference is the full model's mean over the sides minus the other method's on its own trials;
    over the runs: their mean, sd (ddof 1) and 95 % Student's t interval; one run has no spread."""
    from scipy import stats

    from bootstrap.learned.results import table_difference_rows

    shares = {0: ([1, 2 / 3], [1 / 3, 1 / 3]), 1: ([1, 1], [1, 2 / 3]), 2: ([0, 1 / 3], [1 / 3, 0])}
    folders = [
        _trials(tmp_path / f"r{seed}", seed, "exp1", {"image_tactile_joint": full, "replay": replay})
        for seed, (full, replay) in shares.items()
    ]
    per_run = [100 * (np.mean(full) - np.mean(replay)) for full, replay in shares.values()]
    logs = [RunLog.read(folder) for folder in folders]
    try:
        (row,) = table_difference_rows(logs)
        (single,) = table_difference_rows(logs[0])
    finally:
        for log in logs:
            log.close()
    half = stats.t.ppf(0.975, 2) * np.std(per_run, ddof=1) / np.sqrt(3)
    assert (row["targets"], row["minus"], row["runs"]) == ("untrained (experiment 1)", "replay", 3)
    assert np.isclose(row["difference"], np.mean(per_run)) and np.isclose(row["sd"], np.std(per_run, ddof=1))
    assert np.isclose(row["ci low"], np.mean(per_run) - half) and np.isclose(row["ci high"], np.mean(per_run) + half)
    assert np.isclose(single["difference"], per_run[0]) and single["runs"] == 1
    assert single["sd"] is None and single["ci low"] is None and single["ci high"] is None
    result = run(["mtrnn", "table", *[a for f in folders for a in ("--run", str(f))], "--table", "diff", "--format", "json"], ROOT)
    assert result.returncode == 0, result.stderr
    assert [(r["minus"], r["runs"]) for r in json.loads(result.stdout)] == [("replay", 3)]


def test_mtrnn_table_pools_runs_and_refuses_a_repeated_seed_or_other_settings(run, tmp_path):
    """`mtrnn table --run A --run B` prints the pooled tables; the same seed twice or other settings exit 2 with one line."""
    a = _run(tmp_path / "a", 0, {"cube": [(True, True, True)]})
    b = _run(tmp_path / "b", 1, {"cube": [(True, False, True)]})
    again = _run(tmp_path / "again", 0, {"cube": [(True, True, True)]})
    other = _run(tmp_path / "other", 2, {"cube": [(True, True, True)]}, {"preset": {"name": "quick"}})
    result = run(["mtrnn", "table", "--run", str(a), "--run", str(b), "--format", "json"], ROOT)
    assert result.returncode == 0, result.stderr
    (row,) = json.loads(result.stdout)["table_v"]
    assert row["cube U"] == 50.0 and row["runs"] == 2
    for folder, words in (
        (again, "seed 0 again"), (other, "settings differ"),
        (a, f"--run {a}: given twice (--run {a})"), (b / ".." / "a", f"--run {b / '..' / 'a'}: given twice (--run {a})"),
    ):
        result = run(["mtrnn", "table", "--run", str(a), "--run", str(folder)], ROOT)
        assert result.returncode == 2 and result.stderr.count("\n") == 1 and words in result.stderr, result.stderr


def test_one_table_prints_bare_and_both_carry_comment_titles(run, tmp_path):
    """`--table v --format csv` is one CSV (header first); `--format latex` marks each table's title as a % comment;
    in markdown an empty table says why, in csv it stays a header."""
    a = _run(tmp_path / "a", 0, {"cube": [(True, True, True)], "untrained_1": [(True, False, True)]})
    result = run(["mtrnn", "table", "--run", str(a), "--table", "v", "--format", "csv"], ROOT)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("method,trials,cube L") and len(lines) == 2
    result = run(["mtrnn", "table", "--run", str(a), "--format", "latex"], ROOT)
    assert [line[:10] for line in result.stdout.splitlines() if line.startswith("%")] == ["% Table IV", "% Table V ", "% Paired d"]
    only_exp2 = _run(tmp_path / "b", 1, {"cube": [(True, True, True)]})
    result = run(["mtrnn", "table", "--run", str(only_exp2)], ROOT)
    assert "per side)\n\n(no trials of experiment 1 (no untrained target, or not run yet))\n\nTable V" in result.stdout
    result = run(["mtrnn", "table", "--run", str(only_exp2), "--table", "iv", "--format", "csv"], ROOT)
    assert result.stdout.strip() == "object,method,trials,left,upper,right"
    result = run(["mtrnn", "table", "--run", str(a), "--table", "vi"], ROOT)
    assert result.returncode == 2 and result.stderr.strip() == "bootstrap: --table vi: must be one of iv, v, diff, all"


def test_readers_refuse_a_run_of_the_other_kind_and_a_damaged_payload(run, tmp_path):
    """A learning-cycle run in `mtrnn table`/`plot`, a paper-3 run in `table`/`evaluate`/`plot`, a payload without
    `success`, and an empty --run each exit 2 with one line; nothing is written."""
    paper3 = _run(tmp_path / "m", 0, {"cube": [(True, True, True)]})
    with RunLog.open(tmp_path / "c", RunConfig(0, "catalog", "camera", {}, "test")):
        pass
    with RunLog.open(tmp_path / "bad", RunConfig(0, "targets", "mtrnn", SETTINGS, "test")) as log:
        log.record_stage("cube", 1, "exp2_image_tactile_joint", {"coverage": {}})
    cases = [
        (["mtrnn", "table", "--run", str(tmp_path / "c")], "a learning-cycle run (camera sensor), not a paper-3 run"),
        (["mtrnn", "plot", "--run", str(tmp_path / "c")], "a learning-cycle run (camera sensor), not a paper-3 run"),
        (["table", "--run", str(paper3)], "a paper-3 (mtrnn) run, not a learning-cycle run"),
        (["evaluate", "--run", str(paper3)], "a paper-3 (mtrnn) run, not a learning-cycle run"),
        (["plot", "--run", str(paper3)], "a paper-3 (mtrnn) run, not a learning-cycle run"),
        (["mtrnn", "table", "--run", str(tmp_path / "bad")], "not a usable run log (a stage payload has the wrong shape: KeyError: 'success')"),
        (["mtrnn", "table", "--run", ""], "--run '': must name a run folder"),
        (["mtrnn", "table", "--run", str(paper3 / "log.sqlite")], f"--run {paper3 / 'log.sqlite'}: not a folder"),
        (["table", "--run", str(paper3 / "log.sqlite")], f"--run {paper3 / 'log.sqlite'}: not a folder"),
        (["mtrnn", "plot", "--run", ""], "--run '': must name a run folder"),
    ]
    for command, words in cases:
        result = run(command, ROOT)
        assert result.returncode == 2 and result.stderr.count("\n") == 1 and words in result.stderr, (command, result.stderr)
    assert not (paper3 / "plots").exists() and not (tmp_path / "c" / "plots").exists()


def _files(folder: Path) -> dict[str, bytes]:
    return {str(path.relative_to(folder)): path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file()}


def test_writers_refuse_a_run_of_the_other_kind_in_one_short_line(run, tmp_path):
    """`campaign`/`cycle` on a paper-3 run and `mtrnn run` on a learning-cycle run exit 2 with one short line saying
    what the run is and which command resumes it (not every setting that differs); nothing in the run changes."""
    paper3 = _run(tmp_path / "m", 0, {"cube": [(True, True, True)]})
    cycle = tmp_path / "c"
    RunLog.open(cycle, RunConfig(0, "catalog", "camera", {}, "test")).close()
    cases = [
        (["campaign", "--objects", "sponge_s", "--run", str(paper3)],
         f"--run {paper3}: a paper-3 (mtrnn) run, not a learning-cycle run; resume it with `bootstrap mtrnn run`, or give another --run DIR"),
        (["cycle", "sponge_s", "--run", str(paper3)],
         f"--run {paper3}: a paper-3 (mtrnn) run, not a learning-cycle run; resume it with `bootstrap mtrnn run`, or give another --run DIR"),
    ]
    if importlib.util.find_spec("torch") is not None:  # without it `mtrnn run` asks for the extra first
        cases.append((["mtrnn", "run", "--preset", "quick", "--run", str(cycle)],
                      f"--run {cycle}: a learning-cycle run (camera sensor), not a paper-3 run; resume it with `bootstrap campaign`, or give another --run DIR"))
    before = _files(tmp_path)
    for command, line in cases:
        result = run(command, ROOT)
        assert result.returncode == 2 and result.stderr == f"bootstrap: {line}\n", (command, result.stderr)
    assert _files(tmp_path) == before


def test_the_figures_take_the_runs_own_untrained_targets(tmp_path):
    """Figs. 10/11 and the video use the first and last untrained targets the run logged, whatever their names."""
    from bootstrap.report.mtrnn_plots import _figure_objects

    folder = _run(tmp_path / "a", 0, {"untrained_zeta": [(True, True, True)], "untrained_alpha": [(True, True, True)] * 2,
                                      "untrained_mid": [(True, True, True)], "cube": [(True, True, True)]})
    with RunLog.read(folder) as log:
        assert _figure_objects(log) == ["untrained_zeta", "untrained_mid"]
    one = _run(tmp_path / "b", 0, {"untrained_only": [(True, True, True)]})
    with RunLog.read(one) as log:
        assert _figure_objects(log) == ["untrained_only"]


def test_the_video_of_a_run_without_untrained_targets_says_so(tmp_path):
    """`--video` shows experiment 1's first learned trial: a run whose experiment 2 ran without any experiment 1
    trial has no untrained target, which the refusal names; a run without either is not finished yet."""
    from bootstrap.errors import BadInput
    from bootstrap.report.mtrnn_plots import _figure_objects, _video_frames

    trained_only = _run(tmp_path / "a", 0, {"cube": [(True, True, True)]})
    with RunLog.read(trained_only) as log, pytest.raises(BadInput, match="has no untrained target; the video is experiment 1"):
        _video_frames(log, _figure_objects(log))
    with RunLog.open(tmp_path / "b", RunConfig(0, "targets", "mtrnn", SETTINGS, "test")):
        pass
    with RunLog.read(tmp_path / "b") as log, pytest.raises(BadInput, match="no frames of experiment 1's first learned trial yet"):
        _video_frames(log, _figure_objects(log))


def _evaluation(seed: int, full: dict[str, tuple[float, float, float | None]]) -> dict:
    """An `evaluate_run` result of the full model and the teacher (100 % everywhere) with the given per-side rates."""
    sides = lambda rates: dict(zip(("left", "upper", "right"), rates))  # noqa: E731
    return {
        "run": f"runs/m{seed}", "seed": seed, "jitter_m": 0.015, "run_jitter_m": 0.005, "redrawn": seed,
        "trials": {"training": 6, "untrained": 3},
        "targets": {"training": ["cube"], "untrained": ["untrained_2"]},
        "success": {
            "image_tactile_joint": {t: sides(r) for t, r in full.items()},
            "teacher": {t: sides((100.0, 100.0, 100.0 if t == "cube" else None)) for t in full},
        },
    }


def test_evaluation_rows_pool_runs_as_the_mean_of_their_rates_and_give_the_runs_sd():
    """`mtrnn evaluate`'s rows: a group's rate is over its targets' sides (a side the target lacks left out);
    several runs give the mean of the runs' rates and the sd (ddof 1) of the runs' group means."""
    from bootstrap.learned.results import evaluation_rows
    from bootstrap.report.mtrnn_report import evaluation_text

    first = _evaluation(0, {"cube": (100.0, 50.0, 0.0), "untrained_2": (100.0, 0.0, None)})
    second = _evaluation(1, {"cube": (100.0, 100.0, 100.0), "untrained_2": (0.0, 0.0, None)})
    rows, columns = evaluation_rows(first)
    assert columns == ("method", "training", "untrained", "cube", "untrained_2")
    assert rows[0] == {"method": "image_tactile_joint", "training": 50.0, "untrained": 50.0, "cube": 50.0, "untrained_2": 50.0}
    rows, columns = evaluation_rows([first, second])
    assert columns[-3:] == ("runs", "training sd", "untrained sd")
    full, teacher = rows
    assert (full["training"], full["untrained"], full["runs"]) == (75.0, 25.0, 2)
    assert np.isclose(full["training sd"], np.std([50.0, 100.0], ddof=1)) and np.isclose(full["untrained sd"], np.std([50.0, 0.0], ddof=1))
    assert teacher["training"] == teacher["untrained"] == 100.0 and teacher["training sd"] == 0.0
    text = evaluation_text([first, second], "csv")
    assert text.startswith("# Runs runs/m0 (seed 0), runs/m1 (seed 1): fresh placements within +-15 mm") and "redrawn" in text.splitlines()[0]
    assert "\n# Paired differences (the image_tactile_joint model minus each method" in text
    assert json.loads(evaluation_text([first], "json"))["runs"] == [first]


def test_evaluation_differences_pair_the_methods_within_each_run():
    """`mtrnn evaluate`'s paired differences: per group of targets, each run's full-model rate minus the other method's."""
    from bootstrap.learned.results import evaluation_difference_rows
    from bootstrap.report.mtrnn_report import evaluation_text

    first = _evaluation(0, {"cube": (100.0, 50.0, 0.0), "untrained_2": (100.0, 0.0, None)})
    second = _evaluation(1, {"cube": (100.0, 100.0, 100.0), "untrained_2": (0.0, 0.0, None)})
    training, untrained = evaluation_difference_rows([first, second])
    assert (training["targets"], training["minus"], training["runs"]) == ("training", "teacher", 2)
    assert training["difference"] == -25.0 and np.isclose(training["sd"], np.std([-50.0, 0.0], ddof=1))
    assert untrained["difference"] == -75.0 and untrained["ci low"] < -75.0 < untrained["ci high"]
    parsed = json.loads(evaluation_text([first], "json"))["differences"]
    assert [(r["targets"], r["difference"], r["sd"]) for r in parsed] == [("training", -50.0, None), ("untrained", -50.0, None)]


def test_an_evaluation_of_one_set_of_targets_has_neither_columns_nor_differences_of_the_other():
    """`mtrnn evaluate --only untrained`: no training column, sd or differences; the title says the set was left out."""
    from bootstrap.learned.results import evaluation_difference_rows, evaluation_rows
    from bootstrap.report.mtrnn_report import evaluation_text

    runs = [_evaluation(seed, {"untrained_2": (100.0, 50.0 * seed, None)}) for seed in (0, 1)]
    for one in runs:
        one["trials"], one["targets"]["training"] = {"training": 0, "untrained": 3}, []
    rows, columns = evaluation_rows(runs)
    assert columns == ("method", "untrained", "untrained_2", "runs", "untrained sd")
    assert rows[0]["untrained"] == 62.5 and "training" not in rows[0]
    [untrained] = evaluation_difference_rows(runs)
    assert (untrained["targets"], untrained["minus"], untrained["difference"]) == ("untrained", "teacher", -37.5)
    assert "trials per target and run: training targets left out, 3 untrained;" in evaluation_text(runs, "markdown").splitlines()[0]


def _trained_run(folder: Path) -> Path:
    """A run log with what `mtrnn plot` draws from: the CAE's and MTRNN's telemetry, two demonstrations and one learned trial."""
    rng = np.random.default_rng(0)
    joints = {"low": [-1.0] * 7, "high": [1.0] * 7}
    with RunLog.open(folder, RunConfig(0, "targets", "mtrnn", SETTINGS, "test")) as log:
        for k in (1, 2):
            log.record_stage("cube", k, "demonstration", {}, {"demo_joints": rng.uniform(-1, 1, (108, 7))})
        log.record_stage("models", 1, "cae", {}, {"loss": np.linspace(1.0, 0.1, 20)})
        mtrnn = {"scalers": {"joint": joints}, "input_sets": ["image_tactile_joint"], "demonstration_targets": ["cube", "cube"],
                 "selected_iteration": {"image_tactile_joint": 10}}
        log.record_stage("models", 1, "mtrnn", mtrnn, {"loss": np.linspace(2.0, 0.2, 20)[:, None], "cs": rng.normal(size=(1, 2, 108, 13))})
        log.record_stage("untrained_1", 1, "exp1_image_tactile_joint", {"success": {"left": True, "upper": True, "right": False},
                         "cs_step20": rng.normal(size=13).tolist()},
                         {"trial_joints": rng.uniform(-1, 1, (108, 7)), "trial_tactile": rng.uniform(0, 2, (108, 12))})
    return folder


def test_plot_reads_the_whole_run_before_it_writes_a_figure(run, tmp_path):
    """`mtrnn plot` draws Figs. 8, 10, 11 and the losses from the log; with one telemetry file damaged it exits 2
    naming the file, and neither the --out folder nor any figure exists (the damaged file is the last one read)."""
    good = _trained_run(tmp_path / "good")
    result = run(["mtrnn", "plot", "--run", str(good), "--out", str(tmp_path / "figs")], ROOT)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "cs_pca.png", "joints_untrained_1.png", "loss.png", "tactile_untrained_1.png"]
    damaged = _trained_run(tmp_path / "damaged")
    with RunLog.read(damaged) as log:
        trial = damaged / log.stages(object="untrained_1")[0].telemetry_file
    trial.write_bytes(trial.read_bytes()[:-10])
    result = run(["mtrnn", "plot", "--run", str(damaged), "--out", str(tmp_path / "none")], ROOT)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "truncated or damaged" in result.stderr, result.stderr
    assert not (tmp_path / "none").exists()


def test_a_run_stopped_in_experiment_2_pairs_its_differences_on_the_targets_both_methods_met_and_says_what_is_missing(run, tmp_path):
    """Killed after the full model wiped cube and bowl but the replay only cube (cup demonstrated, never met): the difference is over cube alone, one line names the gaps."""
    from bootstrap.learned.results import table_difference_rows

    folder = tmp_path / "stopped"
    wiped = {("cube", "image_tactile_joint"): 1, ("bowl", "image_tactile_joint"): 3, ("cube", "replay"): 2}
    with RunLog.open(folder, RunConfig(0, "targets", "mtrnn", SETTINGS, "test")) as log:
        for target in ("cube", "bowl", "cup"):
            log.record_stage(target, 1, "demonstration", {})
        for (target, method), n in wiped.items():
            log.record_stage(target, 1, f"exp2_{method}", {"success": dict(zip(("left", "upper", "right"), [True] * n + [False] * (3 - n)))})
    with RunLog.read(folder) as log:
        (row,) = table_difference_rows(log)
    assert (row["minus"], row["runs"]) == ("replay", 1)
    assert np.isclose(row["difference"], 100 * (1 / 3 - 2 / 3))
    result = run(["mtrnn", "table", "--run", str(folder), "--table", "diff", "--format", "json"], ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stderr == (
        f"bootstrap: run {folder}: experiment 2 unfinished (bowl: no replay trial; cup: no trial): the rates and means are over "
        "the trials logged, the paired differences over the targets both methods met; `bootstrap mtrnn run` on the run resumes it\n"
    )
