"""Running a sweep: points from the spec, the manifest, the engine, the progress display.

`run_sweep` opens (or resumes) the sweep's folder, holds its lock (one process runs a
sweep at a time), skips the points that are done, hands the others to
the engine (`ENGINES`) and records each outcome in the manifest as it arrives: a failure
with its one-line reason, a success by clearing any earlier failure.  Points that are
part done resume through their own run log.  It returns the sweep's status.
"""

from __future__ import annotations

import fcntl
import os
import time
from contextlib import ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterator

from bootstrap.catalog import DEFAULT_CATALOG_DIR
from bootstrap.errors import BadInput, shown
from bootstrap.files import make_output_dir
from bootstrap.sweep import WORKERS_ALLOWED
from bootstrap.sweep.grid import points
from bootstrap.sweep.manifest import STATUSES, SweepStatus, open_sweep, running_holder, sweep_status, write_manifest
from bootstrap.sweep.settings import experiment_for
from bootstrap.sweep.spec import SweepSpec
from bootstrap.sweep.task import PointOutcome, PointTask

ENGINES: tuple[str, ...] = ("local", "ray")

LEASE_PROBE_S = 2.0
"""How often the progress display reads the run folders' leases to count the running points (s)."""

Progress = Callable[..., None]
"""Called with done=, failed=, running=, total= counts whenever they may have changed."""


def default_workers() -> int:
    """The local engine's default: one worker per core."""
    return os.cpu_count() or 1


def check_engine(engine: str, workers: int | None, address: str | None) -> int:
    """The number of workers for ``engine``; `BadInput` for an unknown engine, one not installed, or an option that does not fit."""
    if engine not in ENGINES:
        raise BadInput(f"--engine {shown(engine)}: must be one of {', '.join(ENGINES)}")
    if address is not None and engine != "ray":
        raise BadInput(f"--address {address}: only with --engine ray")
    if address is not None and workers is not None:
        raise BadInput(f"--workers {workers}: with --address the cluster's CPUs decide; leave --workers out")
    if workers is not None and workers < 1:
        raise BadInput(f"--workers {workers}: must be {WORKERS_ALLOWED}")
    if engine == "ray":
        from bootstrap.sweep.ray_engine import check_ray_installed

        check_ray_installed()
    return default_workers() if workers is None else workers


def run_sweep(
    spec: SweepSpec,
    sweep_dir: Path,
    engine: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: Progress | None = None,
) -> SweepStatus:
    """Run (or resume) every point of ``spec`` in ``sweep_dir``; returns the final status.

    Raises `BadInput` before any work for a spec that differs from the folder's (more
    seeds aside), an unknown engine, a Ray cluster that cannot be joined (checked before
    anything is written), or a folder another process is running.  A point
    whose run another process holds fails with that reason (its run log refuses it).
    KeyboardInterrupt stops the workers cleanly and propagates (the next call resumes).
    The status names ``sweep_dir`` as given, as `sweep_status` does; the workers get it absolute.
    """
    count = check_engine(engine, workers, address)
    given, sweep_dir = str(Path(sweep_dir)), Path(sweep_dir).absolute()
    grid = points(spec)
    for point in grid:  # every point's config is valid before anything starts
        experiment_for(point.settings, spec.source)
    with ExitStack() as stack:
        if engine == "ray":  # joined (or started) before anything is written: a wrong --address leaves --out alone
            from bootstrap.sweep.ray_engine import ray_cluster

            stack.enter_context(ray_cluster(count, address))
        make_output_dir("--out", sweep_dir)
        stack.enter_context(_sweep_lock(sweep_dir))
        manifest = open_sweep(sweep_dir, spec, grid)
        status = _run_points(spec, sweep_dir, grid, manifest, engine, count, address, progress)
    return replace(status, sweep_dir=given)


@contextmanager
def _sweep_lock(sweep_dir: Path) -> Iterator[None]:
    """Hold the kernel lock on the sweep's folder: one process runs (and writes the manifest of) a sweep at a time.

    Released by the kernel however the process ends, so a killed sweep never blocks the next.
    """
    descriptor = os.open(sweep_dir, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise BadInput(f"--out {sweep_dir}: another process is running this sweep; wait for it or stop it") from None
        yield
    finally:
        os.close(descriptor)


def _run_points(spec, sweep_dir, grid, manifest, engine, count, address, progress) -> SweepStatus:
    before = {p.name: p for p in sweep_status(sweep_dir).points}
    todo = [point for point in grid if before[point.name].status != "done"]
    for point in todo:
        manifest.failures.pop(point.name, None)
    write_manifest(sweep_dir, manifest)
    tasks = [
        PointTask(
            str(sweep_dir), manifest.sweep_id, point.name, str(sweep_dir / point.run), point.settings["catalog"],
            point.objects, point.seed, experiment_for(point.settings, spec.source),
            Path(point.settings["catalog"]) == DEFAULT_CATALOG_DIR,
        )
        for point in todo
    ]
    started = time.monotonic()
    states = {name: status.status for name, status in before.items()}
    for point in todo:
        states[point.name] = "pending"
    probed = [0.0]

    def report() -> None:
        if progress is None:
            return
        now = time.monotonic()
        # Who is running, from the run folders' locks; not on a remote cluster, whose run
        # logs SQLite's WAL keeps current only on the writer's host until they finish.
        if address is None and now - probed[0] >= LEASE_PROBE_S:
            probed[0] = now
            for point in todo:
                if states[point.name] in ("pending", "running"):
                    live = running_holder(sweep_dir / point.run) is not None
                    states[point.name] = "running" if live else "pending"
        counts = {status: sum(1 for s in states.values() if s == status) for status in STATUSES}
        progress(total=len(grid), elapsed_s=now - started, **counts)

    def record(outcome: PointOutcome) -> None:
        if outcome.status == "failed":
            manifest.failures[outcome.name] = {"reason": outcome.reason, "host": outcome.host, "at": time.time()}
        else:
            manifest.failures.pop(outcome.name, None)
        write_manifest(sweep_dir, manifest)
        states[outcome.name] = {"done": "done", "failed": "failed"}.get(outcome.status, "pending")
        report()

    report()
    if tasks:
        if engine == "local":
            from bootstrap.sweep.local import run_local

            run_local(tasks, min(count, len(tasks)), record, report)
        else:
            from bootstrap.sweep.ray_engine import run_ray

            run_ray(tasks, record, report)
    return sweep_status(sweep_dir)
