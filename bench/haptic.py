"""Benchmark of the haptic particle estimator (`bootstrap.haptic.estimate_effect`).

Prints, per task and record length, the estimator's throughput in telemetry samples per
second with 10,000 particles, as medians over ``--repeats`` runs, and two baselines
measured in the same run, interleaved with it (these machines are noisy):

* ``label``: the same call with no particles, i.e. the fixed cost of eqs. (3)-(5):
  validity, normalized force, RANSAC plane, sample labels, the Bernoulli draws;
* ``naive``: the textbook loop, every acting sample tested against every particle with
  `points_in_footprint` (and pushed in time order for collect and skim), on the
  shortest record only (it is slow).

The telemetry is synthetic and shaped like this project's: 60 Hz, a Lissajous wiping
pattern over a 0.2 x 0.2 m patch, 25 N with noise and a slower stretch at 12 N, and a
push that lifts the tool 3 cm for 1.5 s every 20 s; 10,000 particles uniform over the
patch.  The tool is the reference sponge's 90 x 60 mm box (yaw 0.3 rad), and for
absorb also a 70 mm disk and a 110/45 mm annulus (a tube).

Target (issue): >= 100k samples/s; absorb, which every wiping trial runs, must reach it.

    python bench/haptic.py [--repeats 7] [--lengths 1800 18000] [--particles 10000] [--clock wall|cpu]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.haptic import PAPER_SPONGE, HapticRecord, ParticleSet, Task, estimate_effect  # noqa: E402
from bootstrap.haptic.effects import centred, exit_distance, motion_directions  # noqa: E402
from bootstrap.haptic.particles import points_in_region  # noqa: E402
from bootstrap.geometry import Footprint, points_in_footprint  # noqa: E402

PATCH = (0.2, -0.1, 0.4, 0.1)
TABLE_Z = 0.75
RATE_HZ = 60.0
TOOLS = {
    "box": Footprint("box", (0.0, 0.0), 0.3, half_x_m=0.045, half_y_m=0.03),
    "disk": Footprint("disk", (0.0, 0.0), 0.0, radius_m=0.035),
    "annulus": Footprint("annulus", (0.0, 0.0), 0.0, radius_m=0.055, inner_radius_m=0.0225),
}
CASES = [
    (Task.ABSORB, "box", False), (Task.ABSORB, "disk", False), (Task.ABSORB, "annulus", False),
    (Task.ABSORB, "box", True), (Task.ABSORB, "disk", True), (Task.ABSORB, "annulus", True),
    (Task.COLLECT, "box", False), (Task.SKIM, "box", False),
]
"""(task, tool, per grain): per grain is the mode the wiping trials' haptic sensor runs."""


def synthetic_record(n: int, seed: int = 0) -> HapticRecord:
    """Wiping telemetry (see the module docstring), n samples at 60 Hz."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE_HZ
    x = 0.3 + 0.085 * np.sin(2 * np.pi * t / 3.1)
    y = 0.085 * np.sin(2 * np.pi * t / 7.3 + 0.4)
    z = TABLE_Z + rng.normal(0.0, 0.0005, n)
    normal = 25.0 + rng.normal(0.0, 1.5, n)
    normal[(t % 11.0) > 9.0] = 12.0 + rng.normal(0.0, 1.0, np.count_nonzero((t % 11.0) > 9.0))
    pushed = (t % 20.0) > 18.5
    z[pushed] += 0.03
    force = np.column_stack([rng.normal(0.0, 0.5, n), rng.normal(0.0, 0.5, n), -normal])
    return HapticRecord(t, np.column_stack([x, y, z]), force)


def naive(record: HapticRecord, particles: ParticleSet, tool: Footprint, task: Task, acted: np.ndarray) -> None:
    """The textbook loop over the samples that acted: every particle tested at every one."""
    positions, active = particles.positions.copy(), particles.active.copy()
    xy = record.tcp_m[:, :2]
    directions = motion_directions(xy, record.valid)
    local = centred(tool)
    for i in np.flatnonzero(acted):
        cx, cy = xy[i]
        placed = Footprint(tool.kind, (cx, cy), tool.yaw_rad, tool.half_x_m, tool.half_y_m, tool.radius_m, tool.inner_radius_m)
        under = np.flatnonzero(points_in_footprint(placed, positions[:, 0], positions[:, 1]) & active)
        if task is Task.ABSORB:
            active[under] = False
            continue
        ux, uy = directions[i]
        if ux == 0.0 and uy == 0.0:
            continue
        step = exit_distance(local, positions[under, 0] - cx, positions[under, 1] - cy, ux, uy)
        positions[under] += step[:, None] * directions[i]
        if task is Task.SKIM:
            active[under] = points_in_region(positions[under], PATCH)


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def timed(call, clock) -> float:
    start = clock()
    call()
    return clock() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--lengths", type=int, nargs="+", default=[1800, 18000], help="telemetry samples per record")
    parser.add_argument("--particles", type=int, default=10_000)
    parser.add_argument(
        "--clock", choices=sorted(CLOCKS), default="wall",
        help="wall time, or this process's CPU time (steadier when other jobs share the cores)",
    )
    args = parser.parse_args()
    clock = CLOCKS[args.clock]

    particles = ParticleSet.uniform_box(np.random.default_rng(1), args.particles, PATCH)
    nothing = ParticleSet(np.empty((0, 2)), np.empty(0, dtype=bool))
    shortest = min(args.lengths)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"haptic estimator, {args.particles} particles, median of {args.repeats} runs, {args.clock} clock "
        f"(samples/s; 60 Hz records; load average {load:.1f} on {os.cpu_count()} cores)"
    )
    print(f"{'task':8} {'mode':6} {'tool':8} {'samples':>8} {'acted':>6} {'estimator':>11} {'label':>11} {'naive':>11} {'x naive':>8} {'target':>7}")
    for length in sorted(args.lengths):
        record = synthetic_record(length)
        for task, tool_name, per_grain in CASES:
            tool = TOOLS[tool_name]
            run = lambda p: estimate_effect(  # noqa: E731
                record, p, tool, task, PAPER_SPONGE, np.random.default_rng(7), surface_region=PATCH, per_grain=per_grain
            )
            acted = run(particles).acted
            full, label, slow = [], [], []
            for _ in range(args.repeats):
                full.append(timed(lambda: run(particles), clock))
                label.append(timed(lambda: run(nothing), clock))
                if length == shortest and not per_grain:
                    slow.append(timed(lambda: naive(record, particles, tool, task, acted), clock))
            rate = length / statistics.median(full)
            label_rate = length / statistics.median(label)
            naive_text, ratio_text = "-", "-"
            if slow:
                naive_rate = length / statistics.median(slow)
                naive_text, ratio_text = f"{naive_rate:,.0f}", f"{rate / naive_rate:.1f}"
            verdict = "ok" if rate >= 100_000 else "short"
            print(
                f"{task.value:8} {'grain' if per_grain else 'sample':6} {tool_name:8} {length:8d} {int(acted.sum()):6d} {rate:11,.0f} {label_rate:11,.0f} "
                f"{naive_text:>11} {ratio_text:>8} {verdict:>7}"
            )


if __name__ == "__main__":
    main()
