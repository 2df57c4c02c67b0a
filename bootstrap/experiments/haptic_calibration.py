"""The camera teaches touch: a tool's haptic contact model from trials the head camera observes.

DESIGN ("Haptic particle estimator"): the absorb contact model belongs to a tool, a
medium and a surface and is calibrated from trials the camera can observe, never from
the ground truth.  For one tool, on a table whose dirt the camera sees (the wood table),
from a0 = 1 with adaptation: wipe a fresh patch for 1, 3 and 6 periods, park the arm out
of view, and let the head camera read the dirt level unoccluded
(`record_calibration_trials`); then `bootstrap.haptic.calibration.fit_absorb_model`
chooses mu, f_max and, for a sphere, its footprint against the camera's d / d_start
(`calibrate_tool`).  The seeds come from the caller's ``rng_for(purpose)``, keyed
``haptic_calibration_<periods>`` and ``haptic_calibration_patch_<periods>``, so they are
never the seeds of the trials the estimator is judged on.

Used by `bootstrap calibrate-haptic OBJECT` (seeds from ``--seed``, default 1000, the
shipped calibration's), by the learning cycle's calibration stage for a tool without a
model, by `bootstrap wipe` and `bootstrap haptic absorb` for such a tool, and by
``bench/calibrate_haptic.py`` (the shipped file).  `calibration_for` is the one rule for
where a command's contact models come from.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from bootstrap.catalog import ObjectSpec
from bootstrap.errors import BadInput
from bootstrap.haptic.calibration import (
    DEFAULT_SIGMA,
    F_MAX_FACTORS,
    INDENTATION_GRID,
    AbsorbCalibration,
    AbsorbFit,
    CalibrationTrial,
    calibration_or_shipped,
    combine_calibrations,
    fit_absorb_model,
    material_record,
)
from bootstrap.experiments.trial import ground_reference
from bootstrap.haptic.record import HapticRecord
from bootstrap.seeding import stage_rng
from bootstrap.sensors.camera import CameraDirtSensor
from bootstrap.sensors.haptic import HapticSensorSettings, sphere_footprint, tool_footprint
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.wiping import GroundedAction, WipeParameters, wipe_trial
from bootstrap.surfaces import get_surface

CALIBRATION_PERIODS: tuple[int, ...] = (1, 3, 6)
"""Wiping periods of the calibration trials (from a0 = 1, adaptation on)."""

CALIBRATION_SURFACE = "wood"
"""The table the calibration trials run on: the camera sees the dirt there."""

DEFAULT_CALIBRATION_SEED = 1000
"""The seed of the shipped calibration, `bootstrap calibrate-haptic`'s default (the judged runs use others)."""

RngFor = Callable[[str], np.random.Generator]


def observe_parked(world: World, camera: CameraDirtSensor) -> float:
    """The camera's dirt level with the arm parked out of view (B_w kept from localisation)."""
    world.park_arm()
    frame = camera.capture(world)
    reading = camera.monitor.observe(frame.rgb, frame.image_from_table, frame.table_mask)
    if reading.dirt_level is None:
        raise RuntimeError(f"camera could not read the parked frame: {reading.problem}")
    return float(reading.dirt_level)


def record_calibration_trials(
    spec: ObjectSpec,
    action: GroundedAction,
    config: WorldConfig,
    rng_for: RngFor,
    params: WipeParameters = WipeParameters(),
) -> list[CalibrationTrial]:
    """The calibration trials of one tool (module docstring): telemetry and the camera's levels."""
    if not get_surface(config.surface).camera_sees_dirt:
        raise ValueError(f"calibration trials need a table whose dirt the camera sees, not {config.surface!r}")
    trials = []
    for periods in CALIBRATION_PERIODS:
        rng = rng_for(f"haptic_calibration_{periods}")
        dirt_rng = rng_for(f"haptic_calibration_patch_{periods}")
        with World(spec, config, rng, dirt_rng=dirt_rng) as world:
            camera = CameraDirtSensor(action.period_s)
            start = camera.localize(world)
            trial = wipe_trial(world, action, 1.0, True, periods, params)
            end = observe_parked(world, camera)
        trials.append(
            CalibrationTrial(
                periods=periods,
                record=HapticRecord.from_arrays(trial.telemetry.arrays()),
                camera_start=start,
                camera_end=end,
                centre_xy_m=config.wipe_centre_xy_m,
                radii_m=config.patch_radii_m,
                physics_steps=trial.physics_steps,
            )
        )
    return trials


def fit_tool(
    spec: ObjectSpec,
    trials: list[CalibrationTrial],
    fit_seed: int,
    params: WipeParameters = WipeParameters(),
    settings: HapticSensorSettings = HapticSensorSettings(),
) -> AbsorbFit:
    """`fit_absorb_model` over the tool's candidate footprints (a sphere's indentations, else its face)."""
    if spec.shape.point_contact:
        footprints = {share: sphere_footprint(spec, share) for share in INDENTATION_GRID}
    else:
        footprints = {None: tool_footprint(spec)}
    return fit_absorb_model(trials, footprints, fit_seed, settings.particles, params.force_target_n)


