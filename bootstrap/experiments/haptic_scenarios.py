"""Physical scenarios of the haptic effect-inference paper: absorb, collect, skim, with pushes and recovery.

haptic-effect-inference Sec. IV-V on the simulated world (`bootstrap.sim.world`):

The plans (scene layout, strokes, pushes, recovery) are `bootstrap.experiments.haptic_plans`.

1. **Scene.**  collect and skim: a chopping board with a few hundred glass chippings
   strewn over a known area of it (`bootstrap.sim.chippings`); absorb: the world's dirt
   patch (pink sand) on the table.  The ground truth is physical: chipping positions
   after the real simulated contact pushed them, or the dirt field.
2. **Planned motion** (Sec. III's semantic goals), tool held level, force control on z:
   collect = strokes converging on a goal region; skim = strokes off the board's edge;
   absorb = a serpentine over the dirt area and back, so every point is wiped twice.
   The strokes run on the stroke controller (`bootstrap.skills.strokes`): travel,
   guarded approach, press, slide with eq. (2) of learn-to-wipe on z, lift.
3. **Pushes** (``--push N``, Sec. V's human intervention): at seeded times during the
   slides an external force, up (50-65 N) and a little sideways, acts on the held object
   (distal to the wrist sensor, which therefore reads it like a contact force) for
   0.9-1.2 s (`bootstrap.experiments.haptic_plans.PushSettings`).  The saturated eq. (2) loop backs off and the tool leaves
   the surface while the measured force stays high.  The steps with the push acting are
   the truth labels of disturbance.
4. **Estimate** (`bootstrap.haptic.estimate_effect`) from the TCP positions and wrist
   forces alone, particles uniform over the task's area (where the medium was strewn,
   known to the robot as the area to clean, not the chippings' positions); scored
   against the truth: the remaining share and the precision/recall of REJECTED samples
   against the pushed ones.
5. **Recovery** (Sec. V): KDE waypoints of the remaining estimated particles, a
   recovery motion planned from them (collect: a stroke from behind each waypoint to
   the goal; skim: off the edge; absorb: back and forth over each), executed, and
   estimated again from the post-disturbance estimate.

Contact models (DESIGN: not tuned against the ground truth):
`bootstrap.haptic.calibration.contact_model_for` -- the paper's sponge values
(mu = 1.0, sigma = 0.8, Fig. 7) for collect and skim, the camera-calibrated model of
the tool on the wood table for absorb, whose dirt level is on the camera's scale
(``patch_fill * remaining_fraction``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from bootstrap.catalog import ObjectSpec, catalog_option, check_reference
from bootstrap.errors import BadInput, ControlError
from bootstrap.haptic import ParticleSet, SampleLabel, Task, estimate_effect, recovery_waypoints
from bootstrap.experiments.haptic_calibration import calibrate_object, calibration_for
from bootstrap.haptic.calibration import AbsorbCalibration, calibration_or_shipped, contact_model_for
from bootstrap.haptic.contact_model import ContactModel
from bootstrap.seeding import check_seed, stage_rng
from bootstrap.sensors.haptic import tool_footprint
from bootstrap.sim.arm_model import LEVEL_FLANGE_MATRIX
from bootstrap.sim.chippings import ChippingSpec
from bootstrap.sim.world import World, WorldConfig
from bootstrap.experiments.haptic_plans import HapticScenario, build_scenario, plan_pushes, recovery_bandwidth, recovery_strokes
from bootstrap.skills.limits import MAX_PUSHES, PUSHES_ALLOWED
from bootstrap.skills.strokes import MotionTelemetry, Push, Stroke, StrokeParameters, execute_strokes

TASKS = tuple(task.value for task in Task)

DONE_SHARE = 0.02
"""No recovery motion when the estimate leaves at most this share (the task is done)."""


@dataclass(frozen=True)
class HapticOptions:
    """What the user chose for one `bootstrap haptic` run."""

    task: str = "collect"
    pushes: int = 0
    seed: int = 0
    chippings: int = 300
    particles: int = 3000


# --------------------------------------------------------------------- truth
def truth_remaining(world: World, scenario: HapticScenario) -> float:
    """Ground truth of what is left: collect, share of chippings outside the goal; skim, on the board; absorb, dirt level."""
    if scenario.task is Task.ABSORB:
        return world.dirt.dirt_level()
    bed = world.chipping_bed
    if scenario.task is Task.COLLECT:
        return bed.fraction_outside(scenario.goal_region)
    return bed.fraction_on_board()


def estimated_remaining(estimate_particles: ParticleSet, scenario: HapticScenario, patch_fill: float) -> float:
    """The estimator's figure on the truth's scale (see `truth_remaining`)."""
    if scenario.task is Task.COLLECT:
        return estimate_particles.fraction_outside(scenario.goal_region)
    if scenario.task is Task.ABSORB:
        return patch_fill * estimate_particles.remaining_fraction()
    return estimate_particles.remaining_fraction()


def disturbance_scores(labels: np.ndarray, disturbed: np.ndarray) -> tuple[float | None, float | None]:
    """Precision and recall of REJECTED samples against the truly disturbed (pushed) ones.

    None where undefined: precision without any REJECTED sample, recall without any
    pushed sample.
    """
    rejected = np.asarray(labels) == SampleLabel.REJECTED
    truth = np.asarray(disturbed, dtype=bool)
    hits = int(np.count_nonzero(rejected & truth))
    precision = hits / int(np.count_nonzero(rejected)) if rejected.any() else None
    recall = hits / int(np.count_nonzero(truth)) if truth.any() else None
    return precision, recall


# ----------------------------------------------------------------------- run
@dataclass
class HapticResult:
    """Everything one `bootstrap haptic` run produced (`to_dict` gives the JSON keys)."""

    task: str
    tool: str
    pushes: int
    truth_remaining: float
    estimated_remaining: float
    disturbed_precision: float | None
    disturbed_recall: float | None
    after_recovery_truth: float
    after_recovery_estimated: float
    wall_s: float
    scenario: HapticScenario
    model: ContactModel
    push_plan: tuple[Push, ...]
    waypoints_m: np.ndarray
    recovery: tuple[Stroke, ...]
    motion: MotionTelemetry
    recovery_motion: MotionTelemetry
    estimates: dict[str, Any] = field(default_factory=dict)
    """``start``, ``after`` (the disturbed motion), ``recovered``: ParticleSet; ``motion``, ``recovery``: HapticEstimate."""
    truth_maps: dict[str, np.ndarray] = field(default_factory=dict)
    """Chipping positions (N, 3) or dirt mass grids at ``start``, ``after``, ``recovered``."""
    truth_extent_m: tuple[float, float, float, float] | None = None
    """absorb: the dirt grid's (x_min, y_min, x_max, y_max) (m), for plotting."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON keys of `bootstrap haptic --json`.

        Remaining shares: collect, chippings (truth) or particles (estimate) outside the
        goal region; skim, still on the board; absorb, the dirt level (visibly dirty share
        of the patch's box; the estimate on the camera's scale).  ``disturbed_precision``
        is None when no sample was rejected and 0.0 when samples were rejected but none
        pushed (``--push 0``: every rejection is a false alarm); ``disturbed_recall`` is
        None without pushes.
        """
        return {
            "task": self.task,
            "tool": self.tool,
            "pushes": self.pushes,
            "truth_remaining": self.truth_remaining,
            "estimated_remaining": self.estimated_remaining,
            "disturbed_precision": self.disturbed_precision,
            "disturbed_recall": self.disturbed_recall,
            "after_recovery_truth": self.after_recovery_truth,
            "after_recovery_estimated": self.after_recovery_estimated,
            "wall_s": self.wall_s,
        }


def check_options(options: HapticOptions) -> None:
    """Raise BadInput (one line, naming the option) for options outside what is allowed."""
    if options.task not in TASKS:
        raise BadInput(f"TASK {options.task!r}: must be one of {', '.join(TASKS)}")
    if isinstance(options.pushes, bool) or not 0 <= options.pushes <= MAX_PUSHES:
        raise BadInput(f"--push = {options.pushes}: must be {PUSHES_ALLOWED}")
    check_seed(options.seed)


def _snapshot(world: World, scenario: HapticScenario) -> np.ndarray:
    if scenario.task is Task.ABSORB:
        return world.dirt.mass.astype(np.float32)
    return world.chipping_bed.positions_m()


def _reach_of(world: World, params: StrokeParameters) -> Callable[[float, float], bool]:
    """Whether the arm reaches x-y (m) with the tool level and pressed into the table (IK only, no motion)."""
    depth = params.force_target_n / world.compliance.stiffness_n_m + 0.005
    z = world.config.table_top_z_m - depth

    def reachable(x: float, y: float) -> bool:
        target = world.flange_target(np.array([x, y, z]))
        try:
            world.kinematics.solve(world.q_command, target, LEVEL_FLANGE_MATRIX)
        except ControlError:
            return False
        return True

    return reachable


def haptic_calibration_for(
    spec: ObjectSpec,
    catalog: Mapping[str, ObjectSpec],
    options: HapticOptions,
    calibration: AbsorbCalibration | None = None,
    notify: Callable[[str], None] | None = None,
    config: WorldConfig = WorldConfig(),
    catalog_dir: Path | None = None,
) -> AbsorbCalibration:
    """The contact models a scenario estimates with: ``calibration`` (default: shipped), with an absorb tool it
    lacks calibrated first from camera-observed trials (`bootstrap.experiments.haptic_calibration.calibration_for`).

    Collect and skim use the paper's sponge model, so they need no tool calibration.  A
    calibration grounds its action with the reference object, so a ``catalog`` (read from
    ``catalog_dir``, None: the shipped one) without it is `BadInput` before anything runs.
    """
    base = calibration_or_shipped(calibration)
    if Task(options.task) is not Task.ABSORB:
        return base
    if not base.covers(spec.id):
        check_reference(catalog, catalog_dir)
    return calibration_for(
        spec, base, config.surface, lambda: calibrate_object(spec, catalog, options.seed), notify=notify,
        catalog_option=catalog_option(catalog_dir),
    )


def run_haptic_task(
    spec: ObjectSpec,
    options: HapticOptions,
    config: WorldConfig = WorldConfig(),
    params: StrokeParameters = StrokeParameters(),
    calibration: AbsorbCalibration | None = None,
) -> HapticResult:
    """Run one haptic scenario end to end (module docstring, steps 1-5).

    Seeds: one `numpy.random.SeedSequence` per purpose, keyed (seed, tool, purpose) as
    the run log keys stages; the dirt patch is the table's, as in `bootstrap wipe`.
    ``calibration`` holds the absorb contact models (default: the shipped ones; see
    `bootstrap.experiments.haptic_calibration.calibration_for` for a tool they lack).
    """
    check_options(options)
    calibration = calibration_or_shipped(calibration)
    started = time.perf_counter()
    task = Task(options.task)
    seed, tool_id = options.seed, spec.id
    dirt_rng = stage_rng(seed, "table", "dirt_patch")
    with World(spec, config, stage_rng(seed, tool_id, f"haptic-{task.value}-sensor"), dirt_rng=dirt_rng) as world:
        tool = tool_footprint(world.spec, calibration.sphere_indentation_share.get(world.spec.id))
        scenario = build_scenario(task, config, tool, _reach_of(world, params))
        if scenario.board is not None:
            chippings = ChippingSpec(count=options.chippings, spawn_region=scenario.medium_region)
            world.add_chipping_bed(scenario.board, chippings, tool, stage_rng(seed, tool_id, f"haptic-{task.value}-chippings"))
        pushes = plan_pushes(
            stage_rng(seed, tool_id, f"haptic-{task.value}-pushes"), options.pushes, scenario.strokes, params.slide_speed_m_s
        )
        truth_maps = {"start": _snapshot(world, scenario)}
        motion = execute_strokes(world, scenario.strokes, scenario.surface_z_m, params, pushes, scenario.surface_region)
        world.settle(0.5)  # chippings come to rest before they are counted
        truth_after = truth_remaining(world, scenario)
        truth_maps["after"] = _snapshot(world, scenario)

        model = contact_model_for(tool_id, task, calibration)
        patch_fill = calibration.patch_fill if task is Task.ABSORB else 1.0
        particle_rng = stage_rng(seed, tool_id, f"haptic-{task.value}-particles")
        if task is Task.ABSORB:
            centre, radii = scenario.medium_ellipse
            start_particles = ParticleSet.uniform_ellipse(particle_rng, options.particles, centre, radii)
        else:
            start_particles = ParticleSet.uniform_box(particle_rng, options.particles, scenario.medium_region)
        estimate_rng = stage_rng(seed, tool_id, f"haptic-{task.value}-estimate")
        first = estimate_effect(motion.record(), start_particles, tool, task, model, estimate_rng, scenario.surface_region)
        precision, recall = disturbance_scores(first.labels, motion.disturbed)
        estimate_after = estimated_remaining(first.particles, scenario, patch_fill)
        if estimate_after > DONE_SHARE:
            waypoints = recovery_waypoints(first.particles, bandwidth_m=recovery_bandwidth(tool), goal=scenario.goal_region)
        else:
            waypoints = np.empty((0, 2))
        plan = recovery_strokes(scenario, waypoints, tool, reachable=_reach_of(world, params))
        recovery_motion = execute_strokes(world, plan, scenario.surface_z_m, params, (), scenario.surface_region)
        world.settle(0.5)
        truth_recovered = truth_remaining(world, scenario)
        truth_maps["recovered"] = _snapshot(world, scenario)
        if len(recovery_motion):
            second = estimate_effect(
                recovery_motion.record(), first.particles, tool, task, model, estimate_rng, scenario.surface_region
            )
            recovered_particles = second.particles
        else:
            second, recovered_particles = None, first.particles
        extent = None
        if task is Task.ABSORB:
            dirt = world.dirt
            extent = (float(dirt.cell_x[0]), float(dirt.cell_y[0]), float(dirt.cell_x[-1]), float(dirt.cell_y[-1]))
    result = HapticResult(
        task=task.value,
        tool=tool_id,
        pushes=options.pushes,
        truth_remaining=truth_after,
        estimated_remaining=estimate_after,
        disturbed_precision=precision,
        disturbed_recall=recall,
        after_recovery_truth=truth_recovered,
        after_recovery_estimated=estimated_remaining(recovered_particles, scenario, patch_fill),
        wall_s=0.0,
        scenario=scenario,
        model=model,
        push_plan=pushes,
        waypoints_m=waypoints,
        recovery=plan,
        motion=motion,
        recovery_motion=recovery_motion,
        estimates={"start": start_particles, "after": first.particles, "recovered": recovered_particles, "motion": first, "recovery": second},
        truth_maps=truth_maps,
        truth_extent_m=extent,
    )
    result.wall_s = time.perf_counter() - started
    return result
