"""Benchmark of paper 3's run: `bootstrap mtrnn run` per stage and its peak memory, and why the MTRNNs train batched.

Part 1 runs a whole `mtrnn run` in this process on a fresh folder (``--preset paper`` by
default; ``quick`` for a look) and prints each stage's wall time from the run log, the
run's wall time and the process's peak memory. The targets (issue 13) are <= 30 min and
<= 4 GiB.

Part 2 is the baseline, measured in the same process right after: one BPTT iteration
(eq. 4 over the preset's 32 sequences of 108 steps, backward, Adam step) of the paper
preset's 9 MTRNNs (3 input sets x 3 restarts) batched in one computation, against the
same 9 trained one at a time, and the batched iteration on two torch threads. It also
times one CAE iteration (batch 32) on one torch thread against two. Medians over ``--repeats`` iterations. Skip part 1 with
``--no-run``.

    python bench/mtrnn.py [--preset paper|quick] [--seed 0] [--repeats 15] [--no-run]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from bootstrap.learned.cae import CAE  # noqa: E402
from bootstrap.learned.keys import INPUT_SETS  # noqa: E402
from bootstrap.learned.mtrnn import IO, MTRNN, io_mask  # noqa: E402
from bootstrap.learned.run import PRESETS, TORCH_THREADS, run_mtrnn, training_ids  # noqa: E402
from bootstrap.learned.results import stage_times  # noqa: E402
from bootstrap.learned.teacher import STEPS  # noqa: E402
from bootstrap.learned.training import CAE_BATCH, deterministic  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.targets import load_targets  # noqa: E402


def whole_run(preset: str, seed: int) -> None:
    """Part 1: the run, its stages' times and the peak memory."""
    targets = load_targets()
    with tempfile.TemporaryDirectory(prefix="bench-mtrnn-") as tmp:
        run = Path(tmp) / "run"
        started = time.perf_counter()
        run_mtrnn(run, targets, seed, preset)
        wall = time.perf_counter() - started
        with RunLog.read(run) as log:
            stages = stage_times(log)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"mtrnn run, preset {preset}, seed {seed}")
    for kind, seconds in stages.items():
        print(f"  {kind:<14} {seconds:7.1f} s")
    print(f"wall time        {wall:7.1f} s   (target <= 1800 s for the paper preset)")
    print(f"peak memory      {peak_mib:7.0f} MiB (target <= 4096)")


def _iteration_s(model: MTRNN, batch: torch.Tensor, repeats: int, settle_steps: int) -> float:
    """Median wall time (s) of one training iteration of ``model`` on ``batch`` (M, B, T, 34)."""
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-3)
    times = []
    for _ in range(repeats + 1):  # the first is a warm-up
        started = time.perf_counter()
        optimiser.zero_grad()
        model.loss(batch, settle_steps=settle_steps).sum().backward()
        optimiser.step()
        times.append(time.perf_counter() - started)
    return statistics.median(times[1:])


def batched_against_one_at_a_time(repeats: int) -> None:
    """Part 2: the MTRNN iteration batched and one model at a time, and the CAE on 1 and 2 threads."""
    paper = PRESETS["paper"]
    sequences = paper.demos_per_target * len(training_ids(load_targets()))
    deterministic(TORCH_THREADS)
    rng = np.random.default_rng(0)
    data = torch.from_numpy(rng.uniform(-0.9, 0.9, (sequences, STEPS, IO)).astype(np.float32))
    masks = np.tile([io_mask(INPUT_SETS[name]) for name in INPUT_SETS], (paper.restarts, 1))
    generator = torch.Generator().manual_seed(0)
    models = len(masks)
    batched = _iteration_s(MTRNN(masks, generator), data.expand(models, -1, -1, -1).contiguous(), repeats, paper.settle_steps)
    single = sum(
        _iteration_s(MTRNN(masks[m : m + 1], generator), data.unsqueeze(0), repeats, paper.settle_steps) for m in range(models)
    )
    print(f"MTRNN iteration, {models} models, {sequences} sequences x {STEPS} steps, {TORCH_THREADS} torch thread (median of {repeats})")
    print(f"  batched in one computation  {batched * 1000:7.0f} ms")
    print(f"  one model at a time (sum)   {single * 1000:7.0f} ms   ({single / batched:.2f}x the batched)")
    print(f"  {paper.mtrnn_iterations} iterations: {batched * paper.mtrnn_iterations:.0f} s batched, {single * paper.mtrnn_iterations:.0f} s one at a time")
    torch.set_num_threads(2)
    two = _iteration_s(MTRNN(masks, generator), data.expand(models, -1, -1, -1).contiguous(), repeats, paper.settle_steps)
    torch.set_num_threads(TORCH_THREADS)
    print(f"  batched on 2 torch threads  {two * 1000:7.0f} ms   ({two / batched:.2f}x the batched on {TORCH_THREADS})")

    frames = torch.from_numpy(rng.uniform(0, 1, (CAE_BATCH, 3, 96, 128)).astype(np.float32))
    cae = CAE()
    optimiser = torch.optim.Adam(cae.parameters(), lr=1e-3)
    per_threads = {}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        times = []
        for _ in range(repeats + 1):
            started = time.perf_counter()
            optimiser.zero_grad()
            ((cae(frames) - frames) ** 2).mean().backward()
            optimiser.step()
            times.append(time.perf_counter() - started)
        per_threads[threads] = statistics.median(times[1:])
    torch.set_num_threads(TORCH_THREADS)
    print(f"CAE iteration, batch {CAE_BATCH} (median of {repeats})")
    print(f"  1 torch thread   {per_threads[1] * 1000:7.0f} ms")
    print(f"  2 torch threads  {per_threads[2] * 1000:7.0f} ms   ({per_threads[2] / per_threads[1]:.2f}x the one thread)")


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: must be a positive integer")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper", choices=sorted(PRESETS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=_positive, default=15, help="iterations timed per case (a warm-up comes first)")
    parser.add_argument("--no-run", action="store_true", help="only part 2")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (the thread timings mean something only on an idle machine)")
    if not args.no_run:
        whole_run(args.preset, args.seed)
    print(f"load average {os.getloadavg()[0]:.2f} before the iterations")
    batched_against_one_at_a_time(args.repeats)


if __name__ == "__main__":
    main()
