"""Calibrate the haptic contact model of absorbing pink sand, per tool, from camera-observed trials.

DESIGN: the contact model's parameters belong to a tool-medium-surface; calibrate them
from trials the camera can observe (the wood table), keep the calibration, and judge
the estimator on other trials and on glass.  The ground truth is never read here.

For every catalog object as the tool, on the wood table and with calibration seeds
that the judged runs do not use (default 1000): ground the action, then for 1, 3 and
6 wiping periods (adaptation on, from a0 = 1) wipe a fresh patch, park the arm out of
view and let the head camera measure the dirt level, unoccluded.  mu (sigma fixed at
the paper's 0.8), the saturation f_max of eq. (3) and, for a sphere, how far it is
taken to be pressed in (its footprint) are chosen on a grid to minimise the squared
difference between the estimator's remaining share and the camera's d / d_start over
the three trials.  The heap's share of its bounding box (`patch_fill`) is the median camera d_start.

Writes bootstrap/haptic/data/contact_models.json and prints the fit per tool.

    python bench/calibrate_haptic.py [--seed 1000] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.experiments.wipe import ground_reference  # noqa: E402
from bootstrap.seeding import stage_rng  # noqa: E402
from bootstrap.haptic import ContactModel, HapticRecord, ParticleSet, Task, estimate_effect  # noqa: E402
from bootstrap.haptic.calibration import CALIBRATION_FILE, DEFAULT_SIGMA, AbsorbCalibration  # noqa: E402
from bootstrap.sim.world import World, WorldConfig  # noqa: E402
from bootstrap.sensors.camera import CameraDirtSensor  # noqa: E402
from bootstrap.sensors.haptic import (  # noqa: E402
    SPHERE_INDENTATION_SHARE,
    HapticSensorSettings,
    sphere_footprint,
    tool_footprint,
)
from bootstrap.skills.wiping import WipeParameters, wipe_trial  # noqa: E402

PERIODS = (1, 3, 6)
MU_GRID = np.round(np.arange(-3.5, 1.5001, 0.1), 3)
INDENTATION_GRID = (SPHERE_INDENTATION_SHARE, 0.15, 0.2, 0.3)
"""A sphere's footprint: the share of its radius pressed in (flat tools touch with their face)."""
F_MAX_GRID = (1.0, 1.5, 2.0, 3.0)
"""Saturation f_max of eq. (3) as multiples of the desired force: above 1, the estimator sees that
pressing harder than f0 (a trial starting from a0 = 1 with a stiff tool) cleans faster."""
FORCE_N = WipeParameters().force_target_n


def observe_parked(world: World, camera: CameraDirtSensor) -> float:
    """The camera's dirt level with the arm parked out of view (B_w kept from localisation)."""
    world.park_arm()
    frame = camera.capture(world)
    reading = camera.monitor.observe(frame.rgb, frame.image_from_table, frame.table_mask)
    if reading.dirt_level is None:
        raise RuntimeError(f"camera could not read the parked frame: {reading.problem}")
    return float(reading.dirt_level)


def record_trials(spec, catalog, seed: int, config: WorldConfig, action) -> list[dict]:
    """The calibration trials of one tool: telemetry, footprint and camera levels."""
    trials = []
    for periods in PERIODS:
        rng = stage_rng(seed, spec.id, f"haptic_calibration_{periods}")
        dirt_rng = stage_rng(seed, spec.id, f"haptic_calibration_patch_{periods}")
        with World(spec, config, rng, dirt_rng=dirt_rng) as world:
            camera = CameraDirtSensor(action.period_s)
            start = camera.localize(world)
            trial = wipe_trial(world, action, 1.0, True, periods)
            end = observe_parked(world, camera)
            trials.append(
                {
                    "periods": periods,
                    "record": HapticRecord.from_arrays(trial.telemetry.arrays()),
                    "tool": tool_footprint(world.spec),
                    "camera_start": start,
                    "camera_end": end,
                    "centre": config.wipe_centre_xy_m,
                    "radii": config.patch_radii_m,
                }
            )
    return trials


def remaining(trial: dict, mu: float, seed: int, f_max_n: float = FORCE_N) -> float:
    """The estimator's remaining share for one trial under the model with ``mu`` and ``f_max_n``."""
    model = ContactModel(mu=float(mu), sigma=DEFAULT_SIGMA, f_max_n=float(f_max_n), f_norm_n=FORCE_N)
    rng = np.random.default_rng(seed)
    particles = ParticleSet.uniform_ellipse(rng, HapticSensorSettings().particles, trial["centre"], trial["radii"])
    return estimate_effect(trial["record"], particles, trial["tool"], Task.ABSORB, model, rng, per_grain=True).remaining_fraction


def fit_model(trials: list[dict], seed: int, spec) -> tuple[float, float, float | None, float]:
    """Grid search of mu, f_max and (spheres) the indentation share; returns them and the rms error."""
    observed = np.array([t["camera_end"] / t["camera_start"] for t in trials])
    shares = INDENTATION_GRID if spec.shape.point_contact else (None,)
    best = (float("inf"), 0.0, 0.0, None)
    for share in shares:
        if share is not None:
            trials = [{**t, "tool": sphere_footprint(spec, share)} for t in trials]
        for factor in F_MAX_GRID:
            for mu in MU_GRID:
                predicted = np.array([remaining(t, mu, seed, factor * FORCE_N) for t in trials])
                rms = float(np.sqrt(np.mean((predicted - observed) ** 2)))
                if rms < best[0]:
                    best = (rms, float(mu), factor * FORCE_N, share)
    rms, mu, f_max, share = best
    return mu, f_max, share, rms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1000, help="calibration seed (not one the judged runs use)")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parent.parent / "bootstrap" / "haptic" / "data" / CALIBRATION_FILE
    )
    args = parser.parse_args()
    started = time.perf_counter()
    catalog = load_catalog()
    config = WorldConfig(surface="wood")
    action, _ = ground_reference(catalog, args.seed, config)
    models, starts, fits, shares = {}, [], {}, {}
    for spec in catalog.values():
        trials = record_trials(spec, catalog, args.seed, config, action)
        mu, f_max, share, rms = fit_model(trials, args.seed, spec)
        if share is not None:
            shares[spec.id] = share
        models[spec.id] = ContactModel(mu=mu, sigma=DEFAULT_SIGMA, f_max_n=f_max, f_norm_n=FORCE_N)
        starts.extend(t["camera_start"] for t in trials)
        fits[spec.id] = {"rms_remaining": rms, "camera": [[t["periods"], t["camera_start"], t["camera_end"]] for t in trials]}
        print(f"{spec.id:18s} mu {mu:5.2f}  f_max {f_max:4.0f} N  rms {rms:.3f}  camera d/d0 " + " ".join(
            f"{t['periods']}p:{t['camera_end'] / t['camera_start']:.3f}" for t in trials
        ), flush=True)
    calibration = AbsorbCalibration(
        models=models,
        patch_fill=float(statistics.median(starts)),
        sphere_indentation_share=shares,
        provenance={
            "script": "bench/calibrate_haptic.py",
            "seed": args.seed,
            "surface": "wood",
            "periods": list(PERIODS),
            "sigma": DEFAULT_SIGMA,
            "f_max_grid_n": [factor * FORCE_N for factor in F_MAX_GRID],
            "sphere_indentation_grid": list(INDENTATION_GRID),
            "fits": fits,
        },
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(calibration.to_dict(), indent=1, sort_keys=True) + "\n")
    print(f"patch_fill {calibration.patch_fill:.3f}; wrote {args.out} in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
