"""The Ray engine: each point a Ray task, on a local Ray instance or on a cluster.

The only module that imports ``ray``, and only when ``--engine ray`` is asked for
(`run_ray` imports it).  A task asks for one CPU and its worker process is recycled
after it (``max_calls=1``), so native PyBullet state never outlives a campaign; it runs
`bootstrap.sweep.task.run_point`, the same job as a local worker's.  Without an address
a local instance is started for this machine (``num_cpus`` = workers, no dashboard, a
small object store: tasks pass a few hundred bytes each way) and shut down afterwards;
with ``address`` the sweep joins that cluster and leaves it running; when Ray is
already initialised in this process (a notebook, a test) it is used as it is.

Every node must have the same version of wipe-bootstrap installed and see the sweep's
folder at the same path (shared storage); a worker that does not fails its point
with that message (`bootstrap.sweep.task.check_sweep_visible`).
"""

from __future__ import annotations

import importlib.util
from typing import Callable, Sequence

from bootstrap.errors import BadInput
from bootstrap.sweep.task import PointOutcome, PointTask, one_line, run_point

POLL_S = 0.5
OBJECT_STORE_BYTES = 100 * 1024 * 1024
"""Object store of a local Ray instance (Ray's minimum is 75 MB)."""


RAY_MISSING = "--engine ray: Ray is not installed; install the extra: pip install -e '.[cluster]'"


def check_ray_installed() -> None:
    """`BadInput` when Ray cannot be imported (checked before the sweep's folder is made; Ray itself is not loaded)."""
    if importlib.util.find_spec("ray") is None:
        raise BadInput(RAY_MISSING)


def _import_ray():
    try:
        import ray
    except ImportError:
        raise BadInput(RAY_MISSING) from None
    return ray


def run_ray(
    tasks: Sequence[PointTask],
    workers: int,
    on_outcome: Callable[[PointOutcome], None],
    on_tick: Callable[[], None] = lambda: None,
    address: str | None = None,
) -> None:
    """Run ``tasks`` as Ray tasks; ``on_outcome`` gets each result as it comes (see the module docstring)."""
    ray = _import_ray()
    started_here = not ray.is_initialized()
    if started_here:
        if address is None:
            ray.init(num_cpus=workers, include_dashboard=False, object_store_memory=OBJECT_STORE_BYTES,
                     log_to_driver=False, configure_logging=False)
        else:
            try:
                ray.init(address=address, log_to_driver=False, configure_logging=False)
            except (ConnectionError, RuntimeError, ValueError) as error:
                raise BadInput(f"--address {address}: cannot join the Ray cluster: {one_line(error)}") from None
    remote = ray.remote(num_cpus=1, max_calls=1)(run_point)
    refs = {remote.remote(task): task for task in tasks}
    pending = list(refs)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=POLL_S)
            for ref in ready:
                on_outcome(_outcome(ray, ref, refs[ref]))
            on_tick()
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref)  # raises KeyboardInterrupt in a running task: its run log rolls back and unlocks
        for ref in pending:
            try:
                on_outcome(_outcome(ray, ref, refs[ref]))
            except KeyboardInterrupt:
                break
        raise
    finally:
        if started_here:
            ray.shutdown()


def _outcome(ray, ref, task: PointTask) -> PointOutcome:
    """The task's outcome; a cancelled task is interrupted, a crashed worker a failure."""
    try:
        return ray.get(ref)
    except ray.exceptions.TaskCancelledError:
        return PointOutcome(task.name, "interrupted", None, 0.0, "", 0)
    except ray.exceptions.RayError as error:
        return PointOutcome(task.name, "failed", f"Ray: {one_line(error).splitlines()[0][:300]}", 0.0, "", 0)
