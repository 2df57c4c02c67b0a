"""The trial runner that `wipe` and the learning cycle share.

`ground_reference` is iteration 1 outside a run (learn the DMP, adapt it to the table
with the reference object); `run_trial` localises the effect sensors in a world and
wipes, stopping on eq. (1) of the sensor that is asked to decide.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from bootstrap.catalog import REFERENCE_OBJECT, ObjectSpec
from bootstrap.seeding import stage_rng
from bootstrap.sensors.camera import CameraDirtSensor
from bootstrap.sensors.haptic import HapticDirtSensor
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.wiping import GroundedAction, TrialObserver, WipeParameters, WipeTrial, ground_action, wipe_trial

EffectSensor = CameraDirtSensor | HapticDirtSensor


def ground_reference(
    catalog: Mapping[str, ObjectSpec],
    seed: int,
    config: WorldConfig = WorldConfig(),
    params: WipeParameters = WipeParameters(),
) -> tuple[GroundedAction, int]:
    """Iteration 1 outside a run: learn and surface-adapt the wiping DMP with the reference object.

    Returns the action and the physics steps it took.
    """
    with World(catalog[REFERENCE_OBJECT], config, stage_rng(seed, REFERENCE_OBJECT, "ground")) as world:
        action, _ = ground_action(world, params)
        return action, world.physics_steps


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

    ``observers`` watch the trial before the sensors (a frame recorder, say).
    """
    for sensor in sensors:
        sensor.localize(world)
    stop = None if stop_on is None else (lambda _records: stop_on.converged())
    return wipe_trial(world, action, amplitude, adapt, periods, params, stop, [*observers, *sensors])


def sensor_level(trial: WipeTrial, sensor: EffectSensor) -> float | None:
    """The effect ``sensor`` perceived at the end of ``trial``: its last readable period's level."""
    key = f"dirt_{sensor.name}"
    values = [p.readings.get(key) for p in trial.periods]
    values = [v for v in values if v is not None]
    return values[-1] if values else None
