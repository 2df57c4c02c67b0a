"""Startup of the commands a user types and waits for: help, the table of a finished run, a bad option.

Each command runs as a process ``--repeats`` times, interleaved with a bare interpreter
start (``python -c pass``) measured in the same run as the baseline; medians.  Target
(issue 14): <= 1 s each.

    python bench/startup.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    cli = [sys.executable, str(ROOT / "cli.py")]
    run = Path(tempfile.mkdtemp(prefix="bench-startup-")) / "run"
    subprocess.run([*cli, "campaign", "--run", str(run), "--objects", "sponge_s", "--json"], check=True, capture_output=True)
    commands = {
        "python -c pass (baseline)": [sys.executable, "-c", "pass"],
        "bootstrap --help": [*cli, "--help"],
        "bootstrap table --run DIR": [*cli, "table", "--run", str(run)],
        "bootstrap wipe sponge_s --periods 0": [*cli, "wipe", "sponge_s", "--periods", "0"],
        "bootstrap campaign --sensor sonar": [*cli, "campaign", "--run", str(run.parent / "new"), "--sensor", "sonar"],
    }
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.repeats):
        for name, command in commands.items():
            started = time.perf_counter()
            subprocess.run(command, capture_output=True, env=os.environ)
            times[name].append(time.perf_counter() - started)
    base = statistics.median(times["python -c pass (baseline)"])
    print(f"{args.repeats} repeats each, medians (target <= 1 s each):")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:38s} {median:5.2f} s   ({median / base:4.1f}x a bare interpreter start)")


if __name__ == "__main__":
    main()
