"""The stages of the learning cycle (learn-to-wipe Sec. III, V), one job each.

A stage reads what earlier stages logged (through `CycleContext`), does its job in a
fresh simulated world seeded from the run seed and its (object, iteration, stage) key,
and returns its record (`bootstrap.cycle.records`) plus telemetry arrays, which the
engine logs in one transaction.  With the grasp-pose model on, every world that holds
an object draws its own grasp from the stage's key (``<stage>_grasp``), so the grounding,
each trial and the execution hold the object differently and none of them can tell
another's offset.  The engine skips stages already in the log, so a stage
takes all it needs from the log and its own seed, never from memory of an earlier call.

Stages: `GroundActionStage` (iteration 1 only: DMP from the demonstration, surface
adaptation with the reference object), then per object `ExploreStage` (probe s and h,
localise the dirt, press the object on the table), `HapticCalibrationStage` (only for a
tool the run's haptic calibration lacks: the camera teaches touch), `ExperimentStage`
(predict a_hat and d_hat, wipe from a_hat with the amplitude rule until the dirt level
converges, explore parameters around a_hat when the effect differs from the
expectation), `GroundStage` (the (P, A, E) samples), `ModelStage` (refit f_A, f_E) and
`ExecutionStage` (the learning curve: an execution trial with the refit model's a_hat
and no adaptation, and adaptation from a0 = 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from bootstrap.catalog import REFERENCE_OBJECT, ObjectSpec
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.records import (
    ExecutionRecord,
    ExperimentRecord,
    ExploreRecord,
    GroundActionRecord,
    GroundRecord,
    GroundSample,
    HapticCalibrationRecord,
    ModelRecord,
    StageRecord,
    TrialSummary,
)
from bootstrap.errors import BootstrapError
from bootstrap.experiments.haptic_calibration import calibrate_tool, calibration_provenance
from bootstrap.experiments.trial import EffectSensor, run_trial, sensor_level
from bootstrap.haptic.calibration import AbsorbCalibration, calibration_or_shipped
from bootstrap.models import InternalModel, SVRSettings, amplitude_model, effect_model
from bootstrap.runlog import RunLog
from bootstrap.sensors.camera import CameraDirtSensor
from bootstrap.sensors.haptic import HapticDirtSensor
from bootstrap.sim.grasp import GraspOffset
from bootstrap.sim.world import World
from bootstrap.skills.press import press_probe
from bootstrap.skills.probe import probe_object
from bootstrap.skills.wiping import GroundedAction, WipeTrial, ground_action

Telemetry = dict[str, np.ndarray] | None


@dataclass
class CycleContext:
    """What stages share: the log, the catalog, the run's configuration and haptic calibration, the progress display.

    ``calibration`` is the run's haptic contact models (None: the shipped ones); a tool
    it lacks gets its own from the run's `HapticCalibrationStage` (`contact_models`).
    """

    log: RunLog
    catalog: Mapping[str, ObjectSpec]
    config: ExperimentConfig = ExperimentConfig()
    progress: Any = None
    calibration: AbsorbCalibration | None = None

    @property
    def base_calibration(self) -> AbsorbCalibration:
        """The run's haptic calibration before any of its own stages (its digest is in the run config)."""
        return calibration_or_shipped(self.calibration)

    def contact_models(self, object_id: str, iteration: int) -> AbsorbCalibration:
        """The calibration the object's trials estimate with: the run's, plus the object's own stage if it has one."""
        base = self.base_calibration
        if base.covers(object_id):
            return base
        record = HapticCalibrationRecord.load(self.log, object_id, iteration)
        if record is None:
            raise BootstrapError(f"the haptic_calibration stage of {object_id} must be logged before its trials")
        return base.merged(AbsorbCalibration.from_dict(record.calibration))

    def rng(self, object_id: str, iteration: int, stage: str) -> np.random.Generator:
        """The generator of one stage, from the run seed and the stage's key."""
        return np.random.default_rng(self.log.stage_seed(object_id, iteration, stage))

    def action(self) -> GroundedAction:
        """The grounded wiping action of iteration 1 (from the log)."""
        record = GroundActionRecord.load(self.log, REFERENCE_OBJECT, 1)
        if record is None:
            raise BootstrapError("the action is grounded in iteration 1 before any object is wiped")
        return record.action

    def grasp(self, object_id: str, iteration: int, stage: str) -> GraspOffset | None:
        """How the object sits in the hand in this stage's world (None: the grasp-pose model is off)."""
        model = self.config.grasp
        return model.draw(self.rng(object_id, iteration, f"{stage}_grasp")) if model.enabled else None

    def world_for(self, object_id: str, iteration: int, stage: str) -> World:
        """A fresh world holding the object, with the dirt patch of this (object, iteration)."""
        return World(
            self.catalog[object_id],
            self.config.world,
            self.rng(object_id, iteration, stage),
            dirt_rng=self.rng(object_id, iteration, "dirt_patch"),
            grasp=self.grasp(object_id, iteration, stage),
        )

    def models(self) -> tuple[InternalModel, InternalModel]:
        """f_A and f_E of the run's feature set refit from every grounded sample in the log (f_A from the experiments' alone)."""
        samples = [
            sample
            for entry in self.log.stages(stage=GroundRecord.STAGE)
            for sample in GroundRecord.from_dict(entry.payload, f"stage ground of {entry.object}").samples
        ]
        return fit_models(samples, self.config.features, self.config.models.amplitude, self.config.models.effect)

    def summary(self, trial: WipeTrial, perceived: float | None, grasp: GraspOffset | None) -> TrialSummary:
        """The record of a trial, with this run's force band and control rate."""
        return TrialSummary.of(trial, perceived, self.config.wipe, self.config.world.control_hz, grasp)

    def report(self, **fields: Any) -> None:
        """Tell the progress display what is happening."""
        if self.progress is not None:
            self.progress(**fields)


