"""What the kept models do with touch and image in the loop: the same trial with one sense taken away part-way.

A diagnostic, not a remedy (docs/decisions.md, "What the full model does with touch").
For every run, its kept image + tactile + joint model and, as a control that has only
touch to go by, its tactile + joint model wipe every target (training and untrained) at
``--trials`` placements of a key no experiment uses (``senses1``), three ways:

* ``sensed``: as in experiments 1 and 2;
* ``no touch``: from step ``--from`` on, the tactile reading the model gets is zeros (the
  arm and the target are untouched: only what the model is told changes);
* ``frozen image``: from step ``--from`` on, the model gets step ``--from``'s camera frame.

Step 30 (6 s) is the default because the teacher's demonstrations touch the target by
then.  Per model and condition the script prints the share of sides wiped (the wipe rule
on what really touched), and the pad's path against the ``sensed`` trial: over the steps
from ``--from`` on, the median distance between the two paths' face centres in the
target's x-z plane (mm), its median over the trials and its largest.  A model that acts
on a sense leaves another path when it loses it.  Then, per model and targets, each
condition minus ``sensed`` per run (points of % sides wiped) and over the runs their mean
and 95 % Student's t interval (`bootstrap.intervals.mean_interval`).

    python bench/mtrnn_senses.py --run runs/m8 [--run runs/m9 ...] [--trials 3] [--from 30] [--targets DIR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from bootstrap.intervals import mean_interval  # noqa: E402
from bootstrap.learned.episode import SAMPLES_PER_STEP, run_episode  # noqa: E402
from bootstrap.learned.keys import MODELS  # noqa: E402
from bootstrap.learned.policy import MTRNNPolicy  # noqa: E402
from bootstrap.learned.run import TORCH_THREADS, MtrnnRun, Preset, check_run_targets, training_ids, untrained_ids  # noqa: E402
from bootstrap.learned.teacher import STEPS, home_pose, placement_jitter  # noqa: E402
from bootstrap.learned.training import deterministic  # noqa: E402
from bootstrap.learned.wipe_rule import side_coverage, side_success  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.sim.target_scene import TargetScene  # noqa: E402
from bootstrap.targets import DEFAULT_TARGETS_DIR, load_targets  # noqa: E402

MODELS_SEEN = ("image_tactile_joint", "tactile_joint")
CONDITIONS = ("sensed", "no touch", "frozen image")
KEY = "senses1"


class Deprived:
    """A commander that passes the policy zeros for touch, or a frozen frame, from step ``start`` on."""

    def __init__(self, policy: MTRNNPolicy, condition: str, start: int) -> None:
        self.policy, self.condition, self.start = policy, condition, start
        self.frozen: np.ndarray | None = None

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray:
        if t >= self.start and self.condition == "no touch":
            tactile = np.zeros_like(tactile)
        if t >= self.start and self.condition == "frozen image":
            if self.frozen is None:
                self.frozen = image.copy()
            image = self.frozen
        return self.policy(t, joints, tactile, image)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, action="append", required=True, help="a finished paper-3 run (repeat for more)")
    parser.add_argument("--trials", type=int, default=3, help="placements per target")
    parser.add_argument("--from", dest="start", type=int, default=30, help="the step (0.2 s) from which the sense is taken away")
    parser.add_argument("--targets", type=Path, default=DEFAULT_TARGETS_DIR, help="the target directory the runs were made with")
    args = parser.parse_args()
    if args.trials < 1 or not 1 <= args.start < STEPS:
        raise SystemExit(f"--trials must be >= 1 and --from 1-{STEPS - 1}")
    targets = load_targets(args.targets)
    deterministic(TORCH_THREADS)
    sets = {"training": training_ids(targets), "untrained": untrained_ids(targets)}
    wiped = {(m, c, s): [] for m in MODELS_SEEN for c in CONDITIONS for s in sets}
    per_run: dict[tuple[str, str, str], list[float]] = {key: [] for key in wiped}  # each run's share, in points
    moved = {(m, c, s): [] for m in MODELS_SEEN for c in CONDITIONS[1:] for s in sets}
    for run_dir in args.run:
        log = RunLog.read(run_dir)
        try:
            check_run_targets(log, targets)
            if not log.has_stage(MODELS, 1, "mtrnn"):
                raise SystemExit(f"--run {run_dir}: its MTRNNs are not trained yet")
            chosen = Preset(**log.config.parameters["preset"])
            run = MtrnnRun(log, targets, chosen)
            cae, models, scalers = run.models()
            names = list(log.get_stage(MODELS, 1, "mtrnn")["input_sets"])
            for model_name in MODELS_SEEN:
                one = models.subset([names.index(model_name)])
                for set_name, ids in sets.items():
                    start = {c: len(wiped[model_name, c, set_name]) for c in CONDITIONS}
                    for target in ids:
                        for k in range(1, args.trials + 1):
                            offset = placement_jitter(np.random.default_rng(log.stage_seed(target, k, f"{KEY}_placement")), chosen.jitter_m)
                            paths = {}
                            for condition in CONDITIONS:
                                rng = np.random.default_rng(log.stage_seed(target, k, f"{KEY}_trial"))
                                with TargetScene(targets[target], run.scene, rng, offset) as scene:
                                    commander = Deprived(MTRNNPolicy(cae, one, scalers, chosen.settle_steps), condition, args.start)
                                    episode = run_episode(scene, home_pose(scene), commander, keep_images=False)
                                coverage = side_coverage(targets[target].profile_path, episode.sample_force, episode.sample_tcp_xz, episode.sample_normal_xz)
                                wiped[model_name, condition, set_name] += [v for v in side_success(coverage).values() if v is not None]
                                paths[condition] = episode.sample_tcp_xz[args.start * SAMPLES_PER_STEP:]
                            for condition in CONDITIONS[1:]:
                                gap_mm = 1000.0 * np.linalg.norm(paths[condition] - paths["sensed"], axis=1)
                                moved[model_name, condition, set_name].append(float(np.median(gap_mm)))
                    for condition in CONDITIONS:
                        per_run[model_name, condition, set_name].append(
                            100.0 * float(np.mean(wiped[model_name, condition, set_name][start[condition]:])))
            print(f"{run_dir}: seed {log.config.seed} done", flush=True)
        finally:
            log.close()
    print(f"\n{len(args.run)} runs x {args.trials} placements per target; senses taken away from step {args.start}")
    print(f"{'model':<22}{'targets':<11}{'condition':<14}{'sides wiped':>12}{'path moved, median (mm)':>26}{'largest':>9}")
    for model_name in MODELS_SEEN:
        for set_name in sets:
            for condition in CONDITIONS:
                rate = 100.0 * float(np.mean(wiped[model_name, condition, set_name]))
                shift = moved.get((model_name, condition, set_name))
                shown = f"{np.median(shift):>26.1f}{max(shift):>9.1f}" if shift else f"{'-':>26}{'-':>9}"
                print(f"{model_name:<22}{set_name:<11}{condition:<14}{rate:>11.1f}%{shown}")
    print("\nminus sensed, per run and over the runs: mean [95 % t] (points of % sides wiped)")
    for model_name in MODELS_SEEN:
        for set_name in sets:
            for condition in CONDITIONS[1:]:
                diffs = [a - b for a, b in zip(per_run[model_name, condition, set_name], per_run[model_name, "sensed", set_name])]
                mean, _, low, high = mean_interval(diffs)
                runs = " ".join(f"{d:+.1f}" for d in diffs)
                print(f"{model_name:<22}{set_name:<11}{condition:<14}{runs}   {mean:+.1f} [{low:+.1f}, {high:+.1f}]")


if __name__ == "__main__":
    main()
