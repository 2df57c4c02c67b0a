"""Out-of-sample accuracy of the learned models beside Table I, for the README (issue 11).

From finished runs (`bootstrap campaign`), with `bootstrap.cycle.evaluation` (what
`bootstrap evaluate` prints):

1. the shipped catalog: per object the measured a, and for each run (one per feature
   set) the sequential prediction made before the experiment (a_pred), the
   leave-one-object-out prediction (a_loo) and the in-sample re-estimate (a_re), beside
   Table I's a_hat and a; then the summaries;
2. the objects not in Table I (examples/objects), run after the 12: their sequential
   prediction, which no model had seen, per feature set;
3. the haptic sensor on those objects, with the run's own calibration stage:
   |dirt_haptic - dirt_truth| at the end of each object's experiment (main trial).

    python bench/evaluate_report.py --catalog-runs paper=DIR press=DIR --new-runs paper=DIR press=DIR
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import pandas as pd  # noqa: E402

from campaign_report import TABLE_I  # noqa: E402

from bootstrap.catalog import TABLE_I_ORDER  # noqa: E402
from bootstrap.cycle.results import object_results  # noqa: E402
from bootstrap.cycle.evaluation import evaluate_run  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402


def _runs(pairs: list[str]) -> dict[str, Path]:
    out = {}
    for pair in pairs:
        name, _, path = pair.partition("=")
        out[name] = Path(path)
    return out


def _evaluate(run: Path):
    log = RunLog.read(run)
    try:
        return evaluate_run(log), object_results(log)
    finally:
        log.close()


def _markdown(frame: pd.DataFrame) -> str:
    return frame.astype(object).where(frame.notna(), "").to_markdown(index=False, floatfmt=".3g")


def _rel(value, a):
    return None if value is None else abs(value - a) / a


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--catalog-runs", nargs="+", default=[], help="features=DIR of runs of the 12 Table I objects")
    parser.add_argument("--new-runs", nargs="+", default=[], help="features=DIR of runs with new objects after the 12")
    args = parser.parse_args()

    catalog_runs = _runs(args.catalog_runs)
    if catalog_runs:
        evaluations = {name: _evaluate(run)[0] for name, run in catalog_runs.items()}
        table = []
        for object_id in TABLE_I_ORDER:
            row = {"object": object_id}
            for name, evaluation in evaluations.items():
                found = [r for r in evaluation.rows if r.object == object_id]
                if not found:
                    continue
                r = found[0]
                row[f"{name}: a"] = r.a
                row[f"{name}: a_pred"] = r.a_pred
                row[f"{name}: a_loo"] = r.a_loo
                row[f"{name}: a_re"] = r.a_re
            row["Table I a_hat"], row["Table I a"] = TABLE_I[object_id][0], TABLE_I[object_id][1]
            table.append(row)
        print("## The 12 objects of Table I (in-sample: a_re; out-of-sample: a_pred before the experiment, a_loo)\n")
        print(_markdown(pd.DataFrame(table)))
        print()
        for name, evaluation in evaluations.items():
            print(f"{name}: " + ", ".join(f"{k} {'n/a' if v is None else f'{v:.3f}'}" for k, v in evaluation.summary.to_dict().items()))

    new_runs = _runs(args.new_runs)
    if new_runs:
        print("\n## Objects not in Table I, run after the 12 (sequential prediction: no model had seen them)\n")
        table, errors, haptic = {}, {name: [] for name in new_runs}, {}
        for name, run in new_runs.items():
            evaluation, results = _evaluate(run)
            for r, result in zip(evaluation.rows, results):
                if r.object in TABLE_I:
                    continue
                row = table.setdefault(r.object, {"object": r.object, "s": result.explore.softness_m,
                                                  "h_mm": result.explore.height_mm,
                                                  "press k (N/m)": result.explore.press.stiffness_n_per_m})
                row[f"{name}: a"] = r.a
                row[f"{name}: a_pred"] = r.a_pred
                row[f"{name}: |a_pred - a| / a"] = _rel(r.a_pred, r.a)
                errors[name].append(_rel(r.a_pred, r.a))
                main = result.experiment.main
                readings = [p.dirt_haptic for p in main.per_period if p.dirt_haptic is not None]
                if readings:
                    haptic.setdefault(name, []).append((r.object, readings[-1], main.per_period[-1].dirt_truth))
        print(_markdown(pd.DataFrame(list(table.values()))))
        print()
        for name, values in errors.items():
            print(f"{name}: median |a_pred - a| / a over the {len(values)} new objects {statistics.median(values):.3f}, worst {max(values):.3f}")
        print("\n## The haptic sensor on the new objects (the run's own calibration stage), end of each experiment\n")
        for name, values in haptic.items():
            gaps = [abs(h - t) for _, h, t in values]
            worst = max(values, key=lambda v: abs(v[1] - v[2]))
            print(f"{name}: " + ", ".join(f"{o} {h:.3f} vs {t:.3f}" for o, h, t in values))
            print(f"{name}: median |dirt_haptic - dirt_truth| {statistics.median(gaps):.3f}, worst {max(gaps):.3f} ({worst[0]})")


if __name__ == "__main__":
    main()
