"""Accuracy of the camera's dirt level against the ground truth, per object and period.

Runs `bootstrap wipe OBJECT --camera` (`bootstrap.experiments.wipe.run_wipe`, seed 0, the
default table) for every catalog object and prints, per period, |dirt_camera -
dirt_truth| (the truth is the fraction of the dirt box's cells visibly dirty at the
end of the period), the largest error per object, and the camera's cost (frames,
wall time of the trial).  The issue's target is an error <= 0.05 at every period.

    python bench/camera_accuracy.py [--objects a,b,...] [--seed 0] [--surface wood|glass]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import TABLE_I_ORDER, load_catalog  # noqa: E402
from bootstrap.experiments.wipe import WipeOptions, run_wipe  # noqa: E402

TARGET = 0.05


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default=",".join(TABLE_I_ORDER))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--surface", default="wood")
    args = parser.parse_args()
    catalog = load_catalog()
    worst: dict[str, float] = {}
    frames, walls, errors = [], [], []
    print(f"|dirt_camera - dirt_truth| per period, seed {args.seed}, {args.surface} table (target <= {TARGET})")
    for object_id in args.objects.split(","):
        started = time.perf_counter()
        result = run_wipe(catalog[object_id], catalog, WipeOptions(camera=True, seed=args.seed, surface=args.surface))
        walls.append(time.perf_counter() - started)
        row = result.to_dict()
        period_errors = [
            float("nan") if camera is None else abs(camera - truth)
            for camera, truth in zip(row["dirt_camera_per_period"], row["dirt_truth_per_period"])
        ]
        errors.extend(period_errors)
        worst[object_id] = max(period_errors)
        frames.append(row["camera_frames"])
        cells = " ".join(f"{e:.3f}" for e in period_errors)
        start_error = abs(row["dirt_camera_start"] - row["dirt_truth_start"])
        print(
            f"{object_id:17s} max {worst[object_id]:.3f} {'ok ' if worst[object_id] <= TARGET else 'BAD'} | "
            f"start {start_error:.3f} | periods {cells} | truth end {row['dirt_truth']:.3f} camera end "
            f"{row['dirt_camera']:.3f} | {row['camera_frames']} frames, {walls[-1]:.1f} s"
        )
    bad = [o for o, e in worst.items() if not e <= TARGET]
    print(
        f"worst {max(worst.values()):.3f} ({max(worst, key=worst.get)}), median period error "
        f"{statistics.median(errors):.3f}, periods over {TARGET}: "
        f"{sum(not e <= TARGET for e in errors)} of {len(errors)}, objects over: {len(bad)} of {len(worst)}"
    )
    print(
        f"camera frames per trial: median {statistics.median(frames):.0f}; "
        f"trial wall (grounding + wipe) median {statistics.median(walls):.1f} s"
    )


if __name__ == "__main__":
    main()
