"""The learned policy on 3D targets nobody tuned it on: seeded random targets in place of a run's untrained ones.

Writes ``--count`` random targets as target files into a temporary folder: the profiles
frustum, dome and prism3 (the triangle) in turn, a third of the targets each; the bottom
width 170-300 mm and the height 90-145 mm (Table III spans 165-300 and 94-142); a
frustum's top 45-95 % of its bottom, a dome's foot 40-65 % (both at least the pad's
60 mm); the depth 160-200 mm; friction 0.4, as the shipped targets.  A size the arm cannot
wipe at the corners of the runs' placement jitter (the check `mtrnn run` makes) is drawn
again for that profile, and the redraws are counted.  Then every run's kept models and
both baselines meet them, as ``bootstrap mtrnn evaluate --run R --untrained DIR`` does
(the training targets as well, unless ``--skip-training``),
and the script prints the targets, the evaluation (per method and target, the paired
differences), and per profile the share of the random targets' sides each method wiped,
pooled over the runs.

The draw depends on ``--seed`` alone, never on the runs: pick it before looking at any
result, and report every target it gives.

    python bench/mtrnn_random.py --run runs/m2 [--run runs/m3 ...] [--count 12] [--seed 1] [--trials 3]
                                 [--jitter-mm MM] [--targets DIR] [--skip-training]
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.errors import BadInput  # noqa: E402
from bootstrap.learned.keys import EXP2_METHODS  # noqa: E402
from bootstrap.learned.results import mean_rate  # noqa: E402
from bootstrap.learned.run import prepare_evaluation  # noqa: E402
from bootstrap.learned.teacher import check_reachable  # noqa: E402
from bootstrap.report.mtrnn_report import evaluation_text  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.sim.target_scene import TargetSceneConfig  # noqa: E402
from bootstrap.targets import DEFAULT_TARGETS_DIR, PROFILES, load_target, load_targets  # noqa: E402

DRAWS_PER_TARGET = 50


def random_target(rng: random.Random, name: str, profile: str) -> str:
    """One target file's text: a random size of ``profile`` (role untrained, friction 0.4)."""
    bottom = rng.uniform(170.0, 300.0)
    lines = [f'name = "{name.replace("_", " ")}"', f'profile = "{profile}"', 'role = "untrained"', f"bottom_width_mm = {bottom:.1f}"]
    if profile != "prism3":
        low, high = (0.45, 0.95) if profile == "frustum" else (0.40, 0.65)
        lines.append(f"upper_width_mm = {max(60.0, bottom * rng.uniform(low, high)):.1f}")
    lines += [f"height_mm = {rng.uniform(90.0, 145.0):.1f}", f"depth_mm = {rng.uniform(160.0, 200.0):.1f}", "friction = 0.4"]
    return "\n".join(lines) + "\n"


def draw_targets(folder: Path, count: int, seed: int, jitter_m: float) -> dict[str, int]:
    """Write ``count`` reachable random targets ``random_00.toml`` ... into ``folder``; the sizes redrawn per profile.

    The profiles take turns (frustum, dome, prism3, frustum, ...), so that every profile
    has a third of the targets; an out-of-reach size redraws the size alone.
    """
    rng = random.Random(seed)
    config = TargetSceneConfig()
    redrawn = dict.fromkeys(PROFILES, 0)
    for index in range(count):
        path = folder / f"random_{index:02d}.toml"
        profile = PROFILES[index % len(PROFILES)]
        for _ in range(DRAWS_PER_TARGET):
            path.write_text(random_target(rng, path.stem, profile))
            spec = load_target(path)
            try:
                check_reachable({spec.id: spec}, config, jitter_m)
                break
            except BadInput:
                redrawn[profile] += 1
        else:
            raise SystemExit(f"no reachable {profile} in {DRAWS_PER_TARGET} draws for {path.name}")
    return redrawn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", action="append", required=True, help="a paper-3 run with trained models (several: pooled)")
    parser.add_argument("--count", type=int, default=12)
    parser.add_argument("--seed", type=int, default=1, help="the targets' draw")
    parser.add_argument("--trials", type=int, default=3, help="trials per target (training and random)")
    parser.add_argument("--jitter-mm", type=float, default=None, help="placements (default: the runs' own)")
    parser.add_argument("--targets", type=Path, default=DEFAULT_TARGETS_DIR, help="the target directory the runs were made with")
    parser.add_argument("--skip-training", action="store_true", help="meet the random targets alone, without the training targets' trials")
    args = parser.parse_args()

    targets = load_targets(args.targets)
    logs = [RunLog.read(run) for run in args.run]
    try:
        run_jitter_m = float(logs[0].config.parameters["preset"]["jitter_m"])
        jitter_m = run_jitter_m if args.jitter_mm is None else args.jitter_mm / 1000.0
        with tempfile.TemporaryDirectory(prefix="mtrnn-random-") as tmp:
            folder = Path(tmp)
            redrawn = draw_targets(folder, args.count, args.seed, jitter_m)
            novel = {path.stem: load_target(path) for path in sorted(folder.glob("*.toml"))}
            print(f"{args.count} random targets (seed {args.seed}), role untrained, friction 0.4; sizes out of the arm's "
                  "reach drawn again: " + ", ".join(f"{profile} {n}" for profile, n in redrawn.items()))
            for key, spec in novel.items():
                upper = "-" if spec.upper_width_mm is None else f"{spec.upper_width_mm:.0f}"
                print(f"  {key}: {spec.profile} {spec.bottom_width_mm:.0f}/{upper}/{spec.height_mm:.0f} mm, depth {spec.depth_mm:.0f} mm")
            evaluations = [prepare_evaluation(
                log, targets, jitter_m, args.trials, EXP2_METHODS, novel, "untrained" if args.skip_training else None,
            ) for log in logs]
            results = []
            for index, evaluation in enumerate(evaluations, start=1):
                results.append(evaluation())
                print(f"run {index}/{len(evaluations)} done: {results[-1]['run']}", file=sys.stderr, flush=True)
        print()
        print(evaluation_text(results, "markdown"))
        print()
        print("Per profile, % of the random targets' sides wiped (each target's sides, then the runs' mean):")
        for profile in PROFILES:
            ids = [key for key, spec in novel.items() if spec.profile == profile]
            if not ids:
                continue
            rates = {
                method: sum(mean_rate(r for t in ids for r in result["success"][method][t].values()) for result in results) / len(results)
                for method in EXP2_METHODS
            }
            print(f"  {profile} ({len(ids)} targets): " + ", ".join(f"{method} {rate:.1f}" for method, rate in rates.items()))
    finally:
        for log in logs:
            log.close()


if __name__ == "__main__":
    main()
