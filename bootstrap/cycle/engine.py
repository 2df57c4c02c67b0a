"""The learning-cycle engine: runs the stages object by object on a resumable run log.

Every finished stage is one logged transaction keyed by (object, iteration, stage); the
engine runs only the stages that are missing, so repeating a command never repeats
work and a killed run resumes where it stopped, drawing the same numbers (each stage's
seed comes from the run seed and its key).  The models are refit from the logged
samples whenever a stage needs them; nothing is pickled.

Iterations: the objects are numbered in the order the run takes them, from 1; the
wiping action is grounded once, with the reference sponge, as part of iteration 1.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from bootstrap import __version__
from bootstrap.catalog import REFERENCE_OBJECT, ObjectSpec, catalog_hash
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.records import (
    ExecutionRecord,
    ExperimentRecord,
    GroundActionRecord,
    HapticCalibrationRecord,
    ObjectResult,
)
from bootstrap.cycle.results import check_order, finished_objects, iteration_of
from bootstrap.cycle.stages import OBJECT_STAGES, CycleContext, GroundActionStage
from bootstrap.errors import BadInput
from bootstrap.experiments.haptic_calibration import check_calibration
from bootstrap.haptic.calibration import AbsorbCalibration, calibration_or_shipped, for_catalog
from bootstrap.records import RecordError
from bootstrap.runlog import RunConfig, RunLog


def run_config(
    catalog: Mapping[str, ObjectSpec], seed: int, config: ExperimentConfig, calibration: AbsorbCalibration | None = None
) -> RunConfig:
    """The settings a run is started with and must be resumed with.

    ``parameters`` holds the whole `ExperimentConfig` (``experiment``) and the digest of
    the haptic contact models the run starts from (``haptic_calibration``: the shipped
    ones, or those merged with a user's ``--haptic-calibration`` file): a resume must
    estimate with the same ones.  The models the run calibrates itself for tools they
    lack are logged by its `HapticCalibrationStage` (deterministic from the seed).
    """
    base = calibration_or_shipped(calibration)
    parameters = {"experiment": config.parameters(), "haptic_calibration": base.digest[:16]}
    return RunConfig(seed, catalog_hash(catalog), config.sensor, parameters, __version__)


def check_objects(
    objects: Sequence[str], config: ExperimentConfig, calibration: AbsorbCalibration | None = None, catalog_option: str = ""
) -> None:
    """Refuse, before any work, an object whose haptic contact model neither exists nor can be calibrated.

    A tool the calibration lacks is calibrated by the run's own stage where the camera
    sees the dirt on the run's table; elsewhere (glass) `BadInput` names the way out.
    """
    for object_id in objects:
        check_calibration(object_id, calibration, config.surface, catalog_option)


def experiment_config(log: RunLog) -> ExperimentConfig:
    """The `ExperimentConfig` a run was started with (from its log).

    Raises `BadInput` for a run of a version before 0.3.0, which did not record it.
    """
    stored = log.config
    parameters = stored.parameters.get("experiment")
    if parameters is None:
        raise BadInput(
            f"--run {log.run_dir}: made by wipe-bootstrap {stored.package_version}, which did not record its whole "
            f"configuration; `table` reads it, other commands need a run of version {__version__}"
        )
    try:
        return ExperimentConfig.from_parameters(stored.sensor, parameters, f"{log.run_dir}: run config")
    except RecordError as error:
        raise BadInput(f"--run {log.run_dir}: damaged run config: {error}") from None


@dataclass
class LearningCycle:
    """Runs objects through the cycle's stages on one open run log."""

    ctx: CycleContext

    def done(self) -> list[str]:
        """Objects whose last stage is logged, in the order they were run."""
        return finished_objects(self.ctx.log)

    def iteration_of(self, object_id: str) -> int:
        """The object's iteration: its place in the run's order (from 1)."""
        return iteration_of(self.ctx.log, object_id)

    def run_object(self, object_id: str) -> dict[str, Any]:
        """Run (or resume) every stage of one object; returns its table row."""
        log = self.ctx.log
        check_order(log, [object_id])
        if not log.has_stage(REFERENCE_OBJECT, 1, GroundActionStage.name):
            self._run(GroundActionStage(), REFERENCE_OBJECT, 1)
        iteration = self.iteration_of(object_id)
        for stage in OBJECT_STAGES:
            if not log.has_stage(object_id, iteration, stage.name) and stage.applies(self.ctx, object_id):
                self._run(stage, object_id, iteration)
        return ObjectResult.load(log, object_id, iteration).table_row()

    def _run(self, stage, object_id: str, iteration: int) -> None:
        self.ctx.report(object=object_id, stage=stage.name)
        record, telemetry = stage.run(self.ctx, object_id, iteration)
        self.ctx.log.record_stage(object_id, iteration, stage.name, record.to_dict(), telemetry)


def simulated_totals(log: RunLog, physics_hz: int) -> tuple[float, int]:
    """Simulated seconds and physics steps of every wiping world the run logged.

    Counts the surface adaptation, the haptic calibration trials and every trial of the
    experiment and execution stages (not the probes: the FEM squeeze steps a different
    world at 1 kHz, and the press probe is part of exploring the object).
    """
    steps = 0
    for entry in log.stages():
        where = f"stage {entry.stage} of {entry.object}"
        if entry.stage == GroundActionRecord.STAGE:
            steps += GroundActionRecord.from_dict(entry.payload, where).physics_steps
        elif entry.stage == ExperimentRecord.STAGE:
            experiment = ExperimentRecord.from_dict(entry.payload, where)
            steps += sum(t.physics_steps for t in (experiment.main, *experiment.exploration))
        elif entry.stage == HapticCalibrationRecord.STAGE:
            steps += HapticCalibrationRecord.from_dict(entry.payload, where).physics_steps
        elif entry.stage == ExecutionRecord.STAGE:
            execution = ExecutionRecord.from_dict(entry.payload, where)
            steps += execution.execution.physics_steps + execution.baseline.physics_steps
    return steps / physics_hz, steps


@contextmanager
def open_cycle(
    run_dir: Path,
    catalog: Mapping[str, ObjectSpec],
    seed: int,
    config: ExperimentConfig = ExperimentConfig(),
    calibration: AbsorbCalibration | None = None,
) -> Iterator[LearningCycle]:
    """Open (create or resume) a run for writing; bad settings raise BadInput before any work.

    ``calibration``: the haptic contact models the run starts from (None: the shipped ones).
    """
    with RunLog.open(run_dir, run_config(catalog, seed, config, calibration)) as log:
        yield LearningCycle(CycleContext(log, catalog, config, calibration=calibration))


def campaign_summary(run_dir: Path, rows: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    """The `campaign --json` object: run, rows, wall_s, sim_s, physics_steps."""
    log = RunLog.read(run_dir)
    try:
        sim_s, steps = simulated_totals(log, experiment_config(log).world.physics_hz)
    finally:
        log.close()
    return {"run": str(run_dir), "rows": rows, "wall_s": wall_s, "sim_s": sim_s, "physics_steps": steps}


def run_objects(
    run_dir: Path,
    catalog: Mapping[str, ObjectSpec],
    objects: Sequence[str],
    seed: int,
    config: ExperimentConfig = ExperimentConfig(),
) -> list[dict[str, Any]]:
    """Run (or resume) the cycle for ``objects`` in order with the shipped haptic calibration; returns their rows.

    `check_objects` first; `bootstrap.api.run_campaign` adds a calibration file and the progress display.
    """
    calibration = for_catalog(None, catalog)
    check_objects(objects, config, calibration)
    with open_cycle(run_dir, catalog, seed, config, calibration) as cycle:
        return [cycle.run_object(object_id) for object_id in objects]