def fit_models(
    samples: Sequence[GroundSample], features: str, amplitude_settings: SVRSettings, effect_settings: SVRSettings
) -> tuple[InternalModel, InternalModel]:
    """f_A and f_E of the feature set ``features`` fit on ``samples`` (`GroundSample`s): f_A on the experiments' alone."""
    f_a, f_e = amplitude_model(amplitude_settings, features), effect_model(effect_settings, features)
    main = [s for s in samples if s.kind == "experiment"]
    if main:
        f_a.fit(np.array([s.percept.vector(f_a.features) for s in main]), np.array([s.amplitude for s in main]))
    if samples:
        inputs = np.array([[*s.percept.vector(f_a.features), s.amplitude] for s in samples])
        f_e.fit(inputs, np.array([s.dirt_level for s in samples]))
    return f_a, f_e


class Stage(Protocol):
    """One job of the cycle; ``name`` is its record's `StageRecord.STAGE`."""

    name: str

    def applies(self, ctx: CycleContext, object_id: str) -> bool:
        """Whether the object needs this stage (every stage but the haptic calibration always does)."""
        ...

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[StageRecord, Telemetry]:
        """Do the job; return the record to log and optional telemetry arrays."""
        ...


class _EveryObject:
    """A stage every object runs."""

    def applies(self, ctx: CycleContext, object_id: str) -> bool:
        return True


def effect_sensors(
    ctx: CycleContext, object_id: str, iteration: int, stage: str, period_s: float
) -> tuple[EffectSensor, list[EffectSensor]]:
    """The sensor the cycle learns from (the config's ``sensor``) and every sensor to run in a trial.

    The haptic estimator costs little and needs no view, so it always runs beside the
    camera (its readings are logged for comparison); the camera runs only when it is
    the learning sensor: its frames are costly, and on glass it sees only the thickest film.
    """
    config = ctx.config
    haptic = HapticDirtSensor(
        ctx.rng(object_id, iteration, f"{stage}_haptic"), config.surface, config.haptic, config.stop,
        calibration=ctx.base_calibration if stage == ExploreStage.name else ctx.contact_models(object_id, iteration),
    )
    if config.sensor == "haptic":
        return haptic, [haptic]
    camera = CameraDirtSensor(period_s, config.camera, config.stop, config.wipe.contact_threshold_n)
    return camera, [camera, haptic]


def cycle_trial(
    ctx: CycleContext, object_id: str, iteration: int, stage: str, amplitude: float, adapt: bool, periods: int, stop: bool
) -> tuple[WipeTrial, TrialSummary]:
    """One wiping trial in a fresh world, the learning sensor measuring the effect (and, if ``stop``, ending it).

    Returns the trial (for its telemetry) and its record, whose ``dirt_level`` is what
    the learning sensor perceived.
    """
    action = ctx.action()
    with ctx.world_for(object_id, iteration, stage) as world:
        sensor, sensors = effect_sensors(ctx, object_id, iteration, stage, action.period_s)
        trial = run_trial(
            world, action, sensors, amplitude, adapt, periods, ctx.config.wipe, stop_on=sensor if stop else None
        )
    return trial, ctx.summary(trial, sensor_level(trial, sensor), world.grasp)


