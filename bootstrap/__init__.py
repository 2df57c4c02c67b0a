"""wipe-bootstrap: structural bootstrapping of robotic wiping in PyBullet simulation.

The analysis API (`bootstrap.api`) is reachable from the package: ``bootstrap.load_run``,
``bootstrap.load_sweep``, ``bootstrap.run_campaign`` and ``bootstrap.run_sweep``.  It is
imported on first use (a module ``__getattr__``), so ``import bootstrap`` stays cheap.
"""

__version__ = "0.3.0"

API: tuple[str, ...] = ("load_run", "load_sweep", "run_campaign", "run_sweep")
"""Names of `bootstrap.api` that the package exposes."""


def __getattr__(name: str):
    if name in API:
        from bootstrap import api

        return getattr(api, name)
    raise AttributeError(f"module 'bootstrap' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *API])
