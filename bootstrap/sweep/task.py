"""One point of a sweep as a task: what a worker process receives, runs and returns.

`run_point` is the whole job of a worker, the same under every engine: check that the
sweep's folder is visible here (on a cluster it must be on storage every node mounts at
the same path), read the point's catalog, check its objects, and run (or resume) the
campaign in the point's run folder (`bootstrap.cycle.engine.run_objects`).  It returns
a `PointOutcome` instead of raising, so a failure reaches the sweep as one line and
never stops the other points.  A worker uses one core: numerical libraries run on one
thread and the head camera renders in the worker's own process (no render server), so
every engine computes alike.
"""

from __future__ import annotations

import json
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

from bootstrap.catalog import DEFAULT_CATALOG_DIR, check_reference, load_catalog
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.engine import run_objects
from bootstrap.cycle.results import campaign_objects
from bootstrap.errors import BadInput, BootstrapError
from bootstrap.sim.render_server import DISABLE_ENV as RENDER_SERVER_ENV
from bootstrap.sweep.manifest import MANIFEST_NAME

OUTCOMES: tuple[str, ...] = ("done", "failed", "interrupted")


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs to run one point (picklable; paths absolute)."""

    sweep_dir: str
    sweep_id: str
    name: str
    run_dir: str
    catalog: str
    objects: tuple[str, ...]
    seed: int
    config: ExperimentConfig
    shipped_catalog: bool = False
    """The point uses the shipped catalog: each worker reads its own installation's (``catalog`` is the driver's
    path to it, which a node that installed the package elsewhere does not have; the run log checks its hash)."""

    @property
    def catalog_dir(self) -> str:
        """The catalog this worker reads."""
        return str(DEFAULT_CATALOG_DIR) if self.shipped_catalog else self.catalog


@dataclass(frozen=True)
class PointOutcome:
    """What became of a task: ``status`` one of `OUTCOMES`, the one-line ``reason`` of a failure."""

    name: str
    status: str
    reason: str | None
    wall_s: float
    host: str
    pid: int


def one_line(error: BaseException) -> str:
    """An exception as one line: a `BootstrapError`'s own message, others with their type."""
    text = " ".join(str(error).split()) or "no message"
    return text if isinstance(error, BootstrapError) else f"{type(error).__name__}: {text}"


def check_sweep_visible(sweep_dir: Path, sweep_id: str) -> None:
    """`BadInput` unless this host sees the sweep's folder (its manifest, with this sweep's id)."""
    host = socket.gethostname()
    manifest = sweep_dir / MANIFEST_NAME
    try:
        stored = json.loads(manifest.read_text(encoding="utf-8")).get("sweep_id")
    except (OSError, ValueError, AttributeError):
        raise BadInput(
            f"worker on {host} cannot see the sweep folder {sweep_dir} (no readable {MANIFEST_NAME}): "
            "put --out on storage that every node mounts at the same path"
        ) from None
    if stored != sweep_id:
        raise BadInput(
            f"worker on {host}: {sweep_dir} holds another sweep (id {stored}, expected {sweep_id}): "
            "put --out on storage that every node mounts at the same path"
        )


def run_point(task: PointTask) -> PointOutcome:
    """Run (or resume) one point's campaign; never raises for the campaign's own failures."""
    from threadpoolctl import threadpool_limits

    started = time.perf_counter()
    host, pid = socket.gethostname(), os.getpid()

    def outcome(status: str, reason: str | None = None) -> PointOutcome:
        return PointOutcome(task.name, status, reason, time.perf_counter() - started, host, pid)

    # One core per campaign: the head camera renders in the worker itself, not in a render
    # server beside it (the pool already fills every core; a server per worker would
    # oversubscribe them), unless the user asked otherwise.  Set for the point only, so that
    # a point run in the caller's own process leaves its setting as it was.
    asked = os.environ.get(RENDER_SERVER_ENV)
    os.environ.setdefault(RENDER_SERVER_ENV, "0")
    try:
        with threadpool_limits(1):
            check_sweep_visible(Path(task.sweep_dir), task.sweep_id)
            catalog = load_catalog(task.catalog_dir)
            check_reference(catalog, task.catalog_dir)
            objects = campaign_objects(catalog, task.objects, f"objects of point {task.name}")
            run_objects(Path(task.run_dir), catalog, objects, task.seed, task.config)
    except KeyboardInterrupt:
        return outcome("interrupted")
    except Exception as error:  # one point's failure, reported as a line, never a crash of the sweep
        return outcome("failed", one_line(error))
    finally:
        if asked is None:
            os.environ.pop(RENDER_SERVER_ENV, None)
    return outcome("done")
