"""The settings a sweep can fix or vary, and how they map onto a campaign.

A setting is named by a key:

* ``seed`` (an integer >= 0), ``objects`` (an object order, `ORDERS`, or the name of a
  list of the spec's ``[lists]``) and ``catalog`` (a directory of object TOML files);
* ``surface`` (short for ``world.surface``);
* any field of `ExperimentConfig` by its dotted name: ``sensor``, ``features``,
  ``cycle.max_periods``, ``models.amplitude.C``, ``grasp.enabled``, ... (every top-level
  field that is a plain value, such as ``sensor``, is its own key).  ``features`` brings
  its feature set's model settings (`ExperimentConfig.with_features`), which
  ``models.*`` keys then override.

Values of config keys are checked by the config itself (`ExperimentConfig.from_dict`:
the field's type and the record's own rules), so a new field of `ExperimentConfig`
is a sweep key without a change here.  A sweep's campaigns start from `SWEEP_BASE`,
which differs from the default config in one setting: the grasp-pose model is on.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import typing
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from bootstrap.catalog import TABLE_I_ORDER
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.errors import BadInput
from bootstrap.models.features import FEATURES
from bootstrap.records import RecordError, describe
from bootstrap.seeding import stage_rng
from bootstrap.sim.grasp import GraspPoseModel
from bootstrap.surfaces import get_surface

SWEEP_BASE = replace(ExperimentConfig(), grasp=GraspPoseModel(enabled=True))
"""The configuration a sweep's campaigns start from: the default, with the grasp-pose model on."""

OWN_KEYS: tuple[str, ...] = ("seed", "objects", "catalog")
"""Keys that are not fields of `ExperimentConfig`."""

ALIASES: dict[str, str] = {"surface": "world.surface"}
"""Short keys for config fields."""

ORDERS: tuple[str, ...] = ("paper", "reverse", "shuffle:K")
"""Object orders over Table I's 12 objects: the paper's, its reverse, a shuffle seeded by K."""

_SHUFFLE = re.compile(r"shuffle:(\d{1,100})")


