"""The Ray engine: each point a Ray task, on a local Ray instance or on a cluster.

The only module that imports ``ray``, and only when ``--engine ray`` is asked for
(`ray_cluster` imports it).  `ray_cluster` joins the cluster (or starts the local
instance) before the sweep writes anything, so a wrong or dead ``--address`` is one
line and an untouched ``--out``; an address where nothing answers, or where what answers
is not a Ray head (`not_grpc`: a web server, the dashboard's port), is refused within
`JOIN_PROBE_S` instead of after Ray's own retries (minutes).  A task asks for one CPU
and its worker process is recycled after it (``max_calls=1``), so native PyBullet state
never outlives a campaign; it runs `bootstrap.sweep.task.run_point`, the same job as a
local worker's.  Without an address a local instance is started for this machine
(``num_cpus`` = workers, no dashboard, a small object store: tasks pass a few hundred
bytes each way) and shut down afterwards; with ``address`` the sweep joins that cluster
and leaves it running; when Ray is already initialised in this process (a notebook, a
test) it is used as it is.  A task whose worker or node dies is retried by Ray (its
point resumes through its run log); a cluster whose head stops answering for
`CLUSTER_LOST_S` ends the sweep with one line (`BootstrapError`), before Ray's own
driver gives up and exits the process.

Every node must have the same version of wipe-bootstrap installed and see the sweep's
folder at the same path (shared storage); a worker that does not fails its point
with that message (`bootstrap.sweep.task.check_sweep_visible`).
"""

from __future__ import annotations

import importlib.util
import os
import socket
import sys
import time
from contextlib import contextmanager, redirect_stdout
from typing import Callable, Iterator, Sequence

from bootstrap.errors import BadInput, BootstrapError
from bootstrap.sweep.task import PointOutcome, PointTask, one_line, run_point

POLL_S = 0.5
OBJECT_STORE_BYTES = 100 * 1024 * 1024
"""Object store of a local Ray instance (Ray's minimum is 75 MB)."""

JOIN_PROBE_S = 5.0
"""How long `ray_cluster` waits for a TCP connection, then for a gRPC answer, at ``--address`` before refusing it (s)."""

CLUSTER_LOST_S = 10.0
"""How long the head may refuse connections before the sweep ends (s; Ray's driver exits the process after 60)."""

HEAD_PROBE_S = 1.0
"""How often `run_ray` checks that the head still answers (s)."""

HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes((0, 0, 0, 4, 0, 0, 0, 0, 0))
"""HTTP/2's client connection preface and an empty SETTINGS frame (RFC 9113, 3.4 and 6.5)."""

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


