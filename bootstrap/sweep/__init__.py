"""Sweeps: many campaigns over a grid of seeds and settings, on a local process pool or a Ray cluster.

A TOML spec (`spec`) names a grid and fixed settings (`settings`: the keys and how they
map onto `ExperimentConfig`); each combination is a point (`grid`), one campaign in its
own run folder; the sweep's folder keeps a manifest and every point's truthful status
(`manifest`); the engines (`local`, `ray_engine`) run the points (`task`), `runner`
drives them, and `aggregate` summarises the results over seeds.
"""

WORKERS_ALLOWED = "an integer >= 1"
"""What ``sweep run --workers`` may be, as its message says it (here, where the CLI reads it without the engines)."""
