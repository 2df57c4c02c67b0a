"""The trial runner that `wipe` and the learning cycle share.

`ground_reference` is iteration 1 outside a run (learn the DMP, adapt it to the table
with the reference object), kept in a user cache directory keyed by everything it
depends on; `run_trial` localises the effect sensors in a world and wipes, stopping on
eq. (1) of the sensor that is asked to decide.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Mapping, Sequence

from bootstrap import __version__
from bootstrap.catalog import REFERENCE_OBJECT, ObjectSpec, catalog_hash
from bootstrap.errors import BadInput
from bootstrap.files import write_atomically
from bootstrap.primitives.demonstration import shipped_demonstration_path
from bootstrap.records import to_jsonable
from bootstrap.seeding import stage_rng
from bootstrap.sensors.camera import CameraDirtSensor
from bootstrap.sensors.haptic import HapticDirtSensor
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.wiping import (
    GroundedAction,
    PeriodRecord,
    TrialObserver,
    WipeParameters,
    WipeTrial,
    ground_action,
    wipe_trial,
)

EffectSensor = CameraDirtSensor | HapticDirtSensor

CACHE_ENV = "WIPE_BOOTSTRAP_CACHE"
"""Directory of the grounding cache (default ``$XDG_CACHE_HOME/wipe-bootstrap`` or ``~/.cache/wipe-bootstrap``);
``off`` disables it.  Safe to delete at any time."""


def cache_dir() -> Path | None:
    """The user cache directory of the grounded actions (None when disabled)."""
    chosen = os.environ.get(CACHE_ENV)
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wipe-bootstrap"


def grounding_key(catalog: Mapping[str, ObjectSpec], seed: int, config: WorldConfig, params: WipeParameters) -> str:
    """SHA-256 of everything a grounding depends on: version, reference object, demonstration, seed, settings."""
    reference = {REFERENCE_OBJECT: catalog[REFERENCE_OBJECT]}
    parts = {
        "version": __version__,
        "reference": catalog_hash(reference),
        "demonstration": hashlib.sha256(shipped_demonstration_path().read_bytes()).hexdigest(),
        "seed": seed,
        "world": to_jsonable(config),
        "wipe": to_jsonable(params),
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def ground_reference(
    catalog: Mapping[str, ObjectSpec],
    seed: int,
    config: WorldConfig = WorldConfig(),
    params: WipeParameters = WipeParameters(),
) -> tuple[GroundedAction, int]:
    """Iteration 1 outside a run: learn and surface-adapt the wiping DMP with the reference object.

    Returns the action and the physics steps it took.  The result is kept in `cache_dir`
    under `grounding_key` (JSON: the action and its steps, floats exact), so that
    repeated ``wipe`` commands ground once; a missing, unreadable or foreign entry is
    recomputed.
    """
    directory = cache_dir()
    path = None if directory is None else directory / f"grounding-{grounding_key(catalog, seed, config, params)}.json"
    if path is not None:
        try:
            cached = json.loads(path.read_text())
            return GroundedAction.from_dict(cached["action"]), int(cached["physics_steps"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    with World(catalog[REFERENCE_OBJECT], config, stage_rng(seed, REFERENCE_OBJECT, "ground")) as world:
        action, _ = ground_action(world, params)
        steps = world.physics_steps
    if path is not None:
        _store(path, {"action": action.to_dict(), "physics_steps": steps})
    return action, steps


def _store(path: Path, data: dict) -> None:
    """Write a cache entry atomically (`bootstrap.files.write_atomically`); a cache that cannot be written is skipped."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(data).encode())
    except (OSError, BadInput):  # BadInput: a symlink planted at the entry's name
        pass


def run_trial(
    world: World,
    action: GroundedAction,
    sensors: Sequence[EffectSensor],
    amplitude: float,
    adapt: bool,
    periods: int,
    params: WipeParameters,
    stop_on: EffectSensor | None = None,
    observers: Sequence[TrialObserver] = (),
) -> WipeTrial:
    """Localise ``sensors`` in ``world`` (in order), then wipe; ``stop_on``'s eq. (1) may end the trial early.

    With ``adapt`` eq. (1) ends the trial only after a period whose force was settled
    (`WipeParameters.settled_band_fraction` of its contact samples in band).
    ``observers`` watch the trial before the sensors (a frame recorder, say).
    """
    for sensor in sensors:
        sensor.localize(world)

    def stop(records: Sequence[PeriodRecord]) -> bool:
        settled = not adapt or records[-1].force_in_band >= params.settled_band_fraction
        return settled and stop_on.converged()

    return wipe_trial(world, action, amplitude, adapt, periods, params, None if stop_on is None else stop, [*observers, *sensors])


def sensor_level(trial: WipeTrial, sensor: EffectSensor) -> float | None:
    """The effect ``sensor`` perceived at the end of ``trial``: its last readable period's level."""
    key = f"dirt_{sensor.name}"
    values = [p.readings.get(key) for p in trial.periods]
    values = [v for v in values if v is not None]
    return values[-1] if values else None
