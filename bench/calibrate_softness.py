"""Calibrate the catalog's Young's moduli so that the softness probe measures Table I's s.

For each object, bisection on log E with the probe itself (s falls monotonically as E
grows): the bracket is found by doubling or halving E from the catalog's value, then
halved until the probe's s is within ``--rtol`` of Table I's (or the bracket is
narrower than 0.5 %).  A probe whose soft body collapses counts as "too soft".  The E
found is rounded to three significant digits and probed once more: that is the value
reported (and written with ``--write``).

Prints one row per object: E found, measured s and Table I's s with the relative error,
measured h against Table I's, probes used.

    python bench/calibrate_softness.py [--objects sponge_s foam] [--rtol 0.005] [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import TABLE_I_ORDER, load_catalog  # noqa: E402
from bootstrap.errors import ControlError  # noqa: E402
from bootstrap.skills.probe import TABLE_I_SOFTNESS_M, probe_object  # noqa: E402

MODULUS_LINE = re.compile(r"^youngs_modulus_pa\s*=.*$", re.MULTILINE)


def measured_softness(spec, youngs_modulus_pa: float) -> float:
    """The probe's s (m) for the object with the given E; inf where the body collapses."""
    try:
        return probe_object(dataclasses.replace(spec, youngs_modulus_pa=youngs_modulus_pa)).softness_m
    except ControlError:
        return math.inf


def calibrate(spec, target_m: float, rtol: float, max_probes: int = 40) -> tuple[float, int]:
    """E (Pa) at which the probe measures ``target_m``, and the number of probes used."""
    probes = 0

    def softness(modulus: float) -> float:
        nonlocal probes
        probes += 1
        return measured_softness(spec, modulus)

    modulus = spec.youngs_modulus_pa
    value = softness(modulus)
    if abs(value / target_m - 1.0) <= rtol:
        return modulus, probes
    # Bracket: s(soft) >= target >= s(stiff).
    if value > target_m:
        soft, stiff = modulus, modulus * 2.0
        while softness(stiff) > target_m:
            soft, stiff = stiff, stiff * 2.0
            if probes >= max_probes:
                raise RuntimeError(f"{spec.id}: no bracket up to E = {stiff:.3g} Pa")
    else:
        soft, stiff = modulus / 2.0, modulus
        while softness(soft) < target_m:
            soft, stiff = soft / 2.0, soft
            if probes >= max_probes:
                raise RuntimeError(f"{spec.id}: no bracket down to E = {soft:.3g} Pa")
    while probes < max_probes:
        middle = math.sqrt(soft * stiff)
        value = softness(middle)
        if abs(value / target_m - 1.0) <= rtol or stiff / soft < 1.005:
            return middle, probes
        if value > target_m:
            soft = middle
        else:
            stiff = middle
    return math.sqrt(soft * stiff), probes


def write_modulus(path: Path, modulus: float) -> None:
    """Replace the ``youngs_modulus_pa`` line of a catalog file."""
    text = path.read_text(encoding="utf-8")
    mantissa, exponent = f"{modulus:.2e}".split("e")
    new_line = f"youngs_modulus_pa = {mantissa}e{int(exponent)}"
    updated, count = MODULUS_LINE.subn(new_line, text)
    if count != 1:
        raise RuntimeError(f"{path}: expected one youngs_modulus_pa line, found {count}")
    path.write_text(updated, encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="*", default=list(TABLE_I_ORDER))
    parser.add_argument("--rtol", type=float, default=0.005)
    parser.add_argument("--write", action="store_true", help="write the E found into objects/*.toml")
    args = parser.parse_args()
    catalog = load_catalog()
    print(f"{'object':18s} {'E old (Pa)':>11s} {'E found (Pa)':>12s} {'s (m)':>9s} {'Table I':>9s} "
          f"{'err':>7s} {'h (mm)':>7s} {'Table I':>7s} {'probes':>6s}")
    for object_id in args.objects:
        spec = catalog[object_id]
        target = TABLE_I_SOFTNESS_M[object_id]
        found, probes = calibrate(spec, target, args.rtol)
        rounded = float(f"{found:.2e}")
        result = probe_object(dataclasses.replace(spec, youngs_modulus_pa=rounded))
        error = result.softness_m / target - 1.0
        print(
            f"{object_id:18s} {spec.youngs_modulus_pa:11.3g} {rounded:12.3g} {result.softness_m:9.5f} "
            f"{target:9.5f} {error:+7.1%} {result.height_mm:7.2f} {spec.height_mm:7.1f} {probes + 1:6d}",
            flush=True,
        )
        if args.write:
            write_modulus(spec.source, rounded)


if __name__ == "__main__":
    main()