def _telemetry(prefix: str, trial: WipeTrial) -> dict[str, np.ndarray]:
    arrays = {**trial.telemetry.arrays(), **{f"dirt_{k}": v for k, v in trial.dirt_fields.items()}}
    return {f"{prefix}_{name}": array for name, array in arrays.items()}


def _required(record: StageRecord | None, what: str) -> StageRecord:
    if record is None:
        raise BootstrapError(f"the {what} stage must be logged first")
    return record


class GroundActionStage(_EveryObject):
    """Iteration 1: learn the DMP from the demonstration and adapt it to the table."""

    name = GroundActionRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[GroundActionRecord, Telemetry]:
        ctx.report(stage=self.name, trial="surface adaptation")
        reference = ctx.catalog[REFERENCE_OBJECT]
        grasp = ctx.grasp(object_id, iteration, self.name)
        with World(reference, ctx.config.world, ctx.rng(object_id, iteration, self.name), grasp=grasp) as world:
            action, telemetry = ground_action(world, ctx.config.wipe)
            steps = world.physics_steps
        arrays = {f"learning_{k}": v for k, v in telemetry.arrays().items()}
        # The run keeps the haptic calibration it estimates with (its digest is in the config).
        return GroundActionRecord(action, steps, ctx.base_calibration.to_dict(), grasp), arrays


class ExploreStage(_EveryObject):
    """Probe softness and height (deformable copy of the object), localise the dirt, press the object on the table.

    The press probe (`bootstrap.skills.press`) runs after the learning sensor has
    localised the dirt, in the same world, on bare table; it is measured for every run
    and used by the models of the ``press`` feature set.
    """

    name = ExploreRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[ExploreRecord, Telemetry]:
        ctx.report(stage=self.name, trial="probe")
        probe = probe_object(ctx.catalog[object_id])
        with ctx.world_for(object_id, iteration, self.name) as world:
            sensor, _ = effect_sensors(ctx, object_id, iteration, self.name, ctx.action().period_s)
            dirt_start = sensor.localize(world)
            ctx.report(stage=self.name, trial="press")
            press, trace = press_probe(world, ctx.config.world.table_top_z_m, ctx.config.press)
        record = ExploreRecord(
            probe.softness_m, probe.height_mm, probe.wall_s, sensor.dirt_box_m, dirt_start, press
        )
        return record, {f"press_{name}": values for name, values in trace.items()}


class HapticCalibrationStage:
    """The camera teaches touch: a contact model for a tool the run's calibration lacks.

    The tool's camera-observed calibration trials (`bootstrap.experiments.haptic_calibration`)
    on the run's table, with the run's grounded action and seeds keyed by this stage, and
    the fit of mu, f_max (and a sphere's footprint) against the camera's d / d_start.  It
    applies only to such a tool, on a surface whose dirt the camera sees (elsewhere the
    run refuses the object before it starts, `bootstrap.cycle.engine.check_objects`).
    """

    name = HapticCalibrationRecord.STAGE

    def applies(self, ctx: CycleContext, object_id: str) -> bool:
        return not ctx.base_calibration.covers(object_id)

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[HapticCalibrationRecord, Telemetry]:
        ctx.report(stage=self.name, trial="camera-observed trials")
        provenance = {
            **calibration_provenance(f"cycle stage {self.name}", ctx.log.config.seed),
            "run_object": object_id,
            "run_iteration": iteration,
        }
        fit_seed = int(ctx.rng(object_id, iteration, f"{self.name}_fit").integers(2**31 - 1))
        calibration, steps = calibrate_tool(
            ctx.catalog[object_id],
            ctx.action(),
            ctx.config.world,
            lambda purpose: ctx.rng(object_id, iteration, purpose),
            fit_seed,
            provenance,
            ctx.config.wipe,
            ctx.config.haptic,
        )
        return HapticCalibrationRecord(calibration.to_dict(), steps), None