@cache
def config_keys() -> tuple[str, ...]:
    """Every dotted name of a plain-valued field of `ExperimentConfig` (its sections walked)."""
    keys: list[str] = []

    def walk(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        for field in dataclasses.fields(cls):
            kind = hints[field.name]
            if dataclasses.is_dataclass(kind):
                walk(kind, f"{prefix}{field.name}.")
            else:
                keys.append(f"{prefix}{field.name}")

    walk(ExperimentConfig, "")
    return tuple(keys)


def setting_keys() -> tuple[str, ...]:
    """Every key a sweep accepts: `OWN_KEYS`, the aliases and `config_keys`."""
    return (*OWN_KEYS, *ALIASES, *config_keys())


def brief(value: Any) -> str:
    """A spec's value for a message: `bootstrap.records.describe`, cut at 80 characters."""
    return describe(value, 80)


def check_key(key: str, where: str) -> str:
    """``key`` if a sweep accepts it; `BadInput` listing the valid ones (close names first) otherwise."""
    if key in OWN_KEYS or key in ALIASES or key in config_keys():
        return key
    section = key.rsplit(".", 1)[0] + "." if "." in key else ""
    siblings = [k for k in config_keys() if section and k.startswith(section)]
    valid = siblings or [*OWN_KEYS, *ALIASES, *[k for k in config_keys() if "." not in k], "or a dotted setting such as cycle.max_periods"]
    close = difflib.get_close_matches(key, setting_keys(), n=3, cutoff=0.6)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    raise BadInput(f"{where}: unknown setting {key!r}: {hint}valid: {', '.join(valid)}")


def _nested(key: str, value: Any) -> dict[str, Any]:
    head, _, rest = key.partition(".")
    return {head: _nested(rest, value) if rest else value}


def _merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for name, value in extra.items():
        merged[name] = _merge(merged[name], value) if isinstance(value, Mapping) and isinstance(merged.get(name), dict) else value
    return merged


def experiment_for(
    settings: Mapping[str, Any], where: str = "sweep", base: ExperimentConfig = SWEEP_BASE
) -> ExperimentConfig:
    """``base`` with every config key of ``settings`` applied; `BadInput` naming the key and value.

    Keys of `OWN_KEYS` are skipped; ``where`` names the source in messages (a file and table).
    """
    features = settings.get("features", base.features)
    if features != base.features and features in FEATURES:  # a feature set brings its model settings
        base = base.with_features(features)
    data = base.to_dict()
    for key, value in settings.items():
        if key in OWN_KEYS:
            continue
        path = ALIASES.get(key, key)
        data = _merge(data, _nested(path, value))
        try:
            config = ExperimentConfig.from_dict(data, "experiment")
        except RecordError as error:
            reason = str(error).rsplit(": ", 1)[-1]  # the rule, without the record's field path
            raise BadInput(f"{where}: {key} = {brief(value)}: {reason}") from None
    config = ExperimentConfig.from_dict(data, "experiment")
    get_surface(config.surface, f"{where}: surface =")
    return config


def check_seed(value: Any, where: str) -> int:
    """A seed: an integer >= 0."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise BadInput(f"{where}: seed = {brief(value)}: must be an integer >= 0")
    return value


MAX_POINTS = 10_000
"""The most points one sweep may have: a sanity bound (a paper campaign takes minutes, so
10,000 points are weeks of one machine), checked before its manifest is written."""


def seed_values(value: Any, where: str) -> tuple[int, ...]:
    """The seeds of a grid: a list of integers >= 0, or an inclusive range ``"A..B"`` of at most `MAX_POINTS`.

    A range's bounds have at most 100 digits each (more could not even name a run folder).
    """
    if isinstance(value, str):
        match = re.fullmatch(r"\s*(\d+)\s*\.\.\s*(\d+)\s*", value)
        if match is not None and max(len(match[1]), len(match[2])) > 100:
            raise BadInput(f"{where}: seed = {brief(value)}: a bound of more than 100 digits")
        if match is None or int(match[1]) > int(match[2]):
            raise BadInput(f"{where}: seed = {brief(value)}: must be a list of integers >= 0 or a range \"A..B\" with A <= B")
        count = int(match[2]) - int(match[1]) + 1
        if count > MAX_POINTS:
            raise BadInput(f"{where}: seed = {brief(value)}: {count:,} seeds; a sweep has at most {MAX_POINTS:,} points")
        return tuple(range(int(match[1]), int(match[2]) + 1))
    if not isinstance(value, list) or not value:
        raise BadInput(f"{where}: seed = {brief(value)}: must be a list of integers >= 0 or a range \"A..B\" with A <= B")
    return tuple(check_seed(item, where) for item in value)


def check_objects(value: Any, lists: Mapping[str, tuple[str, ...]], where: str) -> str:
    """An object setting: one of `ORDERS` (``shuffle:K`` with an integer K) or a name of ``lists``."""
    if isinstance(value, str) and (is_builtin_order(value) or value in lists):
        return value
    named = f"; or a list of [lists]: {', '.join(lists)}" if lists else "; or the name of a list in [lists]"
    raise BadInput(f"{where}: objects = {brief(value)}: must be {', '.join(ORDERS)} (K an integer >= 0){named}")


def is_builtin_order(name: str) -> bool:
    """Whether ``name`` is one of `ORDERS` (paper, reverse, shuffle:K), which a list of the spec may not be named."""
    return name in ("paper", "reverse") or _SHUFFLE.fullmatch(name) is not None


def object_order(value: str, lists: Mapping[str, tuple[str, ...]]) -> tuple[str, ...]:
    """The object ids an ``objects`` setting names, in the order the campaign takes them.

    ``shuffle:K`` permutes Table I's order with a generator seeded by K alone, so the
    same K gives the same order in every sweep and for every seed.
    """
    if value in lists:
        return tuple(lists[value])
    if value == "paper":
        return TABLE_I_ORDER
    if value == "reverse":
        return TABLE_I_ORDER[::-1]
    match = _SHUFFLE.fullmatch(value)
    if match is None:
        raise ValueError(f"objects = {value!r}: not an order or a list name")
    permutation = stage_rng(int(match[1]), "objects", "shuffle").permutation(len(TABLE_I_ORDER))
    return tuple(TABLE_I_ORDER[int(i)] for i in np.asarray(permutation))


def check_catalog(value: Any, base: Path, where: str) -> str:
    """A catalog directory (relative paths from ``base``, the spec's folder), as an absolute path.

    Only its form is checked here; `bootstrap.sweep.spec` reads the directory once the spec's objects are known.
    """
    if not isinstance(value, str) or not value.strip():
        raise BadInput(f"{where}: catalog = {brief(value)}: must be a directory path (a string)")
    path = Path(value).expanduser()
    return str(path if path.is_absolute() else (base / path).resolve())
