"""How well a run's choice of model carries to the untrained targets: the score of docs/decisions.md's attempts.

Trains ``--restarts`` fresh restarts of the image + tactile + joint MTRNN side by side on a
finished paper-3 run's demonstrations and CAE features, as `bootstrap mtrnn run` trains
them (the run's preset: iterations, learning-rate decay, settling), with the initial
weights drawn from (the run's seed, ``--salt``).  At each of ``--check``'s iterations every
restart drives the arm in the loop on

* the validation placements of the training targets (the run's own selection keys), and
* an untrained holdout: ``--trials`` placements of each untrained target, keys
  ``holdout1_*``, which no experiment and no selection uses.

With ``--recoveries N`` the restarts learn from recoveries as well (an attempt of
docs/decisions.md's, "recoveries on random shapes"): the run's kept image + tactile +
joint model drives the arm on N random targets (``bench/mtrnn_random.py``'s generator,
draw 5000 + the run's seed, each at a placement drawn from the run's jitter); at the first
loss of contact after step `TAKEOVER_AFTER` (a reading of at most 0.1 N after one above
it; with no contact yet, at `TAKEOVER_UNTOUCHED`), else at step `TAKEOVER_LAST`, the
teacher takes over from the measured pose (joint angles blended onto its own plan over
`BLEND_STEPS` steps, then along it). Each recording joins the demonstrations with its loss
masked before the switch, so the model learns the way back, not the drift (as in DAgger).
``--train-feedback F`` feeds touch and image back at F in training instead of eq. (3)'s
0.9 (the joints keep 0.9). With ``--ema D`` every checkpoint scores an exponential moving
average of the weights instead of the weights themselves
(`torch.optim.swa_utils.AveragedModel`, updated every iteration with the decay min(D, (1 +
n) / (10 + n)) after n updates, so that the first iterations' weights fade fast).
With ``--ensemble`` the restarts also drive the arm together after training (an attempt
of docs/decisions.md's, "An ensemble of the restarts"): each restart's checkpoint with the
most validation sides (on a tie the later one) joins `MTRNNPolicy`'s ensemble, which is
scored on the same validation and holdout placements.

It prints each (restart, checkpoint) pair's share of sides wiped on both, then the pair
the run's rule would keep (the most validation sides; on a tie the later checkpoint,
then the lower restart) and its untrained holdout, and the mean untrained holdout over
all pairs.  The run is read, never written.  From session 9 on, docs/decisions.md scores
each attempt to carry the policy to new shapes this way against this baseline: on the
in-sample seeds 0 and 1 with ``--salt 77``, kept pairs 0.83 and 0.83, pair means 0.68 and
0.55; with ``--salt 78`` 0.64 and 0.47, pair means 0.65 and 0.38.

    python bench/mtrnn_holdout.py --run runs/m0 [--salt 77] [--restarts 3] [--trials 3]
                                  [--check 500,1000,1500,2000] [--targets DIR]
                                  [--recoveries 24] [--train-feedback 0.2] [--ema 0.998]
                                  [--ensemble]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from mtrnn_random import draw_targets  # noqa: E402
from torch.optim.swa_utils import AveragedModel  # noqa: E402

from bootstrap.learned.cae import encode  # noqa: E402
from bootstrap.learned.episode import run_episode  # noqa: E402
from bootstrap.learned.keys import FORCE_THRESHOLD_N, INPUT_SETS, MODELS  # noqa: E402
from bootstrap.learned.mtrnn import IO, MODALITY_SLICES, MTRNN, TRAIN_ALPHA, io_mask  # noqa: E402
from bootstrap.learned.policy import MTRNNPolicy  # noqa: E402
from bootstrap.learned.run import TORCH_THREADS, MtrnnRun, Preset, check_run_targets, load_cae, training_ids, untrained_ids  # noqa: E402
from bootstrap.learned.teacher import STEPS, TeachingStyle, home_pose, placement_jitter, plan_joints  # noqa: E402
from bootstrap.learned.training import deterministic, fit_mtrnn, torch_generator  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.sim.target_scene import TargetScene  # noqa: E402
from bootstrap.targets import DEFAULT_TARGETS_DIR, load_target, load_targets  # noqa: E402

FULL = "image_tactile_joint"
TAKEOVER_AFTER = 25
"""The teacher takes over at the first loss of contact after this step..."""
TAKEOVER_UNTOUCHED = 35
"""...or at this step, if it has not touched the target yet (the teacher touches by step 30)..."""
TAKEOVER_LAST = 80
"""...or at this step, if the policy has kept the surface so long."""
BLEND_STEPS = 5
"""Steps (0.2 s each) over which the teacher's takeover blends the measured pose onto its plan."""
SHAPE_DRAW = 5000
"""The recoveries' random targets are bench/mtrnn_random.py's draw SHAPE_DRAW + the run's seed."""


