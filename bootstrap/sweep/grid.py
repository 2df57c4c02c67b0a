"""A sweep's points: every combination of its grid, each named after its settings.

A point's name is its grid settings in the spec's order (seed last), ``key-value``
joined by ``__``, e.g. ``sensor-camera__seed-3``: it depends only on the point's own
values, so adding seeds to a grid names the new points and leaves the old names alone.
Its run folder is ``runs/<name>`` under the sweep's folder.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bootstrap.errors import BadInput
from bootstrap.sweep.settings import object_order
from bootstrap.sweep.spec import SweepSpec

RUNS_DIR_NAME = "runs"
"""Folder of the points' run folders inside a sweep's folder."""

MAX_NAME_BYTES = 200
"""Longest point name (UTF-8 bytes): a run folder's name, with room beside the file system's 255
for the hidden temporary names written next to it (`bootstrap.files.temporary_name`)."""

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class Point:
    """One campaign of a sweep: its name, its settings (grid and fixed) and its objects in order."""

    name: str
    settings: dict[str, Any]
    objects: tuple[str, ...]

    @property
    def run(self) -> str:
        """The run folder, relative to the sweep's folder."""
        return f"{RUNS_DIR_NAME}/{self.name}"

    @property
    def seed(self) -> int:
        """The point's seed (its ``seed`` setting)."""
        return int(self.settings["seed"])


def name_part(key: str, value: Any) -> str:
    """``key-value`` as a file-name part: a catalog by its folder's name, other values as written."""
    if key == "catalog":
        text = Path(value).name
    elif isinstance(value, bool):
        text = "true" if value else "false"
    else:
        text = str(value)
    return f"{key}-{_UNSAFE.sub('-', text).strip('-') or 'x'}"


def points(spec: SweepSpec) -> list[Point]:
    """Every point of the grid, in order (the last grid key varies fastest).

    Raises `BadInput` when two values of a key give the same name part (two catalogs in
    folders of the same name, say).
    """
    keys = list(spec.grid)
    for key in keys:
        parts = [name_part(key, value) for value in spec.grid[key]]
        if len(set(parts)) != len(parts):
            raise BadInput(f"{spec.source} [grid]: {key} = {list(spec.grid[key])!r}: two values give the same run name; rename one")
    found = []
    for combination in itertools.product(*(spec.grid[key] for key in keys)):
        chosen = dict(zip(keys, combination))
        settings = {**spec.fixed, **chosen}
        name = "__".join(name_part(key, chosen[key]) for key in keys) or "single"
        if len(name.encode("utf-8")) > MAX_NAME_BYTES:
            raise BadInput(
                f"{spec.source} [grid]: the point {name[:60]}... would name a run folder of "
                f"{len(name.encode('utf-8'))} bytes, more than a file name takes ({MAX_NAME_BYTES}); "
                "use shorter values (a seed of at most 20 digits, a catalog folder of a short name) or fewer grid keys"
            )
        found.append(Point(name, settings, object_order(settings["objects"], spec.lists)))
    return found
