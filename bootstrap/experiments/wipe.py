"""One wiping experiment, as `bootstrap wipe OBJECT` runs it.

Grounds the action with the reference object (iteration 1 of the learning cycle: DMP
from the demonstration, surface adaptation with sponge_s), then wipes with the chosen
object in a fresh world with the same seed-derived dirt patch.  Seeds come from one
`numpy.random.SeedSequence` keyed by what they are for, so the same seed gives the
same result.
"""

from __future__ import annotations

import time
from contextlib import ExitStack
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping

from bootstrap.catalog import ObjectSpec, check_reference
from bootstrap.experiments.haptic_calibration import calibrate_standalone, calibration_for
from bootstrap.experiments.trial import ground_reference, run_trial
from bootstrap.haptic.calibration import AbsorbCalibration
from bootstrap.seeding import stage_rng
from bootstrap.sensors.camera import CameraDirtSensor
from bootstrap.sensors.haptic import HapticDirtSensor
from bootstrap.sensors.media import MediaRecorder
from bootstrap.sim.render_server import render_server
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.wiping import GroundedAction, WipeParameters, WipeTrial
from bootstrap.surfaces import SURFACES


@dataclass(frozen=True)
class WipeOptions:
    """What the user chose for one experiment."""

    amplitude_start: float = 1.0
    adapt: bool = True
    periods: int = 6
    seed: int = 0
    gui: bool = False
    frames_dir: Path | None = None
    video_path: Path | None = None
    camera: bool | None = None
    """Measure with the head camera (and stop on eq. 1); None: where it can see the dirt (`Surface.camera_sees_dirt`)."""
    surface: str = "wood"

    @property
    def camera_on(self) -> bool:
        """Whether the head camera measures this experiment."""
        return SURFACES[self.surface].camera_sees_dirt if self.camera is None else self.camera


@dataclass
class WipeResult:
    """The figures of one experiment (see `to_dict` for the JSON keys)."""

    trial: WipeTrial
    camera: CameraDirtSensor | None
    haptic: HapticDirtSensor
    action: GroundedAction
    params: WipeParameters
    wall_s: float
    grounding_sim_s: float
    grounding_physics_steps: int

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the keys `bootstrap wipe --json` prints."""
        trial = self.trial
        periods = [
            {
                "period": p.index + 1,
                "amplitude": p.amplitude,
                "force_mean_n": p.force_mean_n,
                "force_in_band": p.force_in_band,
                "dirt_truth": p.dirt_truth,
            }
            for p in trial.periods
        ]
        last = trial.periods[-1]
        return {
            "object": trial.object_id,
            "reference_object": self.action.reference_object,
            "amplitude_start": trial.amplitude_start,
            "amplitude": trial.amplitude,
            "adapt": trial.adapt,
            "periods": len(trial.periods),
            "force_target_n": self.params.force_target_n,
            "force_band_n": self.params.force_band_n,
            "force_mean_n": last.force_mean_n,
            "force_in_band": last.force_in_band,
            "dirt_truth_start": trial.dirt_truth_start,
            "dirt_truth": trial.dirt_truth,
            "dirt_truth_per_period": [p.dirt_truth for p in trial.periods],
            "per_period": periods,
            "sim_s": trial.sim_s,
            "wall_s": self.wall_s,
            "physics_steps": trial.physics_steps,
            "grounding_sim_s": self.grounding_sim_s,
            "grounding_physics_steps": self.grounding_physics_steps,
            **self._camera_keys(),
            **self._haptic_keys(),
        }

    def _haptic_keys(self) -> dict[str, Any]:
        per_period = [p.readings.get("dirt_haptic") for p in self.trial.periods]
        return {
            "dirt_haptic_start": self.haptic.dirt_start,
            "dirt_haptic": per_period[-1] if per_period else None,
            "dirt_haptic_per_period": per_period,
            "haptic_samples": self.haptic.label_counts(),
        }

    def _camera_keys(self) -> dict[str, Any]:
        if self.camera is None:
            return {}
        per_period = [p.readings.get("dirt_camera") for p in self.trial.periods]
        return {
            "dirt_camera_start": self.camera.dirt_start,
            "dirt_camera": per_period[-1] if per_period else None,
            "dirt_camera_per_period": per_period,
            "camera_frames": self.camera.monitor.frames_observed,
            "camera_frames_skipped": self.camera.frames_skipped,
        }


def run_wipe(
    spec: ObjectSpec,
    catalog: Mapping[str, ObjectSpec],
    options: WipeOptions,
    config: WorldConfig = WorldConfig(),
    params: WipeParameters = WipeParameters(),
    calibration: AbsorbCalibration | None = None,
    notify: Callable[[str], None] | None = None,
    catalog_option: str = "",
) -> WipeResult:
    """Ground the action with the reference object, then run one wiping trial with ``spec``.

    The frames folder and the video file are opened before the first simulated step,
    so an output that cannot be written fails at once (`BadInput`).  The haptic sensor
    estimates with ``calibration`` (default: the shipped contact models); a tool they
    lack is calibrated first from camera-observed trials on wood with this seed
    (`bootstrap.experiments.haptic_calibration.calibration_for`, which tells
    ``notify``), or refused with `BadInput` on a table where the camera cannot;
    ``catalog_option`` (`` --catalog DIR`` as the user gave it) completes the commands
    those messages name.
    """
    started = time.perf_counter()
    config = replace(config, surface=options.surface)
    check_reference(catalog)
    if options.camera_on:
        render_server()  # start drawing frames in a second process while the action is grounded
    with ExitStack() as outputs:
        observers = []
        if options.frames_dir is not None or options.video_path is not None:
            observers.append(outputs.enter_context(MediaRecorder(options.frames_dir, options.video_path)))
        action, grounding_steps = ground_reference(catalog, options.seed, config, params)
        # Called only where the camera sees the dirt, i.e. on the table the action was grounded on.
        calibration = calibration_for(
            spec, calibration, options.surface,
            lambda: calibrate_standalone(spec, action, options.seed, "bootstrap wipe", config), notify=notify,
            catalog_option=catalog_option,
        )
        noise = stage_rng(options.seed, spec.id, "wipe")
        camera = CameraDirtSensor(action.period_s) if options.camera_on else None
        haptic = HapticDirtSensor(stage_rng(options.seed, spec.id, "haptic"), options.surface, calibration=calibration)
        sensors = [haptic] if camera is None else [haptic, camera]
        with World(spec, config, noise, gui=options.gui, dirt_rng=stage_rng(options.seed, "table", "dirt_patch")) as world:
            trial = run_trial(
                world, action, sensors, options.amplitude_start, options.adapt, options.periods, params,
                stop_on=camera, observers=observers,
            )
    return WipeResult(
        camera=camera,
        haptic=haptic,
        trial=trial,
        action=action,
        params=params,
        wall_s=time.perf_counter() - started,
        grounding_sim_s=grounding_steps / config.physics_hz,
        grounding_physics_steps=grounding_steps,
    )
