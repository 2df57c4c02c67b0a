"""Benchmark of the DMP integrator's step, what the wiping controller runs every control step.

Prints the CPU time of one `DMPIntegrator.step` (microseconds) over runs of the transient
and six periods at the control rate (60 Hz, two internal substeps per step), for the
x, y DMP of the shipped demonstration with a z system added as the surface adaptation
does, split into the transient part (both basis families) and the periodic part (the
periodic family alone).  The figure is the mean step of each part, the median over
``--repeats`` runs; the first step (the step size's matrix exponential) is left out.
CPU time of this thread, not wall time, so that other jobs on a shared machine do not
count.

    python bench/dmp_step.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.primitives import DMPIntegrator, fit_dimension, learn_from_demonstration, load_demonstration  # noqa: E402

CONTROL_DT_S = 1.0 / 60.0


def _mean_step_us(integrator: DMPIntegrator, n_steps: int) -> float:
    """Mean CPU time (us) of the next ``n_steps`` steps."""
    started = time.thread_time()
    for _ in range(n_steps):
        integrator.step(CONTROL_DT_S, 1.0)
    return (time.thread_time() - started) / n_steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    planar = learn_from_demonstration(load_demonstration())
    params = planar.parameters
    t = np.arange(1, int((params.transient_s + 6 * params.period_s) / CONTROL_DT_S) + 1) * CONTROL_DT_S
    learned = fit_dimension(planar, t, 0.03 - 0.004 * (t > params.transient_s), anchor_m=0.03, name="z")
    n_transient = int(np.ceil(params.transient_s / CONTROL_DT_S))
    transient_us, periodic_us = [], []
    for _ in range(args.repeats):
        integrator = DMPIntegrator(learned)
        integrator.step(CONTROL_DT_S, 1.0)
        transient_us.append(_mean_step_us(integrator, n_transient - 1))
        periodic_us.append(_mean_step_us(integrator, t.size - n_transient))
    print(f"DMP step at {1 / CONTROL_DT_S:.0f} Hz, {learned.n_dims} dimensions, {args.repeats} runs of {t.size} steps")
    print(f"transient part  {statistics.median(transient_us):6.1f} us per step (CPU)")
    print(f"periodic part   {statistics.median(periodic_us):6.1f} us per step (CPU)")


if __name__ == "__main__":
    main()
