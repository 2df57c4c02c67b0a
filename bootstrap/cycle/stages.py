"""The stages of the learning cycle (learn-to-wipe Sec. III, V), one job each.

A stage reads what earlier stages logged (through `CycleContext`), does its job in a
fresh simulated world seeded from the run seed and its (object, iteration, stage) key,
and returns a JSON payload (plus telemetry arrays) that the engine logs in one
transaction.  The engine skips stages already in the log, so a stage must take all it
needs from the log and its own seed, never from memory of an earlier call.

Stages: `GroundActionStage` (iteration 1 only: DMP from the demonstration, surface
adaptation with the reference object), then per object `ExploreStage` (probe s and h,
localise the dirt), `ExperimentStage` (predict a_hat and d_hat, wipe from a_hat with the
amplitude rule until the dirt level converges, explore parameters around a_hat when the
effect differs from the expectation), `GroundStage` (the (P, A, E) samples),
`ModelStage` (refit f_A, f_E) and `ExecutionStage` (the learning curve: an execution
trial with the refit model's a_hat and no adaptation, and adaptation from a0 = 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol

import numpy as np

from bootstrap.catalog import REFERENCE_OBJECT
from bootstrap.experiments.trial import EffectSensor, run_trial, sensor_level
from bootstrap.haptic.calibration import absorb_calibration
from bootstrap.models import InternalModel, amplitude_model, effect_model
from bootstrap.runlog import RunLog
from bootstrap.sensors.camera import CameraDirtSensor, CameraSensorSettings
from bootstrap.sensors.haptic import HapticDirtSensor
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.force_adaptation import steps_to_band
from bootstrap.skills.probe import probe_object
from bootstrap.skills.wiping import GroundedAction, WipeParameters, WipeTrial, ground_action
BAND_HOLD_S = 0.5
"""The force counts as having reached its band once it stays there this long (learning curve)."""


@dataclass(frozen=True)
class CycleSettings:
    """Settings of the learning cycle (written into the run's config)."""

    max_periods: int = 8
    min_periods: int = 3
    effect_tolerance: float = 0.05
    exploration_factors: tuple[float, ...] = (0.85, 1.15)
    execution_periods: int = 3

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "max_periods": self.max_periods,
            "min_periods": self.min_periods,
            "effect_tolerance": self.effect_tolerance,
            "exploration_factors": list(self.exploration_factors),
            "execution_periods": self.execution_periods,
        }


@dataclass
class CycleContext:
    """What stages share: the log, the catalog, the settings."""

    log: RunLog
    catalog: Mapping[str, Any]
    settings: CycleSettings = CycleSettings()
    world: WorldConfig = WorldConfig()
    wipe: WipeParameters = WipeParameters()
    sensor: str = "camera"
    progress: Any = None
    _models: tuple[InternalModel, InternalModel] | None = field(default=None, init=False)

    def rng(self, object_id: str, iteration: int, stage: str) -> np.random.Generator:
        """The generator of one stage, from the run seed and the stage's key."""
        return np.random.default_rng(self.log.stage_seed(object_id, iteration, stage))

    def action(self) -> GroundedAction:
        """The grounded wiping action of iteration 1 (from the log)."""
        payload = self.log.get_stage(REFERENCE_OBJECT, 1, GroundActionStage.name)
        if payload is None:
            raise RuntimeError("the action is grounded in iteration 1 before any object is wiped")
        return GroundedAction.from_dict(payload["action"])

    def world_for(self, object_id: str, iteration: int, stage: str) -> World:
        """A fresh world holding the object, with the dirt patch of this (object, iteration)."""
        return World(
            self.catalog[object_id],
            self.world,
            self.rng(object_id, iteration, stage),
            dirt_rng=self.rng(object_id, iteration, "dirt_patch"),
        )

    def models(self) -> tuple[InternalModel, InternalModel]:
        """f_A and f_E refit from every grounded sample in the log."""
        f_a, f_e = amplitude_model(), effect_model()
        main, every = [], []
        for record in self.log.stages(stage=GroundStage.name):
            for sample in record.payload["samples"]:
                row = (sample["softness_m"], sample["height_mm"], sample["amplitude"], sample["dirt_level"])
                every.append(row)
                if sample["kind"] == "experiment":
                    main.append(row)
        if main:
            data = np.array(main)
            f_a.fit(data[:, :2], data[:, 2])
        if every:
            data = np.array(every)
            f_e.fit(data[:, :3], data[:, 3])
        return f_a, f_e

    def report(self, **fields: Any) -> None:
        """Tell the progress display what is happening."""
        if self.progress is not None:
            self.progress(**fields)