class Takeover:
    """A commander: the learned policy until it loses the surface, then the teacher from the measured pose.

    ``waypoints`` (STEPS, 7) are the teacher's plan for the scene; ``switch`` is the step
    (0.2 s) at which the teacher took over, None while the policy drives.
    """

    def __init__(self, policy: MTRNNPolicy, waypoints: np.ndarray) -> None:
        self.policy, self.waypoints = policy, waypoints
        self.forces: list[float] = []
        self.switch: int | None = None
        self.start = np.zeros(7)

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray:
        if self.switch is None:
            force = float(tactile.sum())
            touched = bool(self.forces) and max(self.forces) > FORCE_THRESHOLD_N
            lost = t > TAKEOVER_AFTER and force <= FORCE_THRESHOLD_N and (touched or t >= TAKEOVER_UNTOUCHED)
            if lost or t >= TAKEOVER_LAST:
                self.switch, self.start = t, np.asarray(joints, float).copy()
            else:
                self.forces.append(force)
                return self.policy(t, joints, tactile, image)
        k = t - self.switch
        if k < BLEND_STEPS:
            return self.start + (k + 1) / BLEND_STEPS * (self.waypoints[self.switch + BLEND_STEPS] - self.start)
        return self.waypoints[min(t + 1, STEPS - 1)]


def ema_update(decay: float):
    """`AveragedModel`'s multi_avg_fn: an exponential moving average, decay min(``decay``, (1 + n) / (10 + n)) at update n."""

    def update(averaged: list[torch.Tensor], current: list[torch.Tensor], updates: torch.Tensor) -> None:
        rate = min(decay, (1.0 + float(updates)) / (10.0 + float(updates)))
        for mean, value in zip(averaged, current):
            mean.lerp_(value, 1.0 - rate)

    return update


