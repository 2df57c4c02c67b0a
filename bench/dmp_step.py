"""Benchmark of the DMP integrator's step, what the wiping controller runs every control step.

Prints the wall time of one `DMPIntegrator.step` (microseconds) over runs of the
transient and six periods at the control rate (60 Hz, two internal substeps per step),
for the x, y DMP of the shipped demonstration with a z system added as the surface
adaptation does, split into the transient part (both basis families) and the periodic
part (the periodic family alone).  The figure is the mean step over windows of 16
consecutive steps (the integrator evaluates the forcing term ahead once per 16 steps at
this rate, so every window holds one such evaluation), the median over all windows of
``--repeats`` runs, which keeps a step preempted by another process out.

    python bench/dmp_step.py [--repeats 7]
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
WINDOW_STEPS = 16


def _window_means(per_step_us: np.ndarray) -> list[float]:
    """Mean step of each whole window of `WINDOW_STEPS` consecutive steps (us)."""
    n = per_step_us.size // WINDOW_STEPS * WINDOW_STEPS
    return per_step_us[:n].reshape(-1, WINDOW_STEPS).mean(axis=1).tolist()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    planar = learn_from_demonstration(load_demonstration())
    params = planar.parameters
    t = np.arange(1, int((params.transient_s + 6 * params.period_s) / CONTROL_DT_S) + 1) * CONTROL_DT_S
    learned = fit_dimension(planar, t, 0.03 - 0.004 * (t > params.transient_s), anchor_m=0.03, name="z")
    n_transient = int(np.ceil(params.transient_s / CONTROL_DT_S))
    transient_us, periodic_us = [], []
    for _ in range(args.repeats):
        integrator = DMPIntegrator(learned)
        stamps = np.empty(t.size + 1)
        stamps[0] = time.perf_counter()
        for k in range(t.size):
            integrator.step(CONTROL_DT_S, 1.0)
            stamps[k + 1] = time.perf_counter()
        per_step = np.diff(stamps) * 1e6
        transient_us.extend(_window_means(per_step[:n_transient]))
        periodic_us.extend(_window_means(per_step[n_transient:]))
    print(f"DMP step at {1 / CONTROL_DT_S:.0f} Hz, {learned.n_dims} dimensions, {args.repeats} repeats of {t.size} steps")
    print(f"transient part  {statistics.median(transient_us):6.1f} us per step")
    print(f"periodic part   {statistics.median(periodic_us):6.1f} us per step")


if __name__ == "__main__":
    main()
