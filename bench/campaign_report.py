"""The learning-cycle findings of a finished run, beside the paper's Table I.

Prints, from the run log: our table with the in-sample re-estimates (models that
already include the object, as the paper's a_hat and d_hat appear to be) beside Table
I; the median relative amplitude error over soft objects (s >= 0.02), both for our
predictions made before each experiment and for the re-estimates; and the learning
curve: control steps until the force holds its band, for execution trials with the
learned a_hat (the refit f_A's, no adaptation) against adaptation trials from a0 = 1,
and for the adaptive trials from the predicted a_hat against the same.

    python bench/campaign_report.py --run DIR
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import pandas as pd  # noqa: E402

from bootstrap.cycle.results import object_results  # noqa: E402
from bootstrap.cycle.records import SOFT_SOFTNESS_M  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402

# learn-to-wipe Table I: a_hat, a, d_hat, d.
TABLE_I = {
    "sponge_s": (1.0, 1.0, 0.162, 0.117), "sponge_m": (0.957, 0.948, 0.129, 0.132),
    "sponge_l": (1.13, 1.139, 0.139, 0.09), "styrofoam_cube_s": (0.701, 0.696, 0.270, 0.258),
    "styrofoam_cube_l": (1.0, 1.0, 0.13, 0.177), "rolled_towel": (1.215, 1.057, 0.229, 0.142),
    "styrofoam_ball": (1.497, 1.496, 0.384, 0.422), "cardboard_box": (1.072, 1.072, 0.240, 0.178),
    "plastic_bottle": (1.453, 1.453, 0.310, 0.568), "metal_can": (1.04, 1.366, 0.352, 0.529),
    "toilet_paper": (0.887, 0.887, 0.162, 0.128), "foam": (0.999, 1.0, 0.13, 0.177),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True)
    args = parser.parse_args()
    log = RunLog.read(args.run)
    try:
        results = object_results(log)
    finally:
        log.close()
    rows, predicted_err, reestimated_err, learning_curve = [], [], [], []
    adaptive_steps = []
    for result in results:
        obj, exp, model, execution = result.object, result.experiment, result.model, result.execution
        a, s = exp.main.amplitude, exp.softness_m
        paper = TABLE_I.get(obj, (None,) * 4)
        rows.append({
            "object": obj, "h_mm": round(exp.height_mm), "s": round(s, 4),
            "a_hat": exp.amplitude_hat, "a_re": model.amplitude_reestimate, "a": a,
            "d_hat": exp.dirt_level_hat, "d_re": model.dirt_level_reestimate, "d": exp.main.dirt_level,
            "d_truth": exp.main.dirt_truth,
            "paper a_hat": paper[0], "paper a": paper[1], "paper d_hat": paper[2], "paper d": paper[3],
        })
        if s >= SOFT_SOFTNESS_M:
            if exp.amplitude_hat is not None:
                predicted_err.append(abs(exp.amplitude_hat - a) / a)
            if model.amplitude_reestimate is not None:
                reestimated_err.append(abs(model.amplitude_reestimate - a) / a)
        learning_curve.append({
            "object": obj, "a": a, "a_exec": execution.amplitude, "a_exec from": execution.amplitude_source,
            "execution": execution.execution.steps_to_band,
            "execution in band": execution.execution.force_in_band,
            "adaptation from a0 = 1": execution.baseline.steps_to_band,
        })
        if exp.amplitude_hat is not None:
            adaptive_steps.append((exp.main.steps_to_band, execution.baseline.steps_to_band))
    frame = pd.DataFrame(rows)
    print(frame.astype(object).where(frame.notna(), "").to_markdown(index=False, floatfmt=".3g"))

    def median(values):
        return f"{statistics.median(values):.3f} over {len(values)} objects" if values else "n/a"

    print(f"\nsoft objects (s >= 0.02), median |a_hat - a| / a, predicted before the experiment: {median(predicted_err)}")
    print(f"soft objects (s >= 0.02), median |a_re - a| / a, in-sample re-estimate:           {median(reestimated_err)}")
    if not learning_curve:
        print("\nlearning curve: no object has finished its execution stage yet")
        return
    curve = pd.DataFrame(learning_curve)
    print("\nlearning curve (Fig. 5): control steps until the force holds its band (0.5 s); '-' never")
    print(curve.astype(object).where(curve.notna(), "-").to_markdown(index=False, floatfmt=".3g"))
    learned = curve[curve["a_exec from"] == "f_A"]
    both = learned.dropna(subset=["execution", "adaptation from a0 = 1"])
    never = int(learned["execution"].isna().sum())
    if len(both):
        faster = int((both["execution"] < both["adaptation from a0 = 1"]).sum())
        print(
            f"execution from the learned a_hat (no adaptation) against adaptation from a0 = 1, mean over the "
            f"{len(both)} of {len(learned)} objects where both reach the band: {both['execution'].mean():.0f} against "
            f"{both['adaptation from a0 = 1'].mean():.0f} control steps (faster for {faster}); execution never reached it for {never}"
        )
    pairs = [(m, b) for m, b in adaptive_steps if m is not None and b is not None]
    if pairs:
        faster = sum(m < b for m, b in pairs)
        print(
            f"adaptation from the predicted a_hat against adaptation from a0 = 1 (both with eq. 5), control steps to the band, "
            f"mean over {len(pairs)} objects: {statistics.mean(m for m, _ in pairs):.0f} against "
            f"{statistics.mean(b for _, b in pairs):.0f} (faster from a_hat for {faster})"
        )


if __name__ == "__main__":
    main()
