"""The whole configuration of an experiment: written once into a run and compared on resume.

`ExperimentConfig` holds every setting that decides a run's numbers: the world (physics,
control, table surface, head camera pose), the wiping skill, both effect sensors, the
stopping rule eq. (1), the learning cycle, the internal models and the grasp-pose model
(how the object sits in the hand, `bootstrap.sim.grasp`; off by default).  The run log stores
it in `RunConfig.parameters` (``experiment``); a resume under any other value refuses,
naming the setting (e.g. ``parameters.experiment.world.grip_stiffness_n_m``), so that a
changed default cannot resume an old run silently.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from bootstrap.models import AMPLITUDE_MODEL, DEFAULT_FEATURES, EFFECT_MODEL, FEATURES, MODEL_SETTINGS, SVRSettings
from bootstrap.records import Record, check_finite, check_range
from bootstrap.sensors import SENSORS
from bootstrap.sensors.camera import CameraSensorSettings
from bootstrap.sensors.haptic import HapticSensorSettings
from bootstrap.sensors.stopping import StopRule
from bootstrap.sim.grasp import GraspPoseModel
from bootstrap.sim.world import WorldConfig
from bootstrap.skills.limits import MAX_PERIODS
from bootstrap.skills.press_record import PressSettings
from bootstrap.skills.wiping import WipeParameters



@dataclass(frozen=True)
class CycleSettings(Record):
    """Settings of the learning cycle (learn-to-wipe Sec. III).

    Attributes
    ----------
    max_periods : most wiping periods of an experiment trial (eq. 1 may end it sooner).
    effect_tolerance : |d - d_hat| beyond which parameter exploration runs extra trials.
    exploration_factors : the extra trials' amplitudes, as factors of a_hat.
    execution_periods : periods of each learning-curve trial of the execution stage.
    """

    max_periods: int = 8
    effect_tolerance: float = 0.05
    exploration_factors: tuple[float, ...] = (0.85, 1.15)
    execution_periods: int = 3

    def __post_init__(self) -> None:
        for name in ("max_periods", "execution_periods"):
            check_range(name, getattr(self, name), 1, MAX_PERIODS, integer=True)
        check_range("effect_tolerance", self.effect_tolerance, 0.0)
        for i, factor in enumerate(self.exploration_factors):
            check_range(f"exploration_factors[{i}]", factor, 0.0, low_open=True)


@dataclass(frozen=True)
class ModelSettings(Record):
    """The epsilon-SVR settings of f_A (s, h) -> a and f_E (s, h, a) -> d (learn-to-wipe Sec. III-D)."""

    amplitude: SVRSettings = AMPLITUDE_MODEL
    effect: SVRSettings = EFFECT_MODEL

    @classmethod
    def for_features(cls, features: str) -> ModelSettings:
        """The settings of a feature set (`bootstrap.models.MODEL_SETTINGS`)."""
        amplitude, effect = MODEL_SETTINGS[features]
        return cls(amplitude, effect)


@dataclass(frozen=True)
class ExperimentConfig(Record):
    """Every setting of a run of the learning cycle (see the module docstring).

    ``features`` names the models' inputs (`bootstrap.models.FEATURE_SETS`): ``paper``
    (s, h), learn-to-wipe's, or ``press`` (s, h and the press probe's stiffness); build a
    configuration of another feature set with `with_features`, which also takes its
    model settings.
    """

    sensor: str = "camera"
    features: str = DEFAULT_FEATURES
    world: WorldConfig = WorldConfig()
    wipe: WipeParameters = WipeParameters()
    press: PressSettings = PressSettings()
    camera: CameraSensorSettings = CameraSensorSettings()
    haptic: HapticSensorSettings = HapticSensorSettings()
    stop: StopRule = StopRule()
    cycle: CycleSettings = CycleSettings()
    models: ModelSettings = ModelSettings()
    grasp: GraspPoseModel = GraspPoseModel()

    def __post_init__(self) -> None:
        check_finite(self.to_dict())  # every setting a number of a field without a range of its own too
        if self.sensor not in SENSORS:
            raise ValueError(f"sensor = {self.sensor!r}: must be one of {', '.join(SENSORS)}")
        if self.features not in FEATURES:
            raise ValueError(f"features = {self.features!r}: must be one of {', '.join(FEATURES)}")

    def with_features(self, features: str) -> ExperimentConfig:
        """The same configuration with the feature set ``features`` and its model settings."""
        return replace(self, features=features, models=ModelSettings.for_features(features))

    @property
    def surface(self) -> str:
        """The table surface's name (`WorldConfig.surface`)."""
        return self.world.surface

    def parameters(self) -> dict[str, Any]:
        """The settings as stored in a run's `RunConfig.parameters` (the sensor is the config's own field)."""
        data = self.to_dict()
        del data["sensor"]
        return data

    @classmethod
    def from_parameters(cls, sensor: str, parameters: dict[str, Any], where: str = "run config") -> ExperimentConfig:
        """Inverse of `parameters`."""
        return cls.from_dict({**parameters, "sensor": sensor}, where)
