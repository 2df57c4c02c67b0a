"""Console output of `bootstrap mtrnn`: Rich progress of a run, and Tables IV and V from its log."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from bootstrap.learned.results import TABLE_IV_COLUMNS, table_iv_rows, table_v_rows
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


def mtrnn_tables(logs: RunLog | Sequence[RunLog], fmt: str) -> str:
    """Table IV and Table V of a run, or of several runs' trials pooled, in one of `bootstrap.report.table.FORMATS`."""
    rows_v, columns_v = table_v_rows(logs)
    table_iv = format_table(table_iv_rows(logs), TABLE_IV_COLUMNS, fmt)
    table_v = format_table(rows_v, columns_v, fmt)
    if fmt == "json":
        return f'{{"table_iv": {table_iv}, "table_v": {table_v}}}'
    return f"Table IV (experiment 1, untrained objects, % of trials wiped per side)\n\n{table_iv}\n\n" \
           f"Table V (experiment 2, training objects, % of trials wiped per side)\n\n{table_v}"


def mtrnn_run(run_dir, targets, seed: int, preset: str, as_json: bool) -> str:
    """Run (or resume) an mtrnn run (`bootstrap.learned.run.run_mtrnn`) with a progress display; the text to print.

    JSON: ``run``, ``wall_s`` (this call), ``stage_wall_s`` (every logged stage, summed per
    kind), ``peak_rss_mib`` (this process), ``table_iv``, ``table_v``.
    """
    import json
    import resource
    import time

    from bootstrap.learned.results import stage_times
    from bootstrap.learned.run import check_inputs, run_checked

    chosen = check_inputs(targets, seed, preset)  # bad input answers before the progress display starts
    started = time.perf_counter()
    with mtrnn_progress(enabled=not as_json) as progress:
        run_checked(run_dir, targets, seed, chosen, progress)
    wall = time.perf_counter() - started
    log = RunLog.read(run_dir)
    try:
        if not as_json:
            return mtrnn_tables(log, "markdown")
        rows_v, _ = table_v_rows(log)
        return json.dumps({
            "run": str(run_dir), "wall_s": wall, "stage_wall_s": stage_times(log),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "table_iv": table_iv_rows(log), "table_v": rows_v,
        })
    finally:
        log.close()
