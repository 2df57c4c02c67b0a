"""The wiping skill on objects nobody tuned it on: `bootstrap wipe` over seeded random catalog objects.

Writes ``--count`` random objects (`probe_random.write_random_objects`: every shape, sizes
40-200 mm, heights 50-150 mm, Young's modulus log-uniform over ``--moduli``) beside the
reference sponge, then runs ``bootstrap wipe OBJECT --periods 8 --json`` on each as a
user would (a new tool's haptic model is calibrated first from camera-observed trials).
Prints per object the exit code, the periods run, the amplitude, the last period's mean
force and share in band (target 25 +- 2.5 N), and the true and camera dirt levels at the
end; then how many exited 0, how many ended with the force in band for at least half
of the last period's contact samples, and the camera's final error against the truth.

    python bench/wipe_random.py [--count 16] [--seed 11] [--moduli 1e4,1e10]
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bootstrap.catalog import DEFAULT_CATALOG_DIR, REFERENCE_OBJECT  # noqa: E402
from probe_random import random_options, write_random_objects  # noqa: E402


def main() -> None:
    args = random_options(__doc__, count=16, seed=11)
    exited_ok = settled = 0
    camera_errors: list[float] = []
    with tempfile.TemporaryDirectory(prefix="wipe-random-") as folder:
        catalog = Path(folder)
        shutil.copy(DEFAULT_CATALOG_DIR / f"{REFERENCE_OBJECT}.toml", catalog)
        ids = write_random_objects(catalog, args)
        for object_id in ids:
            described = " ".join(line.split(" = ")[1] for line in (catalog / f"{object_id}.toml").read_text().splitlines()[1:5])
            command = [sys.executable, str(ROOT / "cli.py"), "wipe", object_id, "--catalog", folder, "--periods", "8", "--json"]
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                print(f"{object_id} {described}: exit {done.returncode}: {done.stderr.strip().splitlines()[-1]}")
                continue
            exited_ok += 1
            result = json.loads(done.stdout)
            last = result["per_period"][-1]
            settled += last["force_in_band"] >= 0.5
            camera = result.get("dirt_camera")
            if camera is not None:
                camera_errors.append(abs(camera - result["dirt_truth"]))
            print(
                f"{object_id} {described}: {len(result['per_period'])} periods, a = {result['amplitude']:.3f}, "
                f"last period {last['force_mean_n']:.1f} N, {last['force_in_band']:.0%} in band; "
                f"d_truth {result['dirt_truth_start']:.3f} -> {result['dirt_truth']:.3f}, "
                f"camera {'-' if camera is None else f'{camera:.3f}'}"
            )
    print(f"exit 0: {exited_ok} of {args.count}; force in band for >= 50 % of the last period: {settled} of {exited_ok}")
    if camera_errors:
        print(f"|camera - truth| at the end: median {statistics.median(camera_errors):.3f}, worst {max(camera_errors):.3f}")


if __name__ == "__main__":
    main()
