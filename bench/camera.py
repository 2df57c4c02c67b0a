"""Head-camera rendering speed: frames per second of the TinyRenderer at 320x240.

Prints medians over ``--repeats`` batches of ``--frames`` frames, with the arm over the
dirt patch: the bare ``getCameraImage`` call (the baseline) and a full capture (render,
warp the dirt field through the table homography, paint it on the table pixels), and
their ratio, all measured in the same run.

    python bench/camera.py [--frames 30] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.sim.bullet import pybullet  # noqa: E402
from bootstrap.sim.world import World, WorldConfig  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    config = WorldConfig()
    with World(load_catalog()["sponge_s"], config, np.random.default_rng(0)) as world:
        world.place_tcp(np.array([*config.wipe_centre_xy_m, config.table_top_z_m + 0.02]))
        camera = world.camera
        cfg = camera.config
        bare, full = [], []
        for _ in range(args.repeats):
            started = time.perf_counter()
            for _ in range(args.frames):
                pybullet.getCameraImage(
                    cfg.width_px, cfg.height_px, camera._view, camera._projection,
                    renderer=pybullet.ER_TINY_RENDERER, physicsClientId=world._client,
                )
            bare.append(args.frames / (time.perf_counter() - started))
            started = time.perf_counter()
            for _ in range(args.frames):
                camera.capture()
            full.append(args.frames / (time.perf_counter() - started))
    print(f"{cfg.width_px}x{cfg.height_px}, {args.repeats} x {args.frames} frames")
    print(f"getCameraImage (TinyRenderer)      median {statistics.median(bare):6.1f} frames/s")
    print(f"capture (render + dirt painting)   median {statistics.median(full):6.1f} frames/s")
    print(f"ratio capture / bare render time   median {statistics.median(b / f for b, f in zip(bare, full)):.2f}")


if __name__ == "__main__":
    main()
