"""Wipe with every catalog object and print our figures beside the paper's Table I.

One adaptive trial of ``--periods`` periods per object from a0 = 1, all on the same
dirt patch (seed ``--seed``), after grounding the action with sponge_s.  Prints a
Markdown table: height, final amplitude a, force in band in the last period, final
ground-truth dirt level d, and Table I's a and d for comparison.

    python bench/wipe_catalog.py [--seed 0] [--periods 6]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import pandas as pd  # noqa: E402

from bootstrap.catalog import TABLE_I_ORDER, load_catalog  # noqa: E402
from bootstrap.experiments.wipe import ground_reference  # noqa: E402
from bootstrap.seeding import stage_rng  # noqa: E402
from bootstrap.sim.world import World, WorldConfig  # noqa: E402
from bootstrap.skills.wiping import wipe_trial  # noqa: E402

# learn-to-wipe Table I: actual amplitude a and dirt level d per object.
PAPER_A_D = {
    "sponge_s": (1.0, 0.117), "sponge_m": (0.948, 0.132), "sponge_l": (1.139, 0.09),
    "styrofoam_cube_s": (0.696, 0.258), "styrofoam_cube_l": (1.0, 0.177), "rolled_towel": (1.057, 0.142),
    "styrofoam_ball": (1.496, 0.422), "cardboard_box": (1.072, 0.178), "plastic_bottle": (1.453, 0.568),
    "metal_can": (1.366, 0.529), "toilet_paper": (0.887, 0.128), "foam": (1.0, 0.177),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--periods", type=int, default=6)
    args = parser.parse_args()
    catalog = load_catalog()
    config = WorldConfig()
    started = time.perf_counter()
    action, _ = ground_reference(catalog, args.seed, config)
    rows = []
    for object_id in TABLE_I_ORDER:
        spec = catalog[object_id]
        noise, dirt = stage_rng(args.seed, object_id, "wipe"), stage_rng(args.seed, "table", "dirt_patch")
        with World(spec, config, noise, dirt_rng=dirt) as world:
            trial = wipe_trial(world, action, 1.0, True, args.periods)
        paper_a, paper_d = PAPER_A_D[object_id]
        rows.append(
            {
                "object": object_id,
                "h_mm": spec.height_mm,
                "a": round(trial.amplitude, 3),
                "in band": round(trial.periods[-1].force_in_band, 2),
                "d_truth": round(trial.dirt_truth, 3),
                "paper a": paper_a,
                "paper d": paper_d,
            }
        )
    print(pd.DataFrame(rows).to_markdown(index=False))
    print(f"\n{len(rows)} objects, {args.periods} periods each, seed {args.seed}: {time.perf_counter() - started:.1f} s wall")


if __name__ == "__main__":
    main()
