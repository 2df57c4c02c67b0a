"""Benchmark of the default campaign: the 12 objects of Table I through the learning cycle.

Runs `bootstrap campaign` in this process on a fresh run folder and prints wall
seconds, simulated seconds and physics steps of the wiping worlds, the ratio of the
campaign's wall time to bare ``stepSimulation`` of the wiping scene for the same number
of steps (measured in the same run, right after), and the process's peak memory.

Targets (issue 14): <= 60 s wall for the 12 objects (aim 45) and <= 1 GiB peak memory.

    python bench/campaign.py [--objects a,b,...] [--seed 0]
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from baseline import bare_stepping_s  # noqa: E402

from bootstrap.catalog import TABLE_I_ORDER, load_catalog  # noqa: E402
from bootstrap.cycle.engine import campaign_summary, run_objects  # noqa: E402
from bootstrap.sim.world import WorldConfig  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default=",".join(TABLE_I_ORDER))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    catalog = load_catalog()
    objects = args.objects.split(",")
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        run = Path(tmp) / "run"
        started = time.perf_counter()
        rows = run_objects(run, catalog, objects, args.seed)
        wall = time.perf_counter() - started
        summary = campaign_summary(run, rows, wall)
    from bootstrap.sim import render_server as rs

    if rs._SERVER is not None:
        rs._SERVER.close()  # so that its peak memory is counted among the children
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    server_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0  # the render server, once it has exited
    bare = bare_stepping_s(catalog["sponge_s"], WorldConfig(), summary["physics_steps"])
    print(f"campaign of {len(objects)} objects, seed {args.seed}")
    print(f"wall time                 {wall:7.1f} s   (target <= 60 s, aim 45)")
    print(f"simulated time            {summary['sim_s']:7.1f} s   ({summary['sim_s'] / wall:.1f}x real time)")
    print(f"physics steps             {summary['physics_steps']:7d}")
    print(f"bare stepSimulation       {bare:7.1f} s   for the same steps (sponge_s pressing)")
    print(f"ratio wall / bare physics {wall / bare:7.2f}   (includes probes, camera frames, model fits)")
    print(f"peak memory               {peak_mib:7.0f} MiB (target <= 1024), render server {server_mib:.0f} MiB")


if __name__ == "__main__":
    main()
