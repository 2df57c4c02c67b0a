"""What each stage of the learning cycle logs, as typed records (learn-to-wipe Sec. III).

One frozen record per stage (`STAGE` is its name in the run log), plus the summary of a
wiping trial that several stages keep and `ObjectResult`, everything the log holds on
one object.  Units: softness s in m (the difference of fingertip distances, as Table I),
height h in mm, amplitude a dimensionless (the reference sponge's is 1), dirt levels d in
[0, 1] (the dirty share of the dirt's bounding box), forces in N, times in s.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import numpy as np

from bootstrap.records import Record, RecordError
from bootstrap.runlog import RunLog
from bootstrap.sim.grasp import GraspOffset
from bootstrap.skills.action import GroundedAction
from bootstrap.skills.force_adaptation import steps_to_band
from bootstrap.skills.press_record import PressResult

if TYPE_CHECKING:  # the wiping skill imports the simulator; reading a log must not
    from bootstrap.skills.wiping import WipeParameters, WipeTrial

BAND_HOLD_S = 0.5
"""The force counts as having reached its band once it stays there this long (learning curve, Fig. 5)."""

SOFT_SOFTNESS_M = 0.02
"""Objects with s at least this are "soft" in the summaries (Table I's sponges, towel, bottle, roll, foam)."""

R = TypeVar("R", bound="StageRecord")


@dataclass(frozen=True)
class PeriodSummary(Record):
    """One wiping period: mean amplitude, contact force figures, the truth's and each sensor's dirt level."""

    amplitude: float
    force_mean_n: float
    force_in_band: float
    dirt_truth: float
    dirt_camera: float | None = None
    dirt_haptic: float | None = None

    def reading(self, sensor: str) -> float | None:
        """The dirt level ``sensor`` ("camera" or "haptic") read at the period's end (None: not read)."""
        return {"camera": self.dirt_camera, "haptic": self.dirt_haptic}[sensor]


@dataclass(frozen=True)
class TrialSummary(Record):
    """One wiping trial as the cycle keeps it.

    ``dirt_level`` is what the learning sensor perceived at the end (None when it read
    nothing); ``steps_to_band`` the control steps from first contact until the force
    stayed in f0 +- rho for `BAND_HOLD_S` (None: never); ``grasp`` how the object sat in
    the hand, unknown to the robot (None: the nominal grasp).
    """

    steps_to_band: int | None
    amplitude_start: float
    amplitude: float
    adapt: bool
    periods: int
    dirt_level: float | None
    dirt_truth: float
    dirt_truth_start: float
    force_in_band: float
    per_period: tuple[PeriodSummary, ...]
    sim_s: float
    physics_steps: int
    grasp: GraspOffset | None = None

    @classmethod
    def of(
        cls, trial: WipeTrial, perceived: float | None, params: WipeParameters, control_hz: int,
        grasp: GraspOffset | None = None,
    ) -> TrialSummary:
        """The summary of ``trial``, whose learning sensor perceived ``perceived`` at its end, held as ``grasp``."""
        arrays = trial.telemetry.arrays()
        force = np.linalg.norm(arrays["force_n"], axis=1)
        hold = int(round(BAND_HOLD_S * control_hz))
        to_band = steps_to_band(force, force > params.contact_threshold_n, params.force_target_n, params.force_band_n, hold)
        return cls(
            steps_to_band=to_band,
            amplitude_start=trial.amplitude_start,
            amplitude=trial.amplitude,
            adapt=trial.adapt,
            periods=len(trial.periods),
            dirt_level=perceived,
            dirt_truth=trial.dirt_truth,
            dirt_truth_start=trial.dirt_truth_start,
            force_in_band=trial.periods[-1].force_in_band,
            per_period=tuple(
                PeriodSummary(
                    p.amplitude, p.force_mean_n, p.force_in_band, p.dirt_truth,
                    dirt_camera=p.readings.get("dirt_camera"), dirt_haptic=p.readings.get("dirt_haptic"),
                )
                for p in trial.periods
            ),
            sim_s=trial.sim_s,
            physics_steps=trial.physics_steps,
            grasp=grasp,
        )


class StageRecord(Record):
    """A stage's payload in the run log; `STAGE` is the stage's name."""

    STAGE: ClassVar[str]

    @classmethod
    def load(cls: type[R], log: RunLog, object_id: str, iteration: int) -> R | None:
        """The record of this stage for (object, iteration), or None if the stage is not logged.

        Raises `RecordError` naming the stage and the field when the payload does not fit.
        """
        payload = log.get_stage(object_id, iteration, cls.STAGE)
        if payload is None:
            return None
        return cls.from_dict(payload, f"stage {cls.STAGE} of {object_id} (iteration {iteration})")


@dataclass(frozen=True)
class GroundActionRecord(StageRecord):
    """Iteration 1: the wiping DMP learnt from the demonstration and adapted to the table."""

    STAGE: ClassVar[str] = "ground_action"

    action: GroundedAction
    physics_steps: int
    haptic_calibration: dict[str, Any]
    """The haptic contact models the run estimates with (their digest is in the run's config)."""
    grasp: GraspOffset | None = None
    """How the reference object sat in the hand (None: the nominal grasp)."""


@dataclass(frozen=True)
class Percept(Record):
    """What the robot perceives of an object (the P of (P, A, E)): s, h and the press stiffness.

    ``press_stiffness_n_per_m`` is None in logs made before the press probe existed.
    The models name their inputs (`bootstrap.models.features.FEATURE_SETS`); `value`
    gives each: ``softness_m`` (m), ``height_mm`` (mm), ``press_log10_stiffness``
    (log10 of N/m: stiffnesses span a factor of ten and act on the press depth, 25 N / k,
    multiplicatively).
    """

    softness_m: float
    height_mm: float
    press_stiffness_n_per_m: float | None = None

    def value(self, feature: str) -> float:
        """The model input ``feature``; ValueError for an unknown name or a press feature without a press."""
        if feature == "softness_m":
            return float(self.softness_m)
        if feature == "height_mm":
            return float(self.height_mm)
        if feature == "press_log10_stiffness":
            stiffness = self.press_stiffness_n_per_m
            if stiffness is None or not stiffness > 0:
                raise ValueError(f"press_log10_stiffness: the percept has no press stiffness ({stiffness!r})")
            return math.log10(stiffness)
        raise ValueError(f"unknown percept feature {feature!r}")

    def vector(self, features: tuple[str, ...]) -> np.ndarray:
        """The model inputs named by ``features``, shape (F,)."""
        return np.array([self.value(name) for name in features])


@dataclass(frozen=True)
class ExploreRecord(StageRecord):
    """Exploration: the probe's softness and height, where the learning sensor localised the dirt, the press probe."""

    STAGE: ClassVar[str] = "explore"

    softness_m: float
    height_mm: float
    probe_wall_s: float
    dirt_box_m: tuple[float, float, float, float]
    """(x_min, y_min, x_max, y_max), world frame (m)."""
    dirt_level_start: float
    press: PressResult | None = None
    """The press probe (None in logs made before it existed)."""

    @property
    def percept(self) -> Percept:
        """The object's percept: s, h and (if measured) the press stiffness."""
        stiffness = None if self.press is None else self.press.stiffness_n_per_m
        return Percept(self.softness_m, self.height_mm, stiffness)


@dataclass(frozen=True)
class HapticCalibrationRecord(StageRecord):
    """The camera teaches touch: the tool's absorb contact model from camera-observed trials, with its provenance.

    Logged only for a tool the run's calibration lacks (on a surface whose dirt the camera sees).
    """

    STAGE: ClassVar[str] = "haptic_calibration"

    calibration: dict[str, Any]
    """The one tool's calibration as JSON (`bootstrap.haptic.calibration.AbsorbCalibration.to_dict`:
    models, indentation share, patch fill, provenance with the fit)."""
    physics_steps: int


@dataclass(frozen=True)
class ExperimentRecord(StageRecord):
    """The prediction (a_hat = f_A(s, h), d_hat = f_E(s, h, a_hat)) and the trials of the experiment."""

    STAGE: ClassVar[str] = "experiment"

    softness_m: float
    height_mm: float
    amplitude_hat: float | None
    dirt_level_hat: float | None
    main: TrialSummary
    exploration: tuple[TrialSummary, ...]


@dataclass(frozen=True)
class GroundSample(Record):
    """One (P, A, E) = ((s, h), a, d) sample, eq. (6); ``kind`` is "experiment" or "exploration".

    The percept also carries the press stiffness (None in logs made before the press probe).
    """

    kind: str
    softness_m: float
    height_mm: float
    amplitude: float
    dirt_level: float
    press_stiffness_n_per_m: float | None = None

    @property
    def percept(self) -> Percept:
        """The sample's P."""
        return Percept(self.softness_m, self.height_mm, self.press_stiffness_n_per_m)


@dataclass(frozen=True)
class GroundRecord(StageRecord):
    """Grounding: the samples the models learn from."""

    STAGE: ClassVar[str] = "ground"

    samples: tuple[GroundSample, ...]


@dataclass(frozen=True)
class ModelRecord(StageRecord):
    """The refit models' sample counts and their in-sample re-estimates for the object."""

    STAGE: ClassVar[str] = "model"

    samples_f_A: int
    samples_f_E: int
    amplitude_reestimate: float | None
    dirt_level_reestimate: float | None


@dataclass(frozen=True)
class ExecutionRecord(StageRecord):
    """The learning curve: an execution trial with the learned amplitude, and adaptation from a0 = 1."""

    STAGE: ClassVar[str] = "execution"

    amplitude: float
    amplitude_source: str
    """"f_A" (the refit model's re-estimate) or "grounded" (the first object's own amplitude)."""
    execution: TrialSummary
    baseline: TrialSummary


@dataclass(frozen=True)
class ObjectResult:
    """Everything a run logged on one object, in the order of the cycle's stages."""

    object: str
    iteration: int
    explore: ExploreRecord | None
    experiment: ExperimentRecord | None
    model: ModelRecord | None
    execution: ExecutionRecord | None

    @classmethod
    def load(cls, log: RunLog, object_id: str, iteration: int) -> ObjectResult:
        """Read the object's stages from ``log`` (each None if not logged)."""
        return cls(
            object_id,
            iteration,
            ExploreRecord.load(log, object_id, iteration),
            ExperimentRecord.load(log, object_id, iteration),
            ModelRecord.load(log, object_id, iteration),
            ExecutionRecord.load(log, object_id, iteration),
        )

    def table_row(self) -> dict[str, Any]:
        """The results table's row (Table I and more): ``object, h_mm, s, a_hat, a, d_hat, d, d_truth, periods, trials``."""
        experiment = self.experiment
        main = None if experiment is None else experiment.main
        return {
            "object": self.object,
            "h_mm": None if experiment is None else experiment.height_mm,
            "s": None if experiment is None else experiment.softness_m,
            "a_hat": None if experiment is None else experiment.amplitude_hat,
            "a": None if main is None else main.amplitude,
            "d_hat": None if experiment is None else experiment.dirt_level_hat,
            "d": None if main is None else main.dirt_level,
            "d_truth": None if main is None else main.dirt_truth,
            "periods": None if main is None else main.periods,
            # The main trial and the explorations, and the execution stage's execution and adaptation from a0 = 1.
            "trials": None if experiment is None else 1 + len(experiment.exploration) + 2,
        }


__all__ = [
    "BAND_HOLD_S",
    "ExecutionRecord",
    "ExperimentRecord",
    "ExploreRecord",
    "GroundActionRecord",
    "HapticCalibrationRecord",
    "GroundRecord",
    "GroundSample",
    "ModelRecord",
    "ObjectResult",
    "Percept",
    "PeriodSummary",
    "RecordError",
    "SOFT_SOFTNESS_M",
    "StageRecord",
    "TrialSummary",
]