class ExperimentStage(_EveryObject):
    """Predict, wipe from a_hat with adaptation, and explore around it if surprised."""

    name = ExperimentRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[ExperimentRecord, Telemetry]:
        explore = _required(ExploreRecord.load(ctx.log, object_id, iteration), "explore")
        s, h = explore.softness_m, explore.height_mm
        f_a, f_e = ctx.models()
        x = explore.percept.vector(f_a.features)
        a_hat = f_a.predict(x)
        start = 1.0 if a_hat is None or a_hat <= 0 else a_hat
        d_hat = f_e.predict(np.array([*x, start])) if a_hat is not None else None
        settings = ctx.config.cycle
        ctx.report(stage=self.name, trial="adaptation")
        main, summary = cycle_trial(ctx, object_id, iteration, "trial_main", start, True, settings.max_periods, True)
        telemetry = _telemetry("main", main)
        d = summary.dirt_level
        extra = []
        if d_hat is not None and d is not None and abs(d - d_hat) > settings.effect_tolerance:
            for k, factor in enumerate(settings.exploration_factors):
                ctx.report(stage=self.name, trial=f"exploration {k + 1}")
                _, explored = cycle_trial(
                    ctx, object_id, iteration, f"trial_explore_{k}", start * factor, False, settings.max_periods, True
                )
                extra.append(explored)
        return ExperimentRecord(s, h, a_hat, d_hat, summary, tuple(extra)), telemetry


class GroundStage(_EveryObject):
    """Turn the experiment into (P, A, E) = ((s, h), a, d) samples, eq. (6) (P with the press stiffness too)."""

    name = GroundRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[GroundRecord, Telemetry]:
        experiment = _required(ExperimentRecord.load(ctx.log, object_id, iteration), "experiment")
        percept = _required(ExploreRecord.load(ctx.log, object_id, iteration), "explore").percept
        s, h = experiment.softness_m, experiment.height_mm
        trials = [("experiment", experiment.main)] + [("exploration", t) for t in experiment.exploration]
        samples = tuple(
            GroundSample(kind, s, h, trial.amplitude, trial.dirt_level, percept.press_stiffness_n_per_m)
            for kind, trial in trials
            if trial.dirt_level is not None  # the sensor saw nothing usable: no effect to ground
        )
        return GroundRecord(samples), None


class ModelStage(_EveryObject):
    """Refit f_A and f_E from all grounded data and record the in-sample re-estimates."""

    name = ModelRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[ModelRecord, Telemetry]:
        experiment = _required(ExperimentRecord.load(ctx.log, object_id, iteration), "experiment")
        explore = _required(ExploreRecord.load(ctx.log, object_id, iteration), "explore")
        f_a, f_e = ctx.models()
        x = explore.percept.vector(f_a.features)
        a_in = f_a.predict(x)
        d_in = f_e.predict(np.array([*x, experiment.main.amplitude]))
        return ModelRecord(f_a.n_samples, f_e.n_samples, a_in, d_in), None


class ExecutionStage(_EveryObject):
    """The learning curve (Fig. 5): execute with the learned a_hat, no adaptation; and adapt from a0 = 1.

    The execution phase uses the amplitude the refit f_A now gives for the object (the
    model stage's re-estimate: "with increasing knowledge ... the execution converges
    faster"); for the first object, whose one sample is too few for a prediction, the
    amplitude it was grounded with.  The adaptation phase is the same object wiped from
    the default a0 = 1 with the amplitude rule, as a reference.  Neither is grounded.
    """

    name = ExecutionRecord.STAGE

    def run(self, ctx: CycleContext, object_id: str, iteration: int) -> tuple[ExecutionRecord, Telemetry]:
        model = _required(ModelRecord.load(ctx.log, object_id, iteration), "model")
        experiment = _required(ExperimentRecord.load(ctx.log, object_id, iteration), "experiment")
        amplitude, source = model.amplitude_reestimate, "f_A"
        if amplitude is None or amplitude <= 0:
            amplitude, source = experiment.main.amplitude, "grounded"
        periods = ctx.config.cycle.execution_periods
        ctx.report(stage=self.name, trial="execution from a_hat")
        execution, executed = cycle_trial(ctx, object_id, iteration, "trial_execution", amplitude, False, periods, False)
        ctx.report(stage=self.name, trial="adaptation from a0 = 1")
        baseline, adapted = cycle_trial(ctx, object_id, iteration, "trial_baseline", 1.0, True, periods, False)
        telemetry = {**_telemetry("execution", execution), **_telemetry("baseline", baseline)}
        return ExecutionRecord(amplitude, source, executed, adapted), telemetry


OBJECT_STAGES: tuple[Stage, ...] = (
    ExploreStage(), HapticCalibrationStage(), ExperimentStage(), GroundStage(), ModelStage(), ExecutionStage()
)
