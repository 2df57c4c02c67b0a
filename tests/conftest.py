"""Fixtures shared by the test modules."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# The grounding cache of `wipe` lives in a fresh directory per test session (subprocesses
# inherit it), so that no test reads an entry an older version of the code wrote.
os.environ["WIPE_BOOTSTRAP_CACHE"] = tempfile.mkdtemp(prefix="wipe-bootstrap-test-cache-")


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
