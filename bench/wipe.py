"""Benchmark of one wiping experiment (`bootstrap wipe sponge_s`).

Prints, as medians over ``--repeats`` runs interleaved with their baselines:

* simulated seconds per wall second of the wiping trial and of the whole command
  (grounding with the reference sponge included);
* the ratio of the trial's wall time to bare ``stepSimulation`` of the same scene
  (same world, object pressed on the table) for the same number of physics steps,
  measured in the same run right after it, because these machines are noisy.

Targets (issue 2): >= 15x real time and a ratio <= 2, for the trial's physics and control
(no perception).  The command is timed twice: with ``--no-camera`` and with the head
camera, the CLI's default since issue 3.

    python bench/wipe.py [--repeats 5] [--object sponge_s]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from baseline import bare_stepping_s  # noqa: E402

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.experiments.wipe import WipeOptions, ground_reference, run_wipe  # noqa: E402
from bootstrap.seeding import stage_rng  # noqa: E402
from bootstrap.sim.world import World, WorldConfig  # noqa: E402
from bootstrap.skills.wiping import wipe_trial  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--object", default="sponge_s")
    args = parser.parse_args()
    catalog = load_catalog()
    spec = catalog[args.object]
    config = WorldConfig()
    action, _ = ground_reference(catalog, 0, config)
    trial_rt, command_rt, camera_rt, ratios, trial_wall, bare_wall = [], [], [], [], [], []
    for repeat in range(args.repeats):
        with World(spec, config, stage_rng(repeat, spec.id, "wipe"), dirt_rng=stage_rng(repeat, "table", "dirt_patch")) as world:
            started = time.perf_counter()
            trial = wipe_trial(world, action, 1.0, True, 6)
            wall = time.perf_counter() - started
        bare = bare_stepping_s(spec, config, trial.physics_steps)
        result = run_wipe(spec, catalog, WipeOptions(seed=repeat, camera=False), config)
        total_sim = result.trial.sim_s + result.grounding_sim_s
        trial_rt.append(trial.sim_s / wall)
        command_rt.append(total_sim / result.wall_s)
        seen = run_wipe(spec, catalog, WipeOptions(seed=repeat), config)
        camera_rt.append((seen.trial.sim_s + seen.grounding_sim_s) / seen.wall_s)
        ratios.append(wall / bare)
        trial_wall.append(wall)
        bare_wall.append(bare)
    print(f"object {args.object}, {args.repeats} repeats, physics {config.physics_hz} Hz, control {config.control_hz} Hz")
    print(f"trial: {trial.sim_s:.2f} s simulated, {trial.physics_steps} physics steps")
    print(f"trial wall time            median {statistics.median(trial_wall):.3f} s")
    print(f"bare stepSimulation        median {statistics.median(bare_wall):.3f} s (same scene, same steps)")
    print(f"trial real-time factor     median {statistics.median(trial_rt):.1f}x  (target >= 15)")
    print(f"command real-time factor   median {statistics.median(command_rt):.1f}x  (grounding + trial, --no-camera, process start excluded)")
    print(f"  with the head camera     median {statistics.median(camera_rt):.1f}x  (the default: 12 frames a period, eq. 1 may stop it early)")
    print(f"ratio trial / bare physics median {statistics.median(ratios):.2f}   (target <= 2)")


if __name__ == "__main__":
    main()
