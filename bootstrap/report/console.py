"""Human-readable console output (Rich tables) for the CLI's non-JSON mode."""

from __future__ import annotations

from typing import Any, Sequence

from contextlib import contextmanager
from typing import Callable, Iterator

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table


def print_objects(rows: Sequence[dict[str, Any]], folder: str) -> None:
    """Print the catalog of ``folder`` (as given) as a table: id, name, shape, height (mm); names are shown as written (no Rich markup)."""
    table = Table(title=f"Object catalog {escape(folder)}")
    for column in ("id", "name", "shape", "height (mm)"):
        # An id is what the user types next: wrapped when long, never cut with an ellipsis.
        table.add_column(
            column, justify="right" if column.startswith("height") else "left",
            overflow="fold" if column in ("id", "name") else "ellipsis",
        )
    for row in rows:
        table.add_row(row["id"], escape(row["name"]), row["shape"], f"{row['height_mm']:.0f}")
    Console().print(table)


def print_wipe(result: Any) -> None:
    """Print one wiping experiment: per-period figures, then the summary."""
    data = result.to_dict()
    console = Console()
    table = Table(title=f"Wiping with {data['object']} (a0 = {data['amplitude_start']:.3f})")
    table.add_column("period", justify="right")
    table.add_column("amplitude", justify="right")
    table.add_column("force mean (N)", justify="right")
    table.add_column("in band", justify="right")
    table.add_column("dirt (truth)", justify="right")
    sensors = {
        name: data[f"dirt_{name}_per_period"] for name in ("camera", "haptic") if data.get(f"dirt_{name}_per_period") is not None
    }
    for name in sensors:
        table.add_column(f"dirt ({name})", justify="right")
    for i, period in enumerate(data["per_period"], start=1):
        cells = [
            str(i),
            f"{period['amplitude']:.3f}",
            f"{period['force_mean_n']:.1f}",
            f"{period['force_in_band']:.0%}",
            f"{period['dirt_truth']:.3f}",
        ]
        for values in sensors.values():
            value = values[i - 1]
            cells.append("skipped" if value is None else f"{value:.3f}")
        table.add_row(*cells)
    console.print(table)
    console.print(
        f"amplitude a = {data['amplitude']:.3f}, force in band (last period) = {data['force_in_band']:.0%}, "
        f"dirt {data['dirt_truth_start']:.3f} -> {data['dirt_truth']:.3f}; "
        f"{data['sim_s']:.1f} s simulated in {data['wall_s']:.1f} s ({data['physics_steps']} physics steps)"
    )


@contextmanager
def campaign_progress(n_objects: int, enabled: bool = True) -> Iterator[Callable[..., None] | None]:
    """A Rich progress bar over a campaign's objects, showing object, stage, trial and elapsed time.

    Yields the callback the engine reports to (None when disabled).
    """
    if not enabled:
        yield None
        return
    progress = Progress(
        TextColumn("[bold]{task.fields[object]}"),
        TextColumn("{task.fields[stage]}"),
        TextColumn("{task.fields[trial]}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} objects"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    )
    task = progress.add_task("campaign", total=n_objects, object="", stage="", trial="")
    seen: list[str] = []

    def report(object: str | None = None, stage: str | None = None, trial: str | None = None) -> None:
        fields = {}
        if object is not None:
            if object not in seen:
                if seen:
                    progress.advance(task)
                seen.append(object)
            fields["object"] = object
            fields["trial"] = ""
        if stage is not None:
            fields["stage"] = stage
        if trial is not None:
            fields["trial"] = trial
        progress.update(task, **fields)

    with progress:
        yield report
        progress.update(task, completed=n_objects)


@contextmanager
def sweep_progress(total: int, enabled: bool = True) -> Iterator[Callable[..., None] | None]:
    """A Rich progress bar over a sweep's points: done, failed, running, pending and the elapsed time.

    Yields the callback the sweep reports its counts to (None when disabled).  The bar
    appears at the first report, which the sweep makes once its input checks passed, so
    that a refusal is the one line of its error.
    """
    if not enabled:
        yield None
        return
    progress = Progress(
        TextColumn("[bold]sweep"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} done"),
        TextColumn("[red]{task.fields[failed]} failed"),
        TextColumn("{task.fields[running]} running"),
        TextColumn("{task.fields[pending]} pending"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    )
    task = progress.add_task("sweep", total=total, failed=0, running=0, pending=total)

    started = False

    def report(done: int = 0, failed: int = 0, running: int = 0, pending: int = 0, **_: object) -> None:
        nonlocal started
        if not started:
            progress.start()
            started = True
        progress.update(task, completed=done, failed=failed, running=running, pending=pending)

    try:
        yield report
    finally:
        if started:
            progress.stop()


def print_sweep_status(status: dict[str, Any]) -> None:
    """Print a sweep's status (`SweepStatus.to_dict`): one row per point, then the counts."""
    table = Table(title=f"Sweep {status['sweep']}")
    for column in ("point", "status", "objects", "reason"):
        table.add_column(column, justify="right" if column == "objects" else "left")
    colours = {"done": "green", "failed": "red", "running": "yellow", "pending": ""}
    for point in status["points"]:
        colour = colours[point["status"]]
        shown = f"[{colour}]{point['status']}[/{colour}]" if colour else point["status"]
        objects = f"{point['objects_done']}/{point['objects_total']}"
        table.add_row(escape(point["name"]), shown, objects, escape(point["reason"] or ""))
    console = Console()
    console.print(table)
    console.print(", ".join(f"{count} {name}" for name, count in status["counts"].items()))
