"""How well a run's choice of model carries to the untrained targets: the score of docs/decisions.md's attempts.

Trains ``--restarts`` fresh restarts of the image + tactile + joint MTRNN side by side on a
finished paper-3 run's demonstrations and CAE features, as `bootstrap mtrnn run` trains
them (the run's preset: iterations, learning-rate decay, settling), with the initial
weights drawn from (the run's seed, ``--salt``).  At each of ``--check``'s iterations every
restart drives the arm in the loop on

* the validation placements of the training targets (the run's own selection keys), and
* an untrained holdout: ``--trials`` placements of each untrained target, keys
  ``holdout1_*``, which no experiment and no selection uses.

It prints each (restart, checkpoint) pair's share of sides wiped on both, then the pair
the run's rule would keep (the most validation sides; on a tie the later checkpoint,
then the lower restart) and its untrained holdout, and the mean untrained holdout over
all pairs.  The run is read, never written.  From session 9 on, docs/decisions.md scores
each attempt to carry the policy to new shapes this way against this baseline: on the
in-sample seeds 0 and 1 with ``--salt 77``, kept pairs 0.83 and 0.83, pair means 0.68 and
0.55; with ``--salt 78`` 0.64 and 0.47, pair means 0.65 and 0.38.

    python bench/mtrnn_holdout.py --run runs/m0 [--salt 77] [--restarts 3] [--trials 3]
                                  [--check 500,1000,1500,2000] [--targets DIR]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from bootstrap.learned.keys import INPUT_SETS, MODELS  # noqa: E402
from bootstrap.learned.mtrnn import MTRNN, io_mask  # noqa: E402
from bootstrap.learned.run import TORCH_THREADS, MtrnnRun, Preset, check_run_targets, load_cae, training_ids, untrained_ids  # noqa: E402
from bootstrap.learned.training import deterministic, fit_mtrnn, torch_generator  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402
from bootstrap.targets import DEFAULT_TARGETS_DIR, load_targets  # noqa: E402

FULL = "image_tactile_joint"


def kept_pair(scores: dict[int, list[tuple[float, float]]]) -> tuple[int, int]:
    """(iteration, restart) of the pair with the most validation sides; the later iteration, then the lower restart, on a tie."""
    pairs = [(it, r) for it, row in scores.items() for r in range(len(row))]
    return max(pairs, key=lambda p: (round(scores[p[0]][p[1]][0], 9), p[0], -p[1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, required=True, help="a finished paper-3 run (bootstrap mtrnn run --preset paper)")
    parser.add_argument("--salt", type=int, default=77, help="the restarts' initial weights are drawn from (run seed, salt)")
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument("--trials", type=int, default=3, help="untrained-holdout placements per untrained target")
    parser.add_argument("--check", default="500,1000,1500,2000", help="the iterations at which every restart is scored")
    parser.add_argument("--targets", type=Path, default=DEFAULT_TARGETS_DIR, help="the target directory the run was made with")
    args = parser.parse_args()
    checks = sorted({int(c) for c in args.check.split(",")})
    if args.restarts < 1 or args.trials < 1 or not checks or checks[0] < 1:
        raise SystemExit("--restarts, --trials and every --check iteration must be >= 1")
    targets = load_targets(args.targets)
    log = RunLog.read(args.run)
    try:
        check_run_targets(log, targets)
        chosen = Preset(**log.config.parameters["preset"])
        if not log.has_stage(MODELS, 1, "cae"):
            raise SystemExit(f"--run {args.run}: its CAE is not trained yet")
        run = MtrnnRun(log, targets, chosen)
        deterministic(TORCH_THREADS)
        data, scalers = run.training_data()
        cae = load_cae(log)
        masks = np.array([io_mask(INPUT_SETS[FULL])] * args.restarts)
        model = MTRNN(masks, torch_generator(np.random.SeedSequence([log.config.seed, args.salt])))
        scores: dict[int, list[tuple[float, float]]] = {}
        started = time.perf_counter()

        def score(iteration: int, trained: MTRNN) -> None:
            if iteration not in checks:
                return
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
                  final_lr_share=chosen.final_lr_share, on_iteration=score)
        iteration, restart = kept_pair(scores)
        pair_mean = float(np.mean([h for row in scores.values() for _, h in row]))
        print(f"kept: restart {restart} at {iteration} (validation {scores[iteration][restart][0]:.2f}), "
              f"untrained holdout {scores[iteration][restart][1]:.2f}; mean over the {sum(map(len, scores.values()))} pairs {pair_mean:.2f}")
    finally:
        log.close()


if __name__ == "__main__":
    main()
