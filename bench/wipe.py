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

Then the whole ``bootstrap wipe OBJECT --periods 6 --json`` command as a process, with the
camera on (issue 14's target: >= 15x real time, process start excluded, i.e. the
command's own ``wall_s``): with the grounding cached (the default after the first
command), with the cache off (grounding included), and with the render server off
(frames drawn in the command's own process), interleaved, medians.

    python bench/wipe.py [--repeats 5] [--object sponge_s]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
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
    command_variants(args.object, args.repeats)


def command_variants(object_id: str, repeats: int) -> None:
    """The whole command as a process: its own wall_s and the process's, per variant (medians)."""
    root = Path(__file__).resolve().parent.parent
    cache = tempfile.mkdtemp(prefix="bench-wipe-cache-")
    variants = {
        "camera, grounding cached": {"WIPE_BOOTSTRAP_CACHE": cache},
        "camera, grounding included": {"WIPE_BOOTSTRAP_CACHE": "off"},
        "camera, no render server": {"WIPE_BOOTSTRAP_CACHE": cache, "WIPE_BOOTSTRAP_RENDER_SERVER": "0"},
    }
    command = [sys.executable, str(root / "cli.py"), "wipe", object_id, "--periods", "6", "--json"]
    subprocess.run(command, env={**os.environ, "WIPE_BOOTSTRAP_CACHE": cache}, capture_output=True, check=True)  # fills the cache
    factors: dict[str, list[float]] = {name: [] for name in variants}
    process: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, env in variants.items():
            started = time.perf_counter()
            out = subprocess.run(command, env={**os.environ, **env}, capture_output=True, text=True, check=True)
            process[name].append(time.perf_counter() - started)
            data = json.loads(out.stdout)
            factors[name].append((data["sim_s"] + data["grounding_sim_s"]) / data["wall_s"])
    print(f"whole `bootstrap wipe {object_id} --periods 6` as a process, {repeats} repeats (medians):")
    for name in variants:
        print(
            f"  {name:28s} {statistics.median(factors[name]):5.1f}x real time (its wall_s)   "
            f"process {statistics.median(process[name]):5.2f} s"
        )
    print("  (target >= 15x with the camera on; simulated time includes the grounding's, cached or not)")


if __name__ == "__main__":
    main()
