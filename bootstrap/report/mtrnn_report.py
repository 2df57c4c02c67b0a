"""Console output of `bootstrap mtrnn`: Rich progress of a run, and Tables IV and V from its log."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from bootstrap.errors import BadInput, shown
from bootstrap.learned.results import (
    DIFFERENCE_COLUMNS, TABLE_IV_COLUMNS, evaluation_difference_rows, evaluation_rows, missing_trials, table_difference_rows, table_iv_rows,
    table_v_rows,
)
from bootstrap.report.table import format_table
from bootstrap.runlog import RunLog


@contextmanager
def mtrnn_progress(enabled: bool = True) -> Iterator[Callable[..., None] | None]:
    """Rich progress of a run: stages done of all, what runs now (demonstration, iteration and loss, a checkpoint's validation trials, trial)."""
    if not enabled:
        yield None
        return
    progress = Progress(
        TextColumn("[bold]{task.fields[what]}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TextColumn("{task.fields[detail]}"), TimeElapsedColumn(), console=Console(stderr=True),
    )
    stages = progress.add_task("stages", total=1, what="stages", detail="")
    training = progress.add_task("training", total=1, what="training", detail="", visible=False)

    def report(stage: str, object: str = "", trial: int = 0, done: int | None = None, total: int | None = None,
               iteration: int | None = None, loss: float | None = None, validated: int | None = None,
               **_: Any) -> None:
        if validated is not None:
            progress.update(training, detail=f"checkpoint: validation trial {validated}/{total}")
            return
        if iteration is not None:
            progress.update(training, visible=True, total=total, completed=iteration, what=stage, detail=f"loss {loss:.4g}")
            return
        if done is not None:
            progress.update(stages, total=total, completed=done, detail=f"{stage} {object} {trial}".strip())

    with progress:
        yield report


TABLES: tuple[str, ...] = ("iv", "v", "diff", "all")
"""What ``mtrnn table --table`` prints: Table IV, Table V, the paired differences or all three."""

DIFFERENCES_TITLE = (
    "Paired differences (the image_tactile_joint model minus each method, points of % sides wiped: per run on the "
    "same placements, then over the runs their mean, sd and 95 % t-interval)"
)

_TITLES = {
    "iv": "Table IV (experiment 1, untrained objects, % of trials wiped per side)",
    "v": "Table V (experiment 2, training objects, % of trials wiped per side)",
    "diff": DIFFERENCES_TITLE,
}
_JSON_KEYS = {"iv": "table_iv", "v": "table_v", "diff": "differences"}
_COMMENT = {"csv": "# ", "latex": "% "}
"""How csv and latex mark a table's title line (a comment: pandas' ``comment="#"``, LaTeX's ``%``)."""


def check_table(table: str) -> str:
    """``--table`` checked (BadInput naming the allowed values)."""
    if table not in TABLES:
        raise BadInput(f"--table {shown(table)}: must be one of {', '.join(TABLES)}")
    return table


def mtrnn_tables(logs: RunLog | Sequence[RunLog], fmt: str, table: str = "all") -> str:
    """Table IV, Table V and/or the paired differences (``table``: `TABLES`) of a run, or of several runs' trials pooled.

    In one of `bootstrap.report.table.FORMATS`.  One table prints bare (a csv file's worth);
    several print each under its title (markdown), its title as a comment line (csv,
    latex), or as ``{"table_iv": ..., "table_v": ..., "differences": ...}`` (json).
    """
    parts = {}
    if table in ("iv", "all"):
        parts["iv"] = _table_or_note(table_iv_rows(logs), TABLE_IV_COLUMNS, fmt, "no trials of experiment 1 (no untrained target, or not run yet)")
    if table in ("v", "all"):
        rows_v, columns_v = table_v_rows(logs)
        parts["v"] = _table_or_note(rows_v, columns_v, fmt, "no trials of experiment 2 (not run yet)")
    if table in ("diff", "all"):
        parts["diff"] = _table_or_note(
            table_difference_rows(logs), DIFFERENCE_COLUMNS, fmt, "none: no experiment with the image_tactile_joint model and another method",
        )
    if len(parts) == 1:
        return next(iter(parts.values()))
    if fmt == "json":
        return "{" + ", ".join(f'"{_JSON_KEYS[name]}": {text}' for name, text in parts.items()) + "}"
    if fmt in _COMMENT:
        return "\n\n".join(f"{_COMMENT[fmt]}{_TITLES[name]}\n{text}" for name, text in parts.items())
    return "\n\n".join(f"{_TITLES[name]}\n\n{text}" for name, text in parts.items())


def tables_note(logs: Sequence[RunLog], names: Sequence[str]) -> str | None:
    """One line when a run's experiments are unfinished (`missing_trials`): what is missing, and what the tables are then over."""
    parts = [f"run {name}: {'; '.join(gaps)}" for log, name in zip(logs, names) if (gaps := missing_trials(log))]
    if not parts:
        return None
    return (
        f"{'; '.join(parts)}: the rates and means are over the trials logged, the paired differences over the targets "
        "both methods met; `bootstrap mtrnn run` on the run resumes it"
    )


def _table_or_note(rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: str, note: str) -> str:
    """The rows as a table; in markdown, a table without rows is the note in brackets (csv, latex and json keep their empty table)."""
    if not rows and fmt == "markdown":
        return f"({note})"
    return format_table(rows, columns, fmt)


def evaluation_text(results: Sequence[dict[str, Any]], fmt: str) -> str:
    """`bootstrap.learned.run.evaluate_run` results (one per run, pooled) as a table per method (% of sides wiped), then the paired differences.

    In one of `bootstrap.report.table.FORMATS`: markdown, csv and latex start with a line
    saying what was measured (a comment in csv and latex), and the differences follow
    under their own title line; json is ``{"runs": [result, ...], "rows": [...],
    "differences": [...]}``, every side and placement of every run.
    """
    import json

    rows, columns = evaluation_rows(results)
    differences = evaluation_difference_rows(results)
    if fmt == "json":
        return json.dumps({
            "runs": list(results), "rows": json.loads(format_table(rows, columns, "json")),
            "differences": json.loads(format_table(differences, DIFFERENCE_COLUMNS, "json")),
        })
    first = results[0]
    names = ", ".join(f"{r['run']} (seed {r['seed']})" for r in results)
    trials = ", ".join(f"{n} {group}" if n else f"{group} targets left out" for group, n in first["trials"].items())
    title = (
        f"{'Run' if len(results) == 1 else 'Runs'} {names}: fresh placements within +-{first['jitter_m'] * 1000:g} mm "
        f"(demonstrations and experiments: +-{first['run_jitter_m'] * 1000:g} mm); trials per target and run: "
        f"{trials}; % of sides wiped; placements redrawn "
        f"because the teacher could not reach them: {sum(r['redrawn'] for r in results)}"
    )
    if first.get("untrained_from"):
        title += f"; untrained targets from {first['untrained_from']}, in place of the run's"
    parts = [(title, format_table(rows, columns, fmt))]
    if differences:
        parts.append((DIFFERENCES_TITLE, format_table(differences, DIFFERENCE_COLUMNS, fmt)))
    if fmt in _COMMENT:
        return "\n\n".join(f"{_COMMENT[fmt]}{name}\n{text}" for name, text in parts)
    return "\n\n".join(f"{name}\n\n{text}" for name, text in parts)


def mtrnn_evaluate(
    logs: Sequence[RunLog], targets, jitter_mm: float | None, trials: int | None, methods: Sequence[str], fmt: str,
    untrained=None, only: str | None = None,
) -> str:
    """Evaluate runs with trained models (their logs open read-only) on fresh placements (`bootstrap.learned.run.evaluate_run`); the text to print.

    ``untrained`` (targets of the user's own) replaces the runs' untrained targets;
    ``only`` (``"training"`` or ``"untrained"``) meets that set of targets alone.

    Every run's inputs and placements are checked before the first trial; one progress
    display follows the trials (not with json).
    """
    from bootstrap.learned.run import prepare_evaluation

    jitter_m = None if jitter_mm is None else jitter_mm / 1000.0
    evaluations = [prepare_evaluation(log, targets, jitter_m, trials, methods, untrained, only) for log in logs]
    with mtrnn_progress(enabled=fmt != "json") as progress:  # bad input answered above, before the display
        results = [evaluation(progress) for evaluation in evaluations]
    return evaluation_text(results, fmt)


def mtrnn_run(run_dir, targets, seed: int, preset: str, as_json: bool) -> str:
    """Run (or resume) an mtrnn run (`bootstrap.learned.run.run_mtrnn`) with a progress display; the text to print.

    JSON: ``run``, ``wall_s`` (this call), ``stage_wall_s`` (every logged stage, summed per
    kind), ``peak_rss_mib`` (this process), ``table_iv``, ``table_v``, ``differences``.
    """
    import json
    import resource
    import time

    from bootstrap.learned.results import stage_times
    from bootstrap.learned.run import MtrnnRun, check_inputs, open_run

    chosen = check_inputs(targets, seed, preset)  # bad input answers before the progress display starts
    started = time.perf_counter()
    with open_run(run_dir, targets, seed, chosen) as log:  # the tables read the same log, not a second opening
        with mtrnn_progress(enabled=not as_json) as progress:
            MtrnnRun(log, targets, chosen, progress).run()
        wall = time.perf_counter() - started
        if not as_json:
            return mtrnn_tables(log, "markdown")
        rows_v, _ = table_v_rows(log)
        return json.dumps({
            "run": str(run_dir), "wall_s": wall, "stage_wall_s": stage_times(log),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "table_iv": table_iv_rows(log), "table_v": rows_v, "differences": table_difference_rows(log),
        })