def calibration_provenance(source: str, seed: int | None) -> dict[str, Any]:
    """What every calibration records about how it was made (its fits are added by `combine_calibrations`)."""
    force = WipeParameters().force_target_n
    return {
        "script": source,
        "seed": seed,
        "surface": CALIBRATION_SURFACE,
        "periods": list(CALIBRATION_PERIODS),
        "sigma": DEFAULT_SIGMA,
        "f_max_grid_n": [factor * force for factor in F_MAX_FACTORS],
        "sphere_indentation_grid": list(INDENTATION_GRID),
    }


def calibrate_tool(
    spec: ObjectSpec,
    action: GroundedAction,
    config: WorldConfig,
    rng_for: RngFor,
    fit_seed: int,
    provenance: Mapping[str, Any],
    params: WipeParameters = WipeParameters(),
    settings: HapticSensorSettings = HapticSensorSettings(),
) -> tuple[AbsorbCalibration, int]:
    """One tool's calibration from its camera-observed trials (module docstring), and the trials' physics steps."""
    trials = record_calibration_trials(spec, action, config, rng_for, params)
    fit = fit_tool(spec, trials, fit_seed, params, settings)
    return combine_calibrations([(spec.id, fit, trials)], provenance), sum(trial.physics_steps for trial in trials)


def calibrate_standalone(
    spec: ObjectSpec, action: GroundedAction, seed: int, source: str, config: WorldConfig = WorldConfig()
) -> AbsorbCalibration:
    """A tool's calibration outside a run: trial seeds keyed (``seed``, tool, purpose), the fit seeded by ``seed``.

    With the shipped calibration's seed (1000) and its action (grounded on wood with that
    seed) this reproduces the shipped model of a catalog tool.  The trials run on the
    wood table whatever ``config.surface`` says.  Its provenance records the tool's
    `material_record` under ``materials``, so that a file of it is refused for an object
    edited since (`bootstrap.haptic.calibration.shipped_with_file`).
    """
    config = replace(config, surface=CALIBRATION_SURFACE)
    provenance = {**calibration_provenance(source, seed), "materials": {spec.id: material_record(spec)}}
    calibration, _ = calibrate_tool(spec, action, config, lambda purpose: stage_rng(seed, spec.id, purpose), seed, provenance)
    return calibration


def calibrate_object(
    spec: ObjectSpec, catalog: Mapping[str, ObjectSpec], seed: int = DEFAULT_CALIBRATION_SEED
) -> AbsorbCalibration:
    """`bootstrap calibrate-haptic OBJECT`: ground the action on wood with ``seed``, then `calibrate_standalone`."""
    config = WorldConfig(surface=CALIBRATION_SURFACE)
    action, _ = ground_reference(catalog, seed, config)
    return calibrate_standalone(spec, action, seed, "bootstrap calibrate-haptic", config)


def no_calibration_message(tool_id: str, surface: str, catalog_option: str = "") -> str:
    """The one line a command says when a tool has no contact model and none can be had here."""
    return (
        f"no haptic contact model for tool {tool_id!r}, and none can be calibrated on {surface} (the camera does not "
        f"see the dirt there): run `bootstrap calibrate-haptic {tool_id}{catalog_option} --out FILE` (camera trials "
        f"on wood) and pass --haptic-calibration FILE"
    )


def check_calibration(
    tool_id: str, base: AbsorbCalibration | None, surface: str, catalog_option: str = ""
) -> AbsorbCalibration:
    """``base`` (default: the shipped calibration) if it covers the tool or one can be calibrated on ``surface``.

    Raises `BadInput` (`no_calibration_message`) for a tool it lacks on a table whose
    dirt the camera does not see: a command calls it before any work.
    """
    base = calibration_or_shipped(base)
    if not base.covers(tool_id) and not get_surface(surface).camera_sees_dirt:
        raise BadInput(no_calibration_message(tool_id, surface, catalog_option))
    return base


def calibration_for(
    spec: ObjectSpec,
    base: AbsorbCalibration | None,
    surface: str,
    calibrate: Callable[[], AbsorbCalibration],
    notify: Callable[[str], None] | None = None,
    catalog_option: str = "",
) -> AbsorbCalibration:
    """The contact models a command estimates ``spec`` with: ``base`` (default: shipped) if it covers the tool.

    Otherwise, where the camera sees the dirt on ``surface``, the tool is calibrated now
    (``calibrate()``, a one-tool calibration merged into ``base``; ``notify`` is told
    first, in one line, with the command that keeps one); elsewhere `BadInput` names the
    way out (`no_calibration_message`).  ``catalog_option`` is `` --catalog DIR`` as the
    user gave it (`catalog_option`), so both commands named run as written.
    """
    base = check_calibration(spec.id, base, surface, catalog_option)
    if base.covers(spec.id):
        return base
    if notify is not None:
        redefined = spec.id in base.provenance.get("redefined_by_catalog", ())
        why = "is not the shipped object of that id, whose haptic contact model it cannot use" if redefined else (
            "has no haptic contact model")
        notify(
            f"{spec.id} {why}: calibrating one from {len(CALIBRATION_PERIODS)} "
            f"camera-observed trials on wood first (`bootstrap calibrate-haptic {spec.id}{catalog_option} --out FILE` "
            "keeps one)"
        )
    return base.merged(calibrate())


