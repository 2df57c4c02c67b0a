"""Tune the SVR settings of f_A and f_E by leave-one-object-out on a run of the shipped catalog.

For a feature set (default ``press``) and a grid of C, gamma and epsilon, every object
of the run is predicted by models refit on the other objects' samples
(`bootstrap.cycle.evaluation`): f_A is scored by the median |a_loo - a| / a over all
objects, f_E by the median |d - f_E(P, a)| (at the measured amplitude, so that its
score does not depend on f_A's settings).  Prints the score of the current settings
and the grid's best few for each model.  Use it on a run of the shipped 12 objects only:
the objects of examples/objects are the out-of-sample test and are never tuned on.

    python bench/tune_models.py --run DIR [--features press]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from bootstrap.cycle.config import ModelSettings  # noqa: E402
from bootstrap.cycle.results import object_results  # noqa: E402
from bootstrap.cycle.records import GroundRecord  # noqa: E402
from bootstrap.cycle.stages import fit_models  # noqa: E402
from bootstrap.models import SVRSettings  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402

C_GRID = (1.0, 3.0, 10.0, 30.0, 50.0, 100.0, 300.0)
GAMMA_GRID = (0.05, 0.1, 0.2, 0.33, 0.5, 1.0, 2.0)
EPSILON_GRID = (0.001, 0.005, 0.01, 0.02, 0.05)


def loo_errors(objects, features: str, amplitude: SVRSettings, effect: SVRSettings) -> tuple[float, float]:
    """Median LOO |a_loo - a| / a and median LOO |f_E(P, a) - d| over the objects."""
    amplitude_errors, effect_errors = [], []
    for index, (percept, a, d, _) in enumerate(objects):
        others = [s for k, (_, _, _, samples) in enumerate(objects) if k != index for s in samples]
        f_a, f_e = fit_models(others, features, amplitude, effect)
        x = percept.vector(f_a.features)
        amplitude_errors.append(abs(f_a.predict(x) - a) / a)
        if d is not None:
            effect_errors.append(abs(f_e.predict(np.array([*x, a])) - d))
    return statistics.median(amplitude_errors), statistics.median(effect_errors)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--features", default="press")
    args = parser.parse_args()
    log = RunLog.read(args.run)
    try:
        objects = [
            (r.explore.percept, r.experiment.main.amplitude, r.experiment.main.dirt_level,
             GroundRecord.load(log, r.object, r.iteration).samples)
            for r in object_results(log)
        ]
    finally:
        log.close()
    current = ModelSettings.for_features(args.features)
    a_now, d_now = loo_errors(objects, args.features, current.amplitude, current.effect)
    print(f"{len(objects)} objects, features {args.features}")
    print(f"current f_A {current.amplitude}: median LOO |a_loo - a| / a = {a_now:.4f}")
    print(f"current f_E {current.effect}: median LOO |f_E(P, a) - d| = {d_now:.4f}")
    grid = [SVRSettings(C=c, gamma=g, epsilon=e) for c, g, e in itertools.product(C_GRID, GAMMA_GRID, EPSILON_GRID)]
    amplitude_scores = sorted(((loo_errors(objects, args.features, s, current.effect)[0], s) for s in grid), key=lambda x: x[0])
    effect_scores = sorted(((loo_errors(objects, args.features, current.amplitude, s)[1], s) for s in grid), key=lambda x: x[0])
    print("best f_A settings:")
    for score, settings in amplitude_scores[:5]:
        print(f"  {score:.4f}  {settings}")
    print("best f_E settings:")
    for score, settings in effect_scores[:5]:
        print(f"  {score:.4f}  {settings}")


if __name__ == "__main__":
    main()
