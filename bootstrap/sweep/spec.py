"""The sweep specification: a TOML file with a grid, fixed settings and named object lists.

::

    [grid]                      # every combination is one campaign (a point)
    seed = "0..4"               # a list [0, 1, 2] or an inclusive range "A..B"
    sensor = ["camera", "haptic"]

    [fixed]                     # settings of every point
    surface = "wood"
    catalog = "objects"         # relative to this file; default: the shipped catalog
    cycle.max_periods = 8

    [lists]                     # object lists that ``objects`` may name
    three = ["sponge_s", "foam", "metal_can"]

Keys are those of `bootstrap.sweep.settings`; every key and value is checked when the
file is read, with one line naming the file, the key, the value and what is allowed,
before anything is written: the run configuration's values by the configuration's own
ranges, and each catalog (that it exists and holds the reference object and every
object the points and the lists name) by reading it.  A point checks its catalog again
where it runs (it may have changed since).  `EXAMPLE_SPEC` is the commented example
that ``bootstrap sweep init FILE`` writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from bootstrap.catalog import DEFAULT_CATALOG_DIR, check_reference, load_catalog, read_toml
from bootstrap.cycle.results import campaign_objects
from bootstrap.errors import BadInput
from bootstrap.files import check_output_file, write_atomically
from bootstrap.records import flatten
from bootstrap.sweep.settings import (
    MAX_POINTS,
    ORDERS,
    brief,
    check_catalog,
    check_key,
    check_objects,
    check_seed,
    experiment_for,
    is_builtin_order,
    object_order,
    seed_values,
)

SECTIONS: tuple[str, ...] = ("grid", "fixed", "lists")
"""The tables of a spec file."""

DEFAULTS: dict[str, Any] = {"seed": 0, "objects": "paper", "catalog": str(DEFAULT_CATALOG_DIR)}
"""Values of the sweep's own keys that neither the grid nor the fixed settings give."""


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep specification.

    Attributes
    ----------
    grid : key -> the values it takes, in the file's order (seed last).
    fixed : key -> the one value of every point (`DEFAULTS` filled in).
    lists : name -> object ids, the lists ``objects`` may name.
    source : the file it was read from (for messages).
    """

    grid: dict[str, tuple[Any, ...]]
    fixed: dict[str, Any]
    lists: dict[str, tuple[str, ...]]
    source: str = "sweep spec"

    def to_dict(self) -> dict[str, Any]:
        """JSON form, as the manifest stores it: grid (lists), fixed, lists."""
        return {
            "grid": {key: list(values) for key, values in self.grid.items()},
            "fixed": dict(self.fixed),
            "lists": {name: list(ids) for name, ids in self.lists.items()},
        }


def _check_value(key: str, value: Any, lists: Mapping[str, tuple[str, ...]], base: Path, where: str) -> Any:
    """One value of ``key``, checked (the config's keys through `experiment_for`)."""
    if key == "seed":
        return check_seed(value, where)
    if key == "objects":
        return check_objects(value, lists, where)
    if key == "catalog":
        return check_catalog(value, base, where)
    experiment_for({key: value}, where)
    return value


def _lists(table: Any, where: str) -> dict[str, tuple[str, ...]]:
    if not isinstance(table, dict):
        raise BadInput(f"{where}: must be a table of name = [object ids]")
    lists: dict[str, tuple[str, ...]] = {}
    for name, ids in table.items():
        if is_builtin_order(name):
            raise BadInput(f"{where}.{name}: the name of a built-in order ({', '.join(ORDERS)}); give the list another name")
        if not isinstance(ids, list) or not ids or not all(isinstance(i, str) for i in ids):
            raise BadInput(f"{where}.{name} = {brief(ids)}: must be a non-empty list of object ids")
        if len(set(ids)) != len(ids):
            raise BadInput(f"{where}.{name} = {brief(ids)}: names an object twice")
        lists[name] = tuple(ids)
    return lists


def _check_catalogs(
    grid: Mapping[str, tuple[Any, ...]], fixed: Mapping[str, Any], lists: Mapping[str, tuple[str, ...]], source: str
) -> None:
    """Each catalog exists and holds the reference object and every point's objects; a list no point takes is in one of them."""
    catalogs = grid.get("catalog", (fixed.get("catalog"),))
    orders = grid.get("objects", (fixed.get("objects"),))
    option = f"{source} [{'grid' if 'catalog' in grid else 'fixed'}]: catalog ="
    known: dict[str, Any] = {}
    for directory in catalogs:
        objects = load_catalog(directory, option)
        check_reference(objects, directory, option)
        known.update(objects)
        for order in orders:
            given = f"{source} [lists].{order}" if order in lists else f"{source}: objects = {brief(order)}"
            in_catalog = f" (catalog {directory})" if len(catalogs) > 1 else ""
            campaign_objects(objects, object_order(order, lists), given + in_catalog)
    for name, ids in lists.items():
        if name not in orders:
            campaign_objects(known, ids, f"{source} [lists].{name}")


def parse_spec(data: Mapping[str, Any], source: str, base: Path) -> SweepSpec:
    """Check a decoded spec (``source`` names it in messages; relative catalogs are taken from ``base``)."""
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise BadInput(f"{source}: unknown table or key {unknown[0]!r}: a spec has {', '.join(f'[{s}]' for s in SECTIONS)}")
    for section in ("grid", "fixed"):
        if not isinstance(data.get(section, {}), dict):
            raise BadInput(f"{source}: {section} must be a table ([{section}])")
    lists = _lists(data.get("lists", {}), f"{source} [lists]")
    # TOML reads a dotted key (cycle.max_periods = 4) as nested tables: back to dotted names.
    grid_table = flatten(data.get("grid", {}))
    fixed_table = flatten(data.get("fixed", {}))
    if not grid_table and not fixed_table:  # an empty file would run the default campaign as a "sweep"
        raise BadInput(f"{source}: no settings: give [grid] (for one, seed = \"0..4\") or [fixed] "
                       "(write an example with `bootstrap sweep init FILE`)")
    grid: dict[str, tuple[Any, ...]] = {}
    for key, values in grid_table.items():
        where = f"{source} [grid]"
        check_key(key, where)
        if key in fixed_table:
            raise BadInput(f"{source}: {key} is both in [grid] and in [fixed]: give it in one of them")
        if key == "seed":
            items = seed_values(values, where)
        else:
            if not isinstance(values, list) or not values:
                raise BadInput(f"{where}: {key} = {brief(values)}: a grid key takes a non-empty list of values")
            items = tuple(_check_value(key, value, lists, base, where) for value in values)
        if len(set(map(repr, items))) != len(items):
            raise BadInput(f"{where}: {key} = {brief(values)}: names a value twice")
        grid[key] = items
    fixed: dict[str, Any] = {}
    for key, value in fixed_table.items():
        where = f"{source} [fixed]"
        check_key(key, where)
        fixed[key] = _check_value(key, value, lists, base, where)
    count = math.prod(len(values) for values in grid.values())
    if count > MAX_POINTS:
        sizes = " x ".join(f"{len(values)} {key}" for key, values in grid.items())
        raise BadInput(f"{source} [grid]: {sizes} make {count:,} points; a sweep has at most {MAX_POINTS:,} (split it into several)")
    for key, value in DEFAULTS.items():
        if key not in grid and key not in fixed:
            fixed[key] = value
    # The fixed and grid settings together must make a valid config (rules across fields).
    experiment_for({**fixed, **{key: values[0] for key, values in grid.items()}}, source)
    _check_catalogs(grid, fixed, lists, source)
    if "seed" in grid:  # seed last: a point's name lists its condition first
        grid["seed"] = grid.pop("seed")
    return SweepSpec(grid, fixed, lists, source)


def load_spec(path: Path | str) -> SweepSpec:
    """Read and check a spec file; `BadInput` (one line: file, key, value, what is allowed)."""
    path = Path(path)
    if path.is_dir():
        raise BadInput(f"{path}: a folder, not a spec file (TOML; write an example with `bootstrap sweep init FILE`)")
    if not path.is_file():
        raise BadInput(f"{path}: no such spec file (write an example with `bootstrap sweep init {path}`)")
    data = read_toml(path, str(path), "sweep spec")
    return parse_spec(data, str(path), path.parent.resolve())


EXAMPLE_SPEC = '''\
# A wipe-bootstrap sweep: every combination of the [grid] is one campaign (a "point"),
# run in its own folder under the sweep's --out DIR.  Run it with
#   bootstrap sweep run THIS_FILE --out runs/my_sweep
# and again to resume; `bootstrap sweep table runs/my_sweep` aggregates over seeds.

[grid]
# Seeds: a list [0, 1, 2] or an inclusive range "A..B".  Seeds may be added later to
# the same --out DIR (only the new points run); any other change is refused.
seed = "0..4"
# Effect sensor the cycle learns from: camera or haptic.
sensor = ["camera", "haptic"]
# Any setting below may be varied here instead, e.g.
#   surface = ["wood", "glass"]
#   features = ["paper", "press"]
#   objects = ["paper", "reverse", "shuffle:1"]
#   models.amplitude.C = [10.0, 50.0]
#   cycle.max_periods = [6, 8]

[fixed]
# Table surface: wood or glass.
surface = "wood"
# Object order: paper (Table I, sponge_s first), reverse, shuffle:K (seeded by K), or
# the name of a list in [lists].
objects = "paper"
# Directory of object TOML files, relative to this file (default: the shipped catalog).
# catalog = "objects"
# How the object sits in the hand: a seeded grasp per trial (on by default in sweeps).
grasp.enabled = true
# Any field of the run's configuration by its dotted name, e.g.
#   cycle.max_periods = 8
#   models.amplitude.gamma = 0.5
#   wipe.force_target_n = 25.0

[lists]
# Named object lists, in the order the campaign takes them.
three = ["sponge_s", "foam", "metal_can"]
'''
"""The commented example spec that `bootstrap sweep init FILE` writes (it parses to a valid spec)."""


def write_example(path: Path | str) -> Path:
    """Write `EXAMPLE_SPEC` to ``path`` atomically; `BadInput` if it exists (a symlink too) or cannot be written."""
    path = Path(path)
    if path.exists() or path.is_symlink():
        raise BadInput(f"{path}: exists; choose another file (sweep init never overwrites)")
    write_atomically(check_output_file("FILE", path), EXAMPLE_SPEC.encode("utf-8"))
    return path
