"""The haptic effect sensor: the dirt level inferred from wrist forces and tool poses alone.

Wires the particle estimator (`bootstrap.haptic`, haptic-effect-inference Sec. IV) into
a wiping trial as a `bootstrap.skills.wiping.TrialObserver`: it records every control
step's measured TCP position and wrist force (the same reading the trial logs, no
extra noise draw), and at the end of each period re-executes that period's samples on
its particle model with the absorb effect (per grain, see `bootstrap.haptic.estimate_effect`).  It never looks at the dirt field or the
camera.

What the robot knows beforehand: where it was asked to wipe (the task's dirt ellipse,
`WorldConfig.wipe_centre_xy_m` and `patch_radii_m`; on glass nothing better is
available) and its tool's geometry.  Particles start uniform over that ellipse
(paper Sec. III: "estimated as a unified distribution ... if the medium is hardly
visible").  The reading is on the camera's scale, the dirty share of the dirt's
bounding box: ``dirt_haptic = patch_fill * remaining_fraction``, with ``patch_fill``
the share of its box the heap covers as the camera saw it on the calibration trials.
The contact model is the tool's in the sensor's `AbsorbCalibration` (default: the shipped
one); a tool it lacks raises `bootstrap.haptic.calibration.MissingCalibration` when a trial
starts (`localize` needs only the heap's share, so exploration runs before calibration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bootstrap.catalog import ObjectSpec
from bootstrap.haptic import ContactModel, HapticEstimate, HapticRecord, ParticleSet, SampleLabel, Task, estimate_effect
from bootstrap.haptic.calibration import SPHERE_INDENTATION_SHARE, AbsorbCalibration, calibration_or_shipped
from bootstrap.geometry import Footprint
from bootstrap.records import check_range
from bootstrap.sim.world import World
from bootstrap.sensors.stopping import StopRule


def tool_footprint(spec: ObjectSpec, indentation_share: float | None = None) -> Footprint:
    """The tool's contact footprint (centre at the origin) from its geometry alone, held level.

    Flat-bottomed tools touch with their bottom face; a sphere with the cap of a
    depth ``indentation_share`` (default `SPHERE_INDENTATION_SHARE`) of its radius.
    """
    if not spec.shape.point_contact:
        return spec.shape.footprint(spec.size_mm)
    share = SPHERE_INDENTATION_SHARE if indentation_share is None else indentation_share
    return sphere_footprint(spec, share)


def sphere_footprint(spec: ObjectSpec, indentation_share: float) -> Footprint:
    """The contact disk of a sphere pressed in by ``indentation_share`` of its radius."""
    radius_m = spec.radius_m
    depth = indentation_share * radius_m
    contact = math.sqrt(max(2.0 * radius_m * depth - depth * depth, 0.0))
    return spec.shape.footprint(spec.size_mm, contact_radius_m=contact)


@dataclass(frozen=True)
class HapticSensorSettings:
    """How many particles model the medium (spread uniformly over the task's dirt area)."""

    particles: int = 10_000

    def __post_init__(self) -> None:
        check_range("particles", self.particles, 1, 1_000_000, integer=True)  # a sanity limit, 100x the default


@dataclass
class HapticDirtSensor:
    """Trial observer estimating the dirt level from force and pose (readings ``dirt_haptic``)."""

    rng: np.random.Generator
    surface: str = "wood"
    settings: HapticSensorSettings = HapticSensorSettings()
    stop: StopRule = StopRule()
    calibration: AbsorbCalibration | None = None
    """The contact models to estimate with (None: the shipped calibration)."""
    name: str = field(default="haptic", init=False)
    model: ContactModel | None = field(default=None, init=False)
    initial_particles: ParticleSet | None = field(default=None, init=False)
    estimate: HapticEstimate | None = field(default=None, init=False)
    """The estimate of the record so far (None before the first period ends)."""
    dirt_start: float | None = field(default=None, init=False)
    period_values: list[float] = field(default_factory=list, init=False)
    _patch_fill: float = field(default=math.pi / 4, init=False)
    _tool: Footprint | None = field(default=None, init=False)
    _seed: int = field(default=0, init=False)
    _samples: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list, init=False)

    def localize(self, world: World) -> float:
        """Spread the particles over the task's dirt ellipse; return the expected start level."""
        config = world.config
        self._patch_fill = self.contact_models.patch_fill
        self.initial_particles = ParticleSet.uniform_ellipse(
            self.rng, self.settings.particles, config.wipe_centre_xy_m, config.patch_radii_m
        )
        self.estimate = None
        self._seed = int(self.rng.integers(2**63 - 1))
        self.dirt_start = self._patch_fill
        return self.dirt_start

    # -- TrialObserver
    def start(self, world: World) -> None:
        """Called at the start pose: fix the tool footprint, clear the record."""
        if self.initial_particles is None:
            self.localize(world)
        self.model = self.contact_models.model_for(world.spec.id)
        share = self.contact_models.sphere_indentation_share.get(world.spec.id)
        self._tool = tool_footprint(world.spec, share)
        self._samples = []

    @property
    def contact_models(self) -> AbsorbCalibration:
        """The calibration the sensor estimates with."""
        return calibration_or_shipped(self.calibration)

    def step(self, world: World, t_s: float, period: int) -> None:
        """Record the step's TCP position and wrist force."""
        self._samples.append((t_s, world.tcp_position().copy(), world.last_wrist_force.copy()))

    def end_period(self, world: World, period: int) -> dict[str, float | None]:
        """Re-execute the trial's samples so far on the particles; the period's dirt level.

        The whole record so far, from the start particles and with the trial's own seed,
        as the paper re-executes a whole motion: the surface plane needs the
        high-confidence samples of every period (a first period spent pressing too hard
        has hardly any), and the same seed keeps each particle's draw, so a particle
        absorbed once stays absorbed.
        """
        if self._samples:
            t, tcp, force = zip(*self._samples)
            record = HapticRecord(np.asarray(t), np.asarray(tcp), np.asarray(force))
            self.estimate = estimate_effect(
                record, self.initial_particles, self._tool, Task.ABSORB, self.model,
                np.random.default_rng(self._seed), per_grain=True,
            )
        level = self._patch_fill * self.particles.remaining_fraction()
        self.period_values.append(level)
        return {"dirt_haptic": level}

    @property
    def particles(self) -> ParticleSet | None:
        """The particle model now: after the last estimate, or as spread at localisation."""
        return self.initial_particles if self.estimate is None else self.estimate.particles

    @property
    def dirt_box_m(self) -> tuple[float, float, float, float]:
        """Where the sensor believes the dirt is: its particles' start region (x_min, y_min, x_max, y_max), m."""
        positions = self.initial_particles.positions
        return (*positions.min(axis=0).tolist(), *positions.max(axis=0).tolist())

    def converged(self) -> bool:
        """Eq. (1) (`StopRule`) on the sensor's period values."""
        return self.stop.converged(self.period_values)

    def label_counts(self) -> dict[str, int]:
        """Samples per label over the trial so far."""
        if self.estimate is None:
            return {label.name.lower(): 0 for label in SampleLabel}
        return self.estimate.label_counts()