class Stage(Protocol):
    """One job of the cycle."""

    name: str

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[dict[str, Any], dict[str, np.ndarray] | None]:
        """Do the job; return the payload to log and optional telemetry arrays."""
        ...


def effect_sensors(
    ctx: CycleContext, object_id: str, iteration: int, stage: str, period_s: float
) -> tuple[EffectSensor, list[EffectSensor]]:
    """The sensor the cycle learns from (``ctx.sensor``) and every sensor to run in a trial.

    The haptic estimator costs little and needs no view, so it always runs beside the
    camera (its readings are logged for comparison); the camera runs only when it is
    the learning sensor: its frames are costly, and on glass it sees only the thickest film.
    """
    haptic = HapticDirtSensor(ctx.rng(object_id, iteration, f"{stage}_haptic"), ctx.world.surface)
    if ctx.sensor == "haptic":
        return haptic, [haptic]
    camera = CameraDirtSensor(period_s, CameraSensorSettings(min_periods=ctx.settings.min_periods))
    return camera, [camera, haptic]


def cycle_trial(
    ctx: CycleContext, object_id: str, iteration: int, stage: str, amplitude: float, adapt: bool, periods: int, stop: bool
) -> tuple[WipeTrial, float | None]:
    """One wiping trial in a fresh world, the learning sensor measuring the effect (and, if ``stop``, ending it)."""
    action = ctx.action()
    with ctx.world_for(object_id, iteration, stage) as world:
        sensor, sensors = effect_sensors(ctx, object_id, iteration, stage, action.period_s)
        trial = run_trial(world, action, sensors, amplitude, adapt, periods, ctx.wipe, stop_on=sensor if stop else None)
    return trial, sensor_level(trial, sensor)


def _trial_summary(ctx: CycleContext, trial: WipeTrial, perceived: float | None) -> dict[str, Any]:
    arrays = trial.telemetry.arrays()
    force = np.linalg.norm(arrays["force_n"], axis=1)
    params = ctx.wipe
    hold = int(round(BAND_HOLD_S * ctx.world.control_hz))
    to_band = steps_to_band(force, force > params.contact_threshold_n, params.force_target_n, params.force_band_n, hold)
    return {
        "steps_to_band": to_band,
        "amplitude_start": trial.amplitude_start,
        "amplitude": trial.amplitude,
        "adapt": trial.adapt,
        "periods": len(trial.periods),
        "dirt_level": perceived,
        "dirt_truth": trial.dirt_truth,
        "dirt_truth_start": trial.dirt_truth_start,
        "force_in_band": trial.periods[-1].force_in_band,
        "per_period": [
            {
                "amplitude": p.amplitude,
                "force_mean_n": p.force_mean_n,
                "force_in_band": p.force_in_band,
                "dirt_truth": p.dirt_truth,
                **{k: v for k, v in p.readings.items()},
            }
            for p in trial.periods
        ],
        "sim_s": trial.sim_s,
        "physics_steps": trial.physics_steps,
    }


def _telemetry(prefix: str, trial: WipeTrial) -> dict[str, np.ndarray]:
    arrays = {**trial.telemetry.arrays(), **{f"dirt_{k}": v for k, v in trial.dirt_fields.items()}}
    return {f"{prefix}_{name}": array for name, array in arrays.items()}


class GroundActionStage:
    """Iteration 1: learn the DMP from the demonstration and adapt it to the table."""

    name = "ground_action"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        ctx.report(stage=self.name, trial="surface adaptation")
        with World(ctx.catalog[REFERENCE_OBJECT], ctx.world, ctx.rng(object_id, iteration, self.name)) as world:
            action, telemetry = ground_action(world, ctx.wipe)
            steps = world.physics_steps
        arrays = {f"learning_{k}": v for k, v in telemetry.arrays().items()}
        # The run keeps the haptic calibration it estimates with (its digest is in the config).
        haptic = absorb_calibration().to_dict()
        return {"action": action.to_dict(), "physics_steps": steps, "haptic_calibration": haptic}, arrays


class ExploreStage:
    """Probe softness and height (deformable copy of the object) and localise the dirt."""

    name = "explore"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        ctx.report(stage=self.name, trial="probe")
        probe = probe_object(ctx.catalog[object_id])
        with ctx.world_for(object_id, iteration, self.name) as world:
            sensor, _ = effect_sensors(ctx, object_id, iteration, self.name, ctx.action().period_s)
            dirt_start = sensor.localize(world)
        return {
            "softness_m": probe.softness_m,
            "height_mm": probe.height_mm,
            "probe_wall_s": probe.wall_s,
            "dirt_box_m": list(sensor.dirt_box_m),
            "dirt_level_start": dirt_start,
        }, None


