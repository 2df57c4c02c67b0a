"""Fixtures shared by the test modules."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# The grounding cache of `wipe` lives in a fresh directory per test session (subprocesses
# inherit it), so that no test reads an entry an older version of the code wrote.
os.environ["WIPE_BOOTSTRAP_CACHE"] = tempfile.mkdtemp(prefix="wipe-bootstrap-test-cache-")
# One BLAS thread, as the CLI runs (cli.py): small arrays, and the second core is busy.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
# Started as a background job, pytest inherits an ignored SIGINT, and so would every CLI
# process a test interrupts; a handled one is reset to the default in each child.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def run_process(args: list[str], cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the CLI as its own process (what a user sees, tracebacks included)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=timeout
    )


def stage_keys(run: Path) -> list[tuple]:
    """(object, iteration, stage) of every stage a run logged, in the order they were logged."""
    with sqlite3.connect(run / "log.sqlite") as db:
        return db.execute("SELECT object, iteration, stage FROM stages ORDER BY seq").fetchall()


@pytest.fixture
def run(capsys, monkeypatch):
    """Run the CLI in this process (fast); returns a CompletedProcess-like result."""
    sys.path.insert(0, str(ROOT))
    import cli

    def invoke(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
        monkeypatch.chdir(cwd)
        capsys.readouterr()
        code = 0
        try:
            cli.main(args)
        except SystemExit as exit_:
            code = int(exit_.code or 0)
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(args, code, out, err)

    return invoke


def press_tcp(world, depth_m: float, tare: bool = False) -> None:
    """Lower the TCP from 3 cm above the table to ``depth_m`` below its top at the wiping centre, then settle 1 s.

    ``tare`` zeroes the wrist sensor in free air first.
    """
    import numpy as np

    top = world.config.table_top_z_m
    target = np.array([*world.config.wipe_centre_xy_m, top + 0.03])
    world.place_tcp(target)
    world.settle(0.3)
    if tare:
        world.tare_force_sensor()
    for z in np.linspace(top + 0.03, top - depth_m, 80):
        target[2] = z
        world.set_tcp_target(target)
        world.step(wipe=False)
    world.settle(1.0)
