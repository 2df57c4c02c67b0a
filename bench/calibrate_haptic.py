"""Calibrate the haptic contact model of absorbing pink sand for every catalog tool: the shipped file.

DESIGN: the contact model's parameters belong to a tool-medium-surface; calibrate them
from trials the camera can observe (the wood table), keep the calibration, and judge
the estimator on other trials and on glass.  The ground truth is never read here.

A thin loop over the catalog of `bootstrap.experiments.haptic_calibration` (the trials:
1, 3 and 6 periods from a0 = 1 on wood, the arm parked out of view, the head camera's
d / d_start) and `bootstrap.haptic.calibration.fit_absorb_model` (mu with sigma fixed at
the paper's 0.8, f_max of eq. (3) and a sphere's footprint, on a grid), with the
calibration seed (default 1000, which the judged runs do not use) for the grounding,
the trials and the fit.  The heap's share of its bounding box (`patch_fill`) is the
median camera d_start over all tools' trials.

Writes bootstrap/haptic/data/contact_models.json and prints the fit per tool.

    python bench/calibrate_haptic.py [--seed 1000] [--out FILE] [--objects a,b,...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.experiments.haptic_calibration import (  # noqa: E402
    CALIBRATION_SURFACE,
    DEFAULT_CALIBRATION_SEED,
    calibration_provenance,
    fit_tool,
    record_calibration_trials,
)
from bootstrap.experiments.trial import ground_reference  # noqa: E402
from bootstrap.haptic.calibration import CALIBRATION_FILE, combine_calibrations  # noqa: E402
from bootstrap.seeding import stage_rng  # noqa: E402
from bootstrap.sim.world import WorldConfig  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=DEFAULT_CALIBRATION_SEED, help="calibration seed (not one the judged runs use)")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parent.parent / "bootstrap" / "haptic" / "data" / CALIBRATION_FILE
    )
    parser.add_argument("--objects", default=None, help="comma-separated tools (default: the whole catalog)")
    args = parser.parse_args()
    started = time.perf_counter()
    catalog = load_catalog()
    config = WorldConfig(surface=CALIBRATION_SURFACE)
    action, _ = ground_reference(catalog, args.seed, config)
    tools = []
    for object_id in (args.objects.split(",") if args.objects else catalog):
        spec = catalog[object_id]
        trials = record_calibration_trials(spec, action, config, lambda purpose: stage_rng(args.seed, spec.id, purpose))
        fit = fit_tool(spec, trials, args.seed)
        tools.append((spec.id, fit, trials))
        model = fit.model
        print(f"{spec.id:18s} mu {model.mu:5.2f}  f_max {model.f_max_n:4.0f} N  rms {fit.rms_remaining:.3f}  camera d/d0 " + " ".join(
            f"{t.periods}p:{t.observed_remaining:.3f}" for t in trials
        ), flush=True)
    calibration = combine_calibrations(tools, calibration_provenance("bench/calibrate_haptic.py", args.seed))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(calibration.to_dict(), indent=1, sort_keys=True) + "\n")
    print(f"patch_fill {calibration.patch_fill:.3f}; wrote {args.out} in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