def recoveries(run: MtrnnRun, log: RunLog, count: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``count`` recordings of the kept full model with the teacher's takeover, scaled (count, STEPS, 34), their step weights (count, STEPS - 1) and switch steps."""
    cae, models, scalers = run.models()
    one = models.subset([list(log.get_stage(MODELS, 1, "mtrnn")["input_sets"]).index(FULL)])
    data, weights, switches = [], [], []
    with tempfile.TemporaryDirectory(prefix="mtrnn-recoveries-") as tmp:
        draw_targets(Path(tmp), count, SHAPE_DRAW + log.config.seed, run.preset.jitter_m)
        for path in sorted(Path(tmp).glob("*.toml")):
            spec = load_target(path)
            offset = placement_jitter(np.random.default_rng(log.stage_seed(path.stem, 1, "recovery_placement")), run.preset.jitter_m)
            with TargetScene(spec, run.scene, np.random.default_rng(log.stage_seed(path.stem, 1, "recovery_trial")), offset) as scene:
                waypoints = plan_joints(scene, TeachingStyle(offset_xy_m=offset))
                commander = Takeover(MTRNNPolicy(cae, one, scalers, run.preset.settle_steps), waypoints)
                episode = run_episode(scene, home_pose(scene), commander)
            features = encode(cae, episode.images)
            data.append(scalers.scale(episode.joints, episode.tactile, features))
            weights.append((np.arange(STEPS - 1) >= commander.switch).astype(float))
            switches.append(commander.switch)
    return np.array(data), np.array(weights), switches


def kept_pair(scores: dict[int, list[tuple[float, float]]]) -> tuple[int, int]:
    """(iteration, restart) of the pair with the most validation sides; the later iteration, then the lower restart, on a tie."""
    pairs = [(it, r) for it, row in scores.items() for r in range(len(row))]
    return max(pairs, key=lambda p: (round(scores[p[0]][p[1]][0], 9), p[0], -p[1]))


def ensemble_members(scores: dict[int, list[tuple[float, float]]]) -> list[int]:
    """Per restart, the iteration of its checkpoint with the most validation sides (the later one on a tie)."""
    restarts = len(next(iter(scores.values())))
    return [max(scores, key=lambda it: (round(scores[it][r][0], 9), it)) for r in range(restarts)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, required=True, help="a finished paper-3 run (bootstrap mtrnn run --preset paper)")
    parser.add_argument("--salt", type=int, default=77, help="the restarts' initial weights are drawn from (run seed, salt)")
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument("--trials", type=int, default=3, help="untrained-holdout placements per untrained target")
    parser.add_argument("--check", default="500,1000,1500,2000", help="the iterations at which every restart is scored")
    parser.add_argument("--targets", type=Path, default=DEFAULT_TARGETS_DIR, help="the target directory the run was made with")
    parser.add_argument("--recoveries", type=int, default=0, help="recordings of the teacher's takeover on random targets to train on as well")
    parser.add_argument("--train-feedback", type=float, default=TRAIN_ALPHA, help="eq. (3)'s rate for touch and image in training")
    parser.add_argument("--ema", type=float, default=0.0, metavar="D", help="score a moving average of the weights with decay D (0: the weights)")
    parser.add_argument("--ensemble", action="store_true", help="also score the restarts' best checkpoints as one ensemble policy")
    args = parser.parse_args()
    checks = sorted({int(c) for c in args.check.split(",")})
    if args.restarts < 1 or args.trials < 1 or not checks or checks[0] < 1 or args.recoveries < 0:
        raise SystemExit("--restarts, --trials and every --check iteration must be >= 1, --recoveries >= 0")
    if not 0.0 <= args.train_feedback <= 1.0:
        raise SystemExit(f"--train-feedback {args.train_feedback}: must be 0-1")
    if not 0.0 <= args.ema < 1.0:
        raise SystemExit(f"--ema {args.ema}: must be 0 (off) or a decay below 1")
    targets = load_targets(args.targets)
    log = RunLog.read(args.run)
    try:
        check_run_targets(log, targets)
        chosen = Preset(**log.config.parameters["preset"])
        if not log.has_stage(MODELS, 1, "cae"):
            raise SystemExit(f"--run {args.run}: its CAE is not trained yet")
        if args.recoveries and not log.has_stage(MODELS, 1, "mtrnn"):
            raise SystemExit(f"--run {args.run}: --recoveries drives the run's own full model, which is not trained yet")
        run = MtrnnRun(log, targets, chosen)
        deterministic(TORCH_THREADS)
        data, scalers = run.training_data()
        step_weights = None
        if args.recoveries:
            extra, extra_weights, switches = recoveries(run, log, args.recoveries)
            print(f"{args.recoveries} recoveries (shapes {SHAPE_DRAW + log.config.seed}): the teacher took over at steps "
                  + " ".join(map(str, switches)), flush=True)
            step_weights = np.concatenate((np.ones((len(data), STEPS - 1)), extra_weights))
            data = np.concatenate((data, extra))
        alpha = np.full(IO, TRAIN_ALPHA)
        for name in ("tactile", "image"):
            alpha[MODALITY_SLICES[name]] = args.train_feedback
        cae = load_cae(log)
        masks = np.array([io_mask(INPUT_SETS[FULL])] * args.restarts)
        model = MTRNN(masks, torch_generator(np.random.SeedSequence([log.config.seed, args.salt])))
        scores: dict[int, list[tuple[float, float]]] = {}
        snapshots: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}
        started = time.perf_counter()

        average = None if not args.ema else AveragedModel(model, multi_avg_fn=ema_update(args.ema))

        def score(iteration: int, trained: MTRNN) -> None:
            if average is not None:
                average.update_parameters(trained)
            if iteration not in checks:
                return
            if average is not None:
                trained = average.module
            snapshots[iteration] = (trained.weight.detach().clone(), trained.bias.detach().clone())
            trained.eval()
            validation = run.success_in_loop(cae, trained, scalers, training_ids(targets), chosen.validation_trials, "validation")
            holdout = run.success_in_loop(cae, trained, scalers, untrained_ids(targets), args.trials, "holdout1")
            trained.train()
            scores[iteration] = list(zip(validation.tolist(), holdout.tolist()))
            print(f"iteration {iteration} ({time.perf_counter() - started:.0f} s): " + "  ".join(
                f"restart {r} {v:.2f} / {h:.2f}" for r, (v, h) in enumerate(scores[iteration])), flush=True)

        print(f"{args.run}: seed {log.config.seed}, salt {args.salt}, {args.restarts} restarts of {FULL}, "
              f"{chosen.mtrnn_iterations} iterations; validation / untrained holdout ({args.trials} per target)")
        if checks[-1] > chosen.mtrnn_iterations:
            raise SystemExit(f"--check {args.check}: the run trains {chosen.mtrnn_iterations} iterations")
        fit_mtrnn(model, data, chosen.mtrnn_iterations, None, settle_steps=chosen.settle_steps,
                  final_lr_share=chosen.final_lr_share, on_iteration=score,
                  **({} if args.train_feedback == TRAIN_ALPHA else {"alpha": alpha}),
                  **({} if step_weights is None else {"step_weights": step_weights}))
        iteration, restart = kept_pair(scores)
        pair_mean = float(np.mean([h for row in scores.values() for _, h in row]))
        print(f"kept: restart {restart} at {iteration} (validation {scores[iteration][restart][0]:.2f}), "
              f"untrained holdout {scores[iteration][restart][1]:.2f}; mean over the {sum(map(len, scores.values()))} pairs {pair_mean:.2f}")
        if args.ensemble:
            members = ensemble_members(scores)
            together = MTRNN(masks, torch_generator(np.random.SeedSequence([0])))
            with torch.no_grad():
                for r, it in enumerate(members):
                    together.weight[r].copy_(snapshots[it][0][r])
                    together.bias[r].copy_(snapshots[it][1][r])
            together.eval()
            validation = run.success_in_loop(cae, together, scalers, training_ids(targets), chosen.validation_trials, "validation", ensemble=True)
            holdout = run.success_in_loop(cae, together, scalers, untrained_ids(targets), args.trials, "holdout1", ensemble=True)
            print(f"ensemble of restarts 0-{args.restarts - 1} at " + ", ".join(map(str, members))
                  + f": validation {validation[0]:.2f}, untrained holdout {holdout[0]:.2f}", flush=True)
    finally:
        log.close()


if __name__ == "__main__":
    main()
