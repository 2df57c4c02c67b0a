"""Benchmark of the physical haptic scenarios (`bootstrap haptic TASK --push N`).

Runs absorb, collect and skim with sponge_s, with 2 pushes and without, for each seed,
and prints every run's JSON figures (the keys of `bootstrap haptic --json`), then a
summary per task and push count: the largest |estimate - truth| before and after
recovery, the lowest disturbed precision/recall, the largest share left after recovery,
and the wall time.

Targets (issue): collect --push 2 finds disturbed samples with precision >= 0.9 and
recall >= 0.8, ends with >= 90 % of the chippings in the goal, estimate within 0.1 of
the truth; skim and absorb with pushes: estimate within 0.1 of the truth before and
after recovery; a run well under 60 s wall.

    python bench/haptic_tasks.py [--seeds 0,1,2] [--tool sponge_s] [--pushes 2,0]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.experiments.haptic_scenarios import TASKS, HapticOptions, run_haptic_task  # noqa: E402


def _ints(text: str) -> list[int]:
    return [int(part) for part in text.split(",") if part.strip()]


def _worst(values: list[float | None], pick) -> str:
    known = [v for v in values if v is not None]
    return "n/a" if not known else f"{pick(known):.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    parser.add_argument("--tool", default="sponge_s")
    parser.add_argument("--pushes", default="2,0", help="comma-separated push counts (default 2,0)")
    parser.add_argument("--tasks", default=",".join(TASKS))
    args = parser.parse_args()
    spec = load_catalog()[args.tool]
    started = time.perf_counter()
    rows = []
    for task in args.tasks.split(","):
        for pushes in _ints(args.pushes):
            for seed in _ints(args.seeds):
                result = run_haptic_task(spec, HapticOptions(task=task, pushes=pushes, seed=seed))
                row = {"seed": seed, **result.to_dict()}
                rows.append(row)
                print(json.dumps(row), flush=True)
    print()
    print(f"{'task':8s} {'push':>4s} {'runs':>4s} {'|est-truth| motion':>19s} {'|est-truth| recovered':>22s} "
          f"{'min prec':>8s} {'min recall':>10s} {'max left':>8s} {'max wall s':>10s}")
    for task in args.tasks.split(","):
        for pushes in _ints(args.pushes):
            chosen = [r for r in rows if r["task"] == task and r["pushes"] == pushes]
            before = [abs(r["estimated_remaining"] - r["truth_remaining"]) for r in chosen]
            after = [abs(r["after_recovery_estimated"] - r["after_recovery_truth"]) for r in chosen]
            print(
                f"{task:8s} {pushes:4d} {len(chosen):4d} {max(before):19.3f} {max(after):22.3f} "
                f"{_worst([r['disturbed_precision'] for r in chosen], min):>8s} "
                f"{_worst([r['disturbed_recall'] for r in chosen], min):>10s} "
                f"{max(r['after_recovery_truth'] for r in chosen):8.3f} {max(r['wall_s'] for r in chosen):10.1f}"
            )
    print(f"total wall {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