def head_endpoint(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of an address ``HOST:PORT`` (or ``ray://HOST:PORT``); None for Ray's others ("auto", ...)."""
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        return None
    return host, int(port)


def unreachable(endpoint: tuple[str, int], timeout_s: float) -> str | None:
    """Why nothing accepts a TCP connection at ``endpoint`` within ``timeout_s`` (None: something does)."""
    try:
        socket.create_connection(endpoint, timeout=timeout_s).close()
    except socket.timeout:
        return f"no answer within {timeout_s:g} s"
    except OSError as error:
        return error.strerror or type(error).__name__
    return None


def not_grpc(endpoint: tuple[str, int], timeout_s: float) -> str | None:
    """Why what accepts connections at ``endpoint`` is not a gRPC server (None: it is, or TLS hides it).

    A Ray head's GCS (and Ray Client's server) speaks gRPC, that is HTTP/2: it answers the
    client's connection preface with a SETTINGS frame at once.  A web server (the dashboard's
    port, 8265) answers in HTTP/1, and another service stays silent or closes.  With Ray's
    TLS on (``RAY_USE_TLS``) the cleartext preface cannot be answered, so nothing is checked.
    """
    if os.environ.get("RAY_USE_TLS", "0").strip().lower() in {"1", "true"}:
        return None
    try:
        with socket.create_connection(endpoint, timeout=timeout_s) as connection:
            connection.sendall(HTTP2_PREFACE)
            frame, deadline = b"", time.monotonic() + timeout_s
            while len(frame) < 9:  # TCP may split even a 9-byte header
                connection.settimeout(max(deadline - time.monotonic(), 1e-3))
                part = connection.recv(9 - len(frame))
                if not part:
                    break
                frame += part
    except socket.timeout:
        return f"it accepts connections but gave no gRPC answer within {timeout_s:g} s"
    except OSError as error:
        return error.strerror or type(error).__name__
    if len(frame) == 9 and frame[3] == 4:
        return None
    if frame.startswith(b"HTTP/") or frame.lstrip().startswith(b"<"):
        return "a web server answers, not a Ray head: the dashboard listens on 8265, the head on 6379 unless set"
    return "what answers does not speak gRPC, as a Ray head does"


@contextmanager
def ray_cluster(workers: int, address: str | None = None) -> Iterator[None]:
    """Join the Ray cluster at ``address``, or start a local instance of ``workers`` CPUs, for the block.

    `BadInput` when the address is malformed, nothing answers there, or Ray cannot join
    it.  What was started here is shut down at the end; a cluster joined is left running.
    Whatever is printed on stdout meanwhile goes to stderr.
    """
    ray = _import_ray()
    if ray.is_initialized():
        yield
        return
    # Ray prints the cluster's error messages (a dead worker, a dead node) on stdout,
    # which is the sweep's result (`sweep run --json`): they go to stderr while we hold Ray.
    with redirect_stdout(sys.stderr):
        if address is None:
            ray.init(address="local", num_cpus=workers, include_dashboard=False, object_store_memory=OBJECT_STORE_BYTES,
                     log_to_driver=False, configure_logging=False)
        else:
            endpoint = head_endpoint(address)
            if endpoint is not None:  # Ray's other forms ("auto", ...) are left to Ray
                if (reason := unreachable(endpoint, JOIN_PROBE_S)) is not None:
                    raise BadInput(
                        f"--address {address}: no Ray cluster there ({reason}); start one with "
                        f"`ray start --head --port {endpoint[1]}` or give the head's HOST:PORT"
                    )
                if (reason := not_grpc(endpoint, JOIN_PROBE_S)) is not None:  # the port is taken: no head can start there
                    raise BadInput(f"--address {address}: no Ray cluster there ({reason}); give the head's HOST:PORT")
            try:
                ray.init(address=address, log_to_driver=False, configure_logging=False)
            except (ConnectionError, RuntimeError, ValueError) as error:
                raise BadInput(f"--address {address}: cannot join the Ray cluster: {one_line(error)}") from None
        try:
            yield
        finally:
            ray.shutdown()


def run_ray(
    tasks: Sequence[PointTask],
    on_outcome: Callable[[PointOutcome], None],
    on_tick: Callable[[], None] = lambda: None,
) -> None:
    """Run ``tasks`` as Ray tasks inside `ray_cluster`; ``on_outcome`` gets each result as it comes.

    Raises `BootstrapError` when the cluster's head stops answering (module docstring).
    """
    ray = _import_ray()
    head = head_endpoint(ray.get_runtime_context().gcs_address)
    remote = ray.remote(num_cpus=1, max_calls=1)(run_point)
    refs = {remote.remote(task): task for task in tasks}
    pending = list(refs)
    probed, lost_since = 0.0, None
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=POLL_S)
            for ref in ready:
                on_outcome(_outcome(ray, ref, refs[ref]))
            on_tick()
            now = time.monotonic()
            if head is not None and pending and now - probed >= HEAD_PROBE_S:
                probed = now
                if unreachable(head, HEAD_PROBE_S) is None:
                    lost_since = None
                elif lost_since is None:
                    lost_since = now
                elif now - lost_since >= CLUSTER_LOST_S:
                    raise BootstrapError(
                        f"the Ray cluster is gone (its head {head[0]}:{head[1]} refuses connections for "
                        f"{CLUSTER_LOST_S:g} s); the run logs keep every finished stage: restart the cluster "
                        "(or use --engine local) and run `sweep run` again to resume"
                    )
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref)  # raises KeyboardInterrupt in a running task: its run log rolls back and unlocks
        for ref in pending:
            try:
                on_outcome(_outcome(ray, ref, refs[ref]))
            except KeyboardInterrupt:
                break
        raise


def _outcome(ray, ref, task: PointTask) -> PointOutcome:
    """The task's outcome; a cancelled task is interrupted, a crashed worker a failure."""
    try:
        return ray.get(ref)
    except ray.exceptions.TaskCancelledError:
        return PointOutcome(task.name, "interrupted", None, 0.0, "", 0)
    except ray.exceptions.RayError as error:
        return PointOutcome(task.name, "failed", f"Ray: {one_line(error).splitlines()[0][:300]}", 0.0, "", 0)
