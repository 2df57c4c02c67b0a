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
from typing import Any, Callable, Iterator, Mapping, Sequence

from bootstrap import __version__
from bootstrap.catalog import REFERENCE_OBJECT, TABLE_I_ORDER, catalog_hash
from bootstrap.cycle.stages import (
    OBJECT_STAGES,
    CycleContext,
    CycleSettings,
    ExecutionStage,
    ExperimentStage,
    ExploreStage,
    GroundActionStage,
)
from bootstrap.errors import BadInput
from bootstrap.haptic.calibration import absorb_calibration
from bootstrap.runlog import RunConfig, RunLog
from bootstrap.sim.world import WorldConfig
from bootstrap.surfaces import get_surface

SENSORS = ("camera", "haptic")
TABLE_COLUMNS = ("object", "h_mm", "s", "a_hat", "a", "d_hat", "d", "d_truth", "periods", "trials")


def run_config(
    catalog: Mapping[str, Any], seed: int, sensor: str, settings: CycleSettings, surface: str = "wood"
) -> RunConfig:
    """The settings a run is started with and must be resumed with."""
    if sensor not in SENSORS:
        raise BadInput(f"--sensor {sensor}: must be one of {', '.join(SENSORS)}")
    get_surface(surface)
    # The haptic contact models belong to the run: a resume must estimate with the same ones.
    parameters = {"cycle": settings.to_dict(), "surface": surface, "haptic_calibration": absorb_calibration().digest[:16]}
    return RunConfig(seed, catalog_hash(catalog), sensor, parameters, __version__)


@dataclass
class LearningCycle:
    """Runs objects through the cycle's stages on one open run log."""

    ctx: CycleContext

    def done(self) -> list[str]:
        """Objects whose last stage is logged, in the order they were run."""
        return self.ctx.log.objects_done(OBJECT_STAGES[-1].name)

    def iteration_of(self, object_id: str) -> int:
        """The object's iteration: its place in the run's order (from 1)."""
        started = []
        for record in self.ctx.log.stages(stage=ExploreStage.name):
            if record.object not in started:
                started.append(record.object)
        if object_id in started:
            return started.index(object_id) + 1
        return len(started) + 1

    def run_object(self, object_id: str) -> dict[str, Any]:
        """Run (or resume) every stage of one object; returns its table row."""
        log = self.ctx.log
        if not log.has_stage(REFERENCE_OBJECT, 1, GroundActionStage.name):
            self._run(GroundActionStage(), REFERENCE_OBJECT, 1)
        iteration = self.iteration_of(object_id)
        for stage in OBJECT_STAGES:
            if not log.has_stage(object_id, iteration, stage.name):
                self._run(stage, object_id, iteration)
        return table_row(log, object_id, iteration)

    def _run(self, stage, object_id: str, iteration: int) -> None:
        self.ctx.report(object=object_id, stage=stage.name)
        payload, telemetry = stage.run(self.ctx, object_id, iteration)
        self.ctx.log.record_stage(object_id, iteration, stage.name, payload, telemetry)


def table_row(log: RunLog, object_id: str, iteration: int) -> dict[str, Any]:
    """One row of the results table (Table I and more) from the log."""
    experiment = log.get_stage(object_id, iteration, ExperimentStage.name) or {}
    main = experiment.get("main", {})
    return {
        "object": object_id,
        "h_mm": experiment.get("height_mm"),
        "s": experiment.get("softness_m"),
        "a_hat": experiment.get("amplitude_hat"),
        "a": main.get("amplitude"),
        "d_hat": experiment.get("dirt_level_hat"),
        "d": main.get("dirt_level"),
        "d_truth": main.get("dirt_truth"),
        "periods": main.get("periods"),
        # The main trial and the explorations, and the execution stage's execution and adaptation from a0 = 1.
        "trials": 1 + len(experiment.get("exploration", [])) + 2 if experiment else None,
    }


def simulated_totals(log: RunLog, physics_hz: int) -> tuple[float, int]:
    """Simulated seconds and physics steps of every wiping world the run logged.

    Counts the surface adaptation and every trial (the probe's FEM scene is not
    included: it steps a different world at 1 kHz).
    """
    steps = 0
    for record in log.stages():
        payload = record.payload
        if record.stage == GroundActionStage.name:
            steps += int(payload.get("physics_steps", 0))
        elif record.stage == ExperimentStage.name:
            steps += sum(int(t["physics_steps"]) for t in [payload["main"], *payload.get("exploration", [])])
        elif record.stage == ExecutionStage.name:
            steps += sum(int(payload[t]["physics_steps"]) for t in ("execution", "baseline"))
    return steps / physics_hz, steps


def table_rows(log: RunLog) -> list[dict[str, Any]]:
    """All finished objects' rows, in run order."""
    cycle = LearningCycle(CycleContext(log, {}))
    return [table_row(log, obj, cycle.iteration_of(obj)) for obj in cycle.done()]


@contextmanager
def open_cycle(
    run_dir: Path,
    catalog: Mapping[str, Any],
    seed: int,
    sensor: str = "camera",
    settings: CycleSettings = CycleSettings(),
    surface: str = "wood",
) -> Iterator[LearningCycle]:
    """Open (create or resume) a run for writing; bad settings raise BadInput before any work."""
    config = run_config(catalog, seed, sensor, settings, surface)
    with RunLog.open(run_dir, config) as log:
        world = WorldConfig(surface=surface)
        yield LearningCycle(CycleContext(log, catalog, settings, world=world, sensor=sensor))


def campaign_summary(run_dir: Path, rows: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    """The `campaign --json` object: run, rows, wall_s, sim_s, physics_steps."""
    log = RunLog.read(run_dir)
    try:
        sim_s, steps = simulated_totals(log, WorldConfig().physics_hz)
    finally:
        log.close()
    return {"run": str(run_dir), "rows": rows, "wall_s": wall_s, "sim_s": sim_s, "physics_steps": steps}


def run_objects(
    run_dir: Path,
    catalog: Mapping[str, Any],
    objects: Sequence[str],
    seed: int,
    sensor: str = "camera",
    settings: CycleSettings = CycleSettings(),
    progress: Callable[..., None] | None = None,
    surface: str = "wood",
) -> list[dict[str, Any]]:
    """Run (or resume) the cycle for ``objects`` in order; returns their rows."""
    with open_cycle(run_dir, catalog, seed, sensor, settings, surface) as cycle:
        cycle.ctx.progress = progress
        return [cycle.run_object(object_id) for object_id in objects]


DEFAULT_CAMPAIGN = TABLE_I_ORDER
