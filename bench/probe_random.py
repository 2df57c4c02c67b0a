"""The probe on objects nobody tuned it on: seeded random catalog objects of every shape.

Writes ``--count`` random objects as catalog files into a temporary folder (shape
uniform over box, cylinder, sphere and tube; sizes 40-200 mm, the height 50-150 mm, a
tube's inner diameter 20-80 % of its outer; Young's modulus log-uniform over
``--moduli``), loads them through the catalog's validation and probes each.  Prints each
object's s and h or its one-line failure, the share measured, the height error, and the
Spearman rank correlation of s with the modulus among the measured objects (a
softer body must measure a larger s; expect a strongly negative figure).  With
``--write DIR`` it only writes the catalog files into DIR (a catalog for ``--catalog``)
and probes nothing.

    python bench/probe_random.py [--count 40] [--seed 7] [--moduli 1e4,1e10] [--write DIR]
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import tempfile
from pathlib import Path

from scipy.stats import spearmanr

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import load_catalog  # noqa: E402
from bootstrap.skills.probe import probe_object  # noqa: E402


def random_object(rng: random.Random, object_id: str, log_moduli: tuple[float, float]) -> str:
    """One catalog file's text: a random shape, size and modulus (mass, friction, efficacy fixed)."""
    shape = rng.choice(["box", "cylinder", "sphere", "tube"])
    height = rng.uniform(50.0, 150.0)
    if shape == "box":
        size = [rng.uniform(40.0, 200.0), rng.uniform(40.0, 200.0), height]
    elif shape == "cylinder":
        size = [rng.uniform(40.0, 200.0), height]
    elif shape == "sphere":
        size = [rng.uniform(50.0, 150.0)]
    else:
        outer = rng.uniform(50.0, 200.0)
        size = [outer, outer * rng.uniform(0.2, 0.8), height]
    modulus = 10.0 ** rng.uniform(*log_moduli)
    sizes = ", ".join(f"{v:.1f}" for v in size)
    return (
        f'name = "{object_id}"\nshape = "{shape}"\nsize_mm = [{sizes}]\nmass_kg = 0.2\n'
        f"youngs_modulus_pa = {modulus:.3g}\npoisson_ratio = 0.3\nfriction = 0.6\ncleaning_efficacy = 0.5\n"
    )


def random_options(doc: str, count: int, seed: int, writable: bool = False) -> argparse.Namespace:
    """The command line of a random-object bench: ``--count``, ``--seed`` and ``--moduli`` (and ``--write`` when ``writable``)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--count", type=int, default=count)
    parser.add_argument("--seed", type=int, default=seed)
    parser.add_argument("--moduli", default="1e4,1e10", help="low,high Young's modulus (Pa), drawn log-uniform")
    if writable:
        parser.add_argument("--write", type=Path, metavar="DIR", help="only write the objects' catalog files into DIR (made if needed)")
    return parser.parse_args()


def write_random_objects(folder: Path, args: argparse.Namespace) -> list[str]:
    """Write ``args.count`` random objects into ``folder`` (ids ``random_000`` ...); their ids."""
    low, high = (math.log10(float(v)) for v in args.moduli.split(","))
    rng = random.Random(args.seed)
    ids = [f"random_{i:03d}" for i in range(args.count)]
    for object_id in ids:
        (folder / f"{object_id}.toml").write_text(random_object(rng, object_id, (low, high)))
    return ids


def main() -> None:
    args = random_options(__doc__, count=40, seed=7, writable=True)
    if args.count < 1:
        raise SystemExit(f"--count {args.count}: must be >= 1")
    if args.write is not None:
        args.write.mkdir(parents=True, exist_ok=True)
        ids = write_random_objects(args.write, args)
        print(f"wrote {len(ids)} objects ({ids[0]} to {ids[-1]}) into {args.write}")
        return
    with tempfile.TemporaryDirectory(prefix="probe-random-") as folder:
        write_random_objects(Path(folder), args)
        catalog = load_catalog(folder)
    measured, failed, height_errors, walls = [], [], [], []
    for object_id, spec in sorted(catalog.items()):
        label = f"{object_id} {spec.shape.value:8s} {list(spec.size_mm)} E={spec.youngs_modulus_pa:.2g} Pa"
        try:
            result = probe_object(spec)
        except Exception as error:  # a failure is a figure here: count it and show its line
            failed.append(object_id)
            print(f"{label}: FAILED {error}")
            continue
        measured.append((spec.youngs_modulus_pa, result.softness_m))
        height_errors.append(abs(result.height_mm - spec.height_mm))
        walls.append(result.wall_s)
        print(f"{label}: s = {result.softness_m:.5f} m, h = {result.height_mm:.2f} mm, {result.wall_s:.2f} s")
    print(f"measured {len(measured)} of {len(catalog)} (seed {args.seed}, moduli {args.moduli} Pa)")
    if measured:
        rho = spearmanr([e for e, _ in measured], [s for _, s in measured]).statistic
        print(f"max |h error| {max(height_errors):.2f} mm; median wall {statistics.median(walls):.2f} s per probe")
        print(f"Spearman rank correlation of s with E over the measured: {rho:.3f}")


if __name__ == "__main__":
    main()
