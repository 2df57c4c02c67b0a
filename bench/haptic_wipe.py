"""The haptic effect sensor against the ground truth on `bootstrap wipe`, for every catalog object.

Runs the same code path as ``bootstrap wipe OBJECT [--camera] --surface S`` (seed 0 by
default, 6 periods from a0 = 1, adaptation on) and prints, per object, the haptic
estimator's final dirt level against the truth and the worst period; with ``--camera``
also the camera's.  Issue 5's target: |dirt_haptic - dirt_truth| <= 0.08 at the end of
every object's wipe, on wood and on glass; on glass the camera's error is large.

The judged seed (0) differs from the calibration seed (1000, `bench/calibrate_haptic.py`).

    python bench/haptic_wipe.py [--surface wood|glass] [--camera] [--seed 0] [--objects a,b]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.errors import BootstrapError  # noqa: E402
from bootstrap.experiments.wipe import WipeOptions, run_wipe  # noqa: E402


def _errors(per_period: list, truth: list) -> tuple[float | None, float | None]:
    pairs = [(r, t) for r, t in zip(per_period, truth) if r is not None]
    if not pairs:
        return None, None
    return abs(pairs[-1][0] - pairs[-1][1]), max(abs(r - t) for r, t in pairs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--surface", default="wood", choices=("wood", "glass"))
    parser.add_argument("--camera", action="store_true", help="also run the head camera and report its error")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--periods", type=int, default=6)
    parser.add_argument("--objects", default=None)
    args = parser.parse_args()
    catalog = load_catalog()
    objects = args.objects.split(",") if args.objects else list(catalog)
    print(f"surface {args.surface}, seed {args.seed}, {args.periods} periods from a0 = 1, adaptation on")
    header = f"{'object':18s} {'truth':>6s} {'haptic':>6s} {'|err|':>6s} {'worst':>6s}"
    if args.camera:
        header += f" {'camera':>7s} {'|err|':>6s} {'worst':>6s}"
    print(header)
    finals, cams = [], []
    for object_id in objects:
        options = WipeOptions(periods=args.periods, seed=args.seed, camera=args.camera, surface=args.surface)
        try:
            data = run_wipe(catalog[object_id], catalog, options).to_dict()
        except BootstrapError as exc:  # e.g. the camera finds no dirt on glass
            print(f"{object_id:18s} failed: {exc}")
            cams.append(float("inf"))
            continue
        truth = data["dirt_truth_per_period"]
        final, worst = _errors(data["dirt_haptic_per_period"], truth)
        finals.append(final)
        line = f"{object_id:18s} {data['dirt_truth']:6.3f} {data['dirt_haptic']:6.3f} {final:6.3f} {worst:6.3f}"
        if args.camera:
            c_final, c_worst = _errors(data["dirt_camera_per_period"], truth)
            cams.append(c_final if c_final is not None else float("inf"))
            shown = "none" if data["dirt_camera"] is None else f"{data['dirt_camera']:.3f}"
            line += f" {shown:>7s} {c_final if c_final is not None else float('nan'):6.3f}"
            line += f" {c_worst if c_worst is not None else float('nan'):6.3f}"
        print(line, flush=True)
    if finals:
        print(f"haptic final |err|: median {statistics.median(finals):.3f}, max {max(finals):.3f} "
              f"(target <= 0.08 for every object); within target: {sum(f <= 0.08 for f in finals)}/{len(finals)}")
    if cams:
        print(f"camera final |err|: median {statistics.median(cams):.3f}, max {max(cams):.3f}")


if __name__ == "__main__":
    main()
