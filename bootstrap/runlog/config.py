"""The run's configuration: the settings a run is started with and resumed under.

A run's `RunConfig` is written into its log once, when the run is created.  Every
later open of the run compares the stored config with the requested one (`compare`)
and refuses a resume under different settings, because a resumed run must draw the
same numbers and fit the same models as an uninterrupted one.

Settings are named for messages and for `compare` as ``seed``, ``catalog`` (the
catalog contents hash), ``sensor``, ``package_version`` and ``parameters.<key>``
(nested parameter dicts as ``parameters.<key>.<subkey>``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from bootstrap.errors import BadInput

_FIELDS: tuple[str, ...] = ("seed", "catalog_hash", "sensor", "parameters", "package_version")

SETTING_NAMES: dict[str, str] = {
    "seed": "seed",
    "catalog_hash": "catalog",
    "sensor": "sensor",
    "package_version": "package_version",
}
"""Setting name used in messages for each scalar field of `RunConfig`."""


class _Absent:
    """Marker for a parameter that one config has and the other has not."""

    def __repr__(self) -> str:
        return "ABSENT"


ABSENT = _Absent()
"""Value of `RunConfig.settings` lookups for a parameter a config does not set."""


def _normalized_json(value: Any, where: str) -> Any:
    """Return ``value`` as it reads back from JSON (tuples become lists), or raise."""
    try:
        text = json.dumps(value, allow_nan=False, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise BadInput(f"{where}: not JSON-serializable ({exc})") from None
    return json.loads(text)


@dataclass(frozen=True)
class RunConfig:
    """Settings of one run, written into its log once (JSON).

    Parameters
    ----------
    seed
        The run's one seed (>= 0); every stage's randomness derives from it
        (`bootstrap.seeding.stage_seed`).
    catalog_hash
        Hash of the object catalog's contents (`bootstrap.catalog.catalog_hash`).
    sensor
        Effect sensor the cycle learns from (e.g. ``"camera"`` or ``"haptic"``).
    parameters
        Further settings of the run, JSON-able (str keys; numbers, strings, bools,
        None, lists and nested dicts).  Stored normalized: tuples become lists.
    package_version
        Version of the package that started the run (``bootstrap.__version__``).
    """

    seed: int
    catalog_hash: str
    sensor: str
    parameters: dict[str, Any]
    package_version: str

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise BadInput(f"run config: seed = {self.seed!r}: must be an integer >= 0")
        for name in ("catalog_hash", "sensor", "package_version"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise BadInput(f"run config: {name} = {value!r}: must be a non-empty string")
        if not isinstance(self.parameters, dict):
            raise BadInput(
                f"run config: parameters = {self.parameters!r}: must be a dict of JSON values"
            )
        bad_keys = [key for key in self.parameters if not isinstance(key, str)]
        if bad_keys:
            raise BadInput(f"run config: parameters keys {bad_keys!r}: must be strings")
        # A private copy, as it reads back from the log, so that a stored config and
        # the one it was made from compare equal and the caller cannot mutate it.
        object.__setattr__(
            self, "parameters", _normalized_json(self.parameters, "run config: parameters")
        )

    def to_json(self) -> str:
        """The config as one JSON object (sorted keys, so equal configs give equal text)."""
        return json.dumps(
            {name: getattr(self, name) for name in _FIELDS}, sort_keys=True, allow_nan=False
        )

    @classmethod
    def from_json(cls, text: str, source: str = "run config") -> RunConfig:
        """Parse `to_json` output; `BadInput` prefixed with ``source`` when malformed."""
        try:
            data = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise BadInput(f"{source}: not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise BadInput(f"{source}: must be a JSON object, got {type(data).__name__}")
        missing = [name for name in _FIELDS if name not in data]
        unknown = sorted(set(data) - set(_FIELDS))
        if missing or unknown:
            problems = []
            if missing:
                problems.append(f"missing {', '.join(missing)}")
            if unknown:
                problems.append(f"unknown {', '.join(unknown)}")
            raise BadInput(f"{source}: {'; '.join(problems)}; expected keys {', '.join(_FIELDS)}")
        try:
            return cls(**data)
        except BadInput as exc:
            raise BadInput(f"{source}: {str(exc).removeprefix('run config: ')}") from None

    def settings(self) -> dict[str, Any]:
        """Every setting by its message name: ``seed``, ``catalog``, ..., ``parameters.<key>``."""
        flat: dict[str, Any] = {
            SETTING_NAMES[name]: getattr(self, name) for name in SETTING_NAMES
        }
        flat.update(_flatten(self.parameters, "parameters"))
        return flat


def _flatten(parameters: dict[str, Any], prefix: str) -> dict[str, Any]:
    """Nested dicts to dotted names; an empty dict stays one setting (its value ``{}``)."""
    flat: dict[str, Any] = {}
    for key, value in parameters.items():
        name = f"{prefix}.{key}"
        if isinstance(value, dict) and value:
            flat.update(_flatten(value, name))
        else:
            flat[name] = value
    return flat


def _same(stored: Any, requested: Any) -> bool:
    """JSON equality that keeps 1 and 1.0 equal but True and 1 apart."""
    if isinstance(stored, bool) or isinstance(requested, bool):
        return type(stored) is type(requested) and stored == requested
    if isinstance(stored, list) and isinstance(requested, list):
        return len(stored) == len(requested) and all(map(_same, stored, requested))
    if isinstance(stored, dict) and isinstance(requested, dict):
        return stored.keys() == requested.keys() and all(
            _same(stored[key], requested[key]) for key in stored
        )
    return stored == requested


def compare(stored: RunConfig, requested: RunConfig) -> list[str]:
    """Names of the settings in which two configs differ, in a stable order.

    Order: ``seed``, ``catalog``, ``sensor``, ``package_version``, then the
    ``parameters.<key>`` names of the stored config followed by those only the
    requested config sets.  An empty list means a resume under ``requested`` is allowed.
    """
    old, new = stored.settings(), requested.settings()
    names = list(old) + [name for name in new if name not in old]
    return [
        name
        for name in names
        if not _same(old.get(name, ABSENT), new.get(name, ABSENT))
    ]
