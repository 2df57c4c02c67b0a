"""Benchmark of the softness and height probe over the catalog (issue 3).

Prints, per object, the probe's wall time (median over ``--repeats`` runs), the measured
softness s and height h against the paper's Table I with relative errors, then the median
wall time per object (target: <= 2 s on the 2-core machine) and the Spearman rank
correlation of s (and of h) with Table I.  With ``--catalog`` (e.g. examples/objects)
objects outside Table I are probed as well; they have no Table I figures, and their
Young's modulus is shown instead (a stiff body measures s near 0, a rigid body's).

    python bench/probe.py [--repeats 1] [--objects sponge_s foam ...] [--catalog DIR]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import pandas as pd
from scipy.stats import spearmanr

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.catalog import TABLE_I_ORDER, load_catalog  # noqa: E402
from bootstrap.sim.softbody_probe import ProbeSetup  # noqa: E402
from bootstrap.skills.probe import GRIP_FORCES_N, TABLE_I_SOFTNESS_M, probe_object  # noqa: E402

TARGET_MEDIAN_WALL_S = 2.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--objects", nargs="*", default=None)
    parser.add_argument("--catalog", type=Path, default=None, help="probe this catalog's objects too (default: the shipped one only)")
    args = parser.parse_args()
    catalog = load_catalog()
    extra = {} if args.catalog is None else load_catalog(args.catalog)
    catalog = {**catalog, **extra}
    if args.objects is None:
        args.objects = [*TABLE_I_ORDER, *(o for o in extra if o not in TABLE_I_ORDER)]
    setup = ProbeSetup()
    print(
        f"grip forces {GRIP_FORCES_N} N, pads {setup.pad_size_mm} mm, dt {setup.timestep_s * 1000:g} ms, "
        f"<= {setup.max_nodes_per_axis} nodes per axis, inertia x{setup.inertia_scale:g}"
    )
    rows = []
    for object_id in args.objects:
        spec = catalog[object_id]
        results = [probe_object(spec, setup=setup) for _ in range(args.repeats)]
        result = results[0]
        paper_s = TABLE_I_SOFTNESS_M.get(object_id, float("nan"))
        rows.append(
            {
                "object": object_id,
                "E_pa": spec.youngs_modulus_pa,
                "wall_s": statistics.median(r.wall_s for r in results),
                "s_m": result.softness_m,
                "s_table_m": paper_s,
                "s_err": result.softness_m / paper_s - 1.0,
                "h_mm": result.height_mm,
                "h_table_mm": spec.height_mm,
                "h_err_mm": result.height_mm - spec.height_mm,
                "repeatable": all(
                    (r.softness_m, r.height_mm) == (result.softness_m, result.height_mm) for r in results
                ),
            }
        )
        print(f"  {object_id}: {rows[-1]['wall_s']:.2f} s", file=sys.stderr, flush=True)
    table = pd.DataFrame(rows).set_index("object")
    formats = {
        "E_pa": "{:.2g}".format,
        "wall_s": "{:.2f}".format,
        "s_m": "{:.5f}".format,
        "s_table_m": "{:.5f}".format,
        "s_err": "{:+.1%}".format,
        "h_mm": "{:.2f}".format,
        "h_table_mm": "{:.1f}".format,
        "h_err_mm": "{:+.2f}".format,
    }
    print(table.to_string(formatters=formats))
    median = table["wall_s"].median()
    verdict = "meets" if median <= TARGET_MEDIAN_WALL_S else "MISSES"
    print(f"median probe wall time: {median:.2f} s per object ({verdict} the {TARGET_MEDIAN_WALL_S:g} s target)")
    paper = table.dropna(subset=["s_table_m"])
    print(f"max |s error| (Table I objects): {paper['s_err'].abs().max():.1%}; max |h error|: {table['h_err_mm'].abs().max():.2f} mm")
    if len(paper) >= 3:
        rho_s = spearmanr(paper["s_m"], paper["s_table_m"]).statistic
        rho_h = spearmanr(paper["h_mm"], paper["h_table_mm"]).statistic
        print(f"Spearman rank correlation with Table I: s {rho_s:.3f}, h {rho_h:.3f}")


if __name__ == "__main__":
    main()