class ExperimentStage:
    """Predict, wipe from a_hat with adaptation, and explore around it if surprised."""

    name = "experiment"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        percept = ctx.log.get_stage(object_id, iteration, ExploreStage.name)
        s, h = percept["softness_m"], percept["height_mm"]
        f_a, f_e = ctx.models()
        a_hat = f_a.predict(np.array([s, h]))
        start = 1.0 if a_hat is None or a_hat <= 0 else a_hat
        d_hat = f_e.predict(np.array([s, h, start])) if a_hat is not None else None
        settings = ctx.settings
        ctx.report(stage=self.name, trial="adaptation")
        main, d = cycle_trial(ctx, object_id, iteration, "trial_main", start, True, settings.max_periods, True)
        telemetry = _telemetry("main", main)
        extra = []
        if d_hat is not None and d is not None and abs(d - d_hat) > settings.effect_tolerance:
            for k, factor in enumerate(settings.exploration_factors):
                ctx.report(stage=self.name, trial=f"exploration {k + 1}")
                trial, level = cycle_trial(
                    ctx, object_id, iteration, f"trial_explore_{k}", start * factor, False, settings.max_periods, True
                )
                extra.append(_trial_summary(ctx, trial, level))
        return {
            "softness_m": s,
            "height_mm": h,
            "amplitude_hat": a_hat,
            "dirt_level_hat": d_hat,
            "main": _trial_summary(ctx, main, d),
            "exploration": extra,
        }, telemetry


class GroundStage:
    """Turn the experiment into (P, A, E) = ((s, h), a, d) samples, eq. (6)."""

    name = "ground"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        experiment = ctx.log.get_stage(object_id, iteration, ExperimentStage.name)
        s, h = experiment["softness_m"], experiment["height_mm"]
        samples = []
        for kind, trial in [("experiment", experiment["main"])] + [("exploration", t) for t in experiment["exploration"]]:
            if trial["dirt_level"] is None:
                continue  # the sensor saw nothing usable: no effect to ground
            samples.append(
                {"kind": kind, "softness_m": s, "height_mm": h, "amplitude": trial["amplitude"], "dirt_level": trial["dirt_level"]}
            )
        return {"samples": samples}, None


class ModelStage:
    """Refit f_A and f_E from all grounded data and record the in-sample re-estimates."""

    name = "model"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        experiment = ctx.log.get_stage(object_id, iteration, ExperimentStage.name)
        s, h = experiment["softness_m"], experiment["height_mm"]
        f_a, f_e = ctx.models()
        a_in = f_a.predict(np.array([s, h]))
        a_used = experiment["main"]["amplitude"]
        d_in = f_e.predict(np.array([s, h, a_used]))
        return {
            "samples_f_A": f_a.n_samples,
            "samples_f_E": f_e.n_samples,
            "amplitude_reestimate": a_in,
            "dirt_level_reestimate": d_in,
        }, None


class ExecutionStage:
    """The learning curve (Fig. 5): execute with the learned a_hat, no adaptation; and adapt from a0 = 1.

    The execution phase uses the amplitude the refit f_A now gives for the object (the
    model stage's re-estimate: "with increasing knowledge ... the execution converges
    faster"); for the first object, whose one sample is too few for a prediction, the
    amplitude it was grounded with.  The adaptation phase is the same object wiped from
    the default a0 = 1 with the amplitude rule, as a reference.  Neither is grounded.
    """

    name = "execution"

    def run(self, ctx: CycleContext, object_id: str, iteration: int):
        model = ctx.log.get_stage(object_id, iteration, ModelStage.name)
        experiment = ctx.log.get_stage(object_id, iteration, ExperimentStage.name)
        amplitude, source = model["amplitude_reestimate"], "f_A"
        if amplitude is None or amplitude <= 0:
            amplitude, source = experiment["main"]["amplitude"], "grounded"
        periods = ctx.settings.execution_periods
        ctx.report(stage=self.name, trial="execution from a_hat")
        execution, level = cycle_trial(ctx, object_id, iteration, "trial_execution", amplitude, False, periods, False)
        ctx.report(stage=self.name, trial="adaptation from a0 = 1")
        baseline, baseline_level = cycle_trial(ctx, object_id, iteration, "trial_baseline", 1.0, True, periods, False)
        telemetry = {**_telemetry("execution", execution), **_telemetry("baseline", baseline)}
        return {
            "amplitude": amplitude,
            "amplitude_source": source,
            "execution": _trial_summary(ctx, execution, level),
            "baseline": _trial_summary(ctx, baseline, baseline_level),
        }, telemetry


OBJECT_STAGES: tuple[Stage, ...] = (ExploreStage(), ExperimentStage(), GroundStage(), ModelStage(), ExecutionStage())
