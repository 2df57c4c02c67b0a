"""The local engine: a process pool on this machine, one campaign per worker process.

`concurrent.futures.ProcessPoolExecutor` with the *spawn* start method, so that no
PyBullet client (nor any other native state) crosses a fork: each worker is a fresh
interpreter that runs campaigns one after another, each world with its own client,
connected and disconnected by the world (no client is shared between campaigns or
threads).  A worker watches its parent: when the sweep is stopped
(Ctrl-C reaches the parent only: workers ignore SIGINT) or its parent dies, it
interrupts its campaign, whose run log rolls back the stage in flight and releases its
lease, so the next ``sweep run`` resumes at once.
"""

from __future__ import annotations

import _thread
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Sequence

from bootstrap.errors import BootstrapError
from bootstrap.sweep.task import PointOutcome, PointTask, run_point

POLL_S = 0.5
"""How often the parent wakes to refresh the progress display, and a worker checks on its parent (s)."""


_worker: dict[str, object] = {}
"""This worker process's stop event and whether it is running a task (set by `_start_worker`)."""


def _watch_parent(stop, parent_pid: int) -> None:
    """Interrupt this worker's task when the sweep stops or its parent is gone; leave when idle and orphaned.

    An orphan whose task was interrupted leaves once the task has unwound (its run log
    rolled back and released): no parent will ever send it another task.
    """
    while not stop.wait(POLL_S):
        if os.getppid() != parent_pid:
            break
    if _worker.get("busy"):
        _thread.interrupt_main(signal.SIGTERM)
    while os.getppid() != parent_pid:
        if not _worker.get("busy"):
            os._exit(0)
        time.sleep(POLL_S)


def _interrupted(signum, frame) -> None:
    raise KeyboardInterrupt


def _start_worker(stop, parent_pid: int) -> None:
    """Pool initializer: remember the stop event and start the watchdog thread (module docstring)."""
    _worker["stop"] = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a terminal's Ctrl-C reaches the parent, which stops us
    signal.signal(signal.SIGTERM, _interrupted)  # the watchdog's (and a terminate's) way to stop the task
    threading.Thread(target=_watch_parent, args=(stop, parent_pid), name="sweep-watchdog", daemon=True).start()


def _run_in_worker(task: PointTask) -> PointOutcome:
    """`run_point`, unless the sweep stopped before this worker took the task."""
    if _worker["stop"].is_set():
        return PointOutcome(task.name, "interrupted", None, 0.0, "", os.getpid())
    _worker["busy"] = True
    try:
        return run_point(task)
    finally:
        _worker["busy"] = False


def run_local(
    tasks: Sequence[PointTask],
    workers: int,
    on_outcome: Callable[[PointOutcome], None],
    on_tick: Callable[[], None] = lambda: None,
) -> None:
    """Run ``tasks`` on ``workers`` processes; ``on_outcome`` gets each result as it comes.

    On KeyboardInterrupt the workers are told to stop, their (interrupted) outcomes are
    delivered, and the interrupt propagates.  A worker that dies (killed, out of memory)
    breaks the pool: `BootstrapError`, the run logs keep what was done.
    """
    context = multiprocessing.get_context("spawn")
    stop = context.Event()
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_start_worker,
        initargs=(stop, os.getpid()),
    )
    pending: set[Future] = set()
    try:
        pending = {pool.submit(_run_in_worker, task) for task in tasks}
        while pending:
            done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            for future in done:
                on_outcome(future.result())
            on_tick()
    except KeyboardInterrupt:
        stop.set()
        for future in pending:
            future.cancel()
        for future in pending:
            if not future.cancelled():
                try:
                    on_outcome(future.result())
                except (BrokenProcessPool, KeyboardInterrupt):
                    pass
        raise
    except BrokenProcessPool:
        stop.set()
        raise BootstrapError(
            "a worker process died (killed, or out of memory); the run logs keep every finished stage: "
            "run `sweep run` again to resume"
        ) from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
