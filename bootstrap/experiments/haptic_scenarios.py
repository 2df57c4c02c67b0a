"""Physical scenarios of the haptic effect-inference paper: absorb, collect, skim, with pushes and recovery.

haptic-effect-inference Sec. IV-V on the simulated world (`bootstrap.sim.world`):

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
   0.9-1.2 s (`PushSettings`).  The saturated eq. (2) loop backs off and the tool leaves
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

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from bootstrap.catalog import ObjectSpec
from bootstrap.errors import BadInput, ControlError
from bootstrap.geometry import Footprint, Region, footprint_half_extents
from bootstrap.haptic import ParticleSet, SampleLabel, Task, estimate_effect, recovery_waypoints
from bootstrap.experiments.haptic_calibration import calibrate_object, calibration_for
from bootstrap.haptic.calibration import AbsorbCalibration, calibration_or_shipped, contact_model_for
from bootstrap.haptic.contact_model import ContactModel
from bootstrap.seeding import stage_rng
from bootstrap.sensors.haptic import tool_footprint
from bootstrap.sim.arm_model import LEVEL_FLANGE_MATRIX
from bootstrap.sim.chippings import BoardSpec, ChippingSpec
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.strokes import MotionTelemetry, Push, Stroke, StrokeParameters, execute_strokes

TASKS = tuple(task.value for task in Task)

MAX_PUSHES = 6
DONE_SHARE = 0.02
"""No recovery motion when the estimate leaves at most this share (the task is done)."""


# ---------------------------------------------------------------- parameters
@dataclass(frozen=True)
class PushSettings:
    """Ranges the seeded pushes are drawn from (SI units).

    The upward part exceeds f0 so that the saturated loop lifts the tool off the surface
    (with less than f0 it would only press less), and by enough (about 2 f0) that the
    sponge, sunk 3 cm into the board at 25 N, is off it within 0.15 s: while it rises the
    tool still touches and pushes, but the estimator already rejects the samples once it
    is 1 cm above the contact plane.  The sideways part pushes the arm away, as a person
    does.  A push lasts longer than the tool takes to slide its own length and a bit
    (6 cm at 8 cm/s: 0.75 s; it also rises for 0.15 s), so the stretch flown over is
    longer than the tool plus the 1 cm the still-touching tool pushes on, and the push
    leaves a trail; after a shorter one the re-landing tool would land on the heap it
    left, and whether it catches it would decide the outcome.  A push starts once the
    slide has settled (``settle_s``) and ends at least ``tail_s`` before the stroke does,
    so that the tool lands again, finishes the stroke, and contact samples outnumber
    pushed ones in every stroke (otherwise the RANSAC plane of eq. (5) may lie through
    the pushed samples instead: seen here with pushes lasting to the stroke's end).
    """

    duration_s: tuple[float, float] = (1.0, 1.2)
    up_force_n: tuple[float, float] = (50.0, 65.0)
    side_force_n: tuple[float, float] = (5.0, 15.0)
    settle_s: float = 0.6
    tail_s: float = 0.8


@dataclass(frozen=True)
class HapticScenario:
    """Where the medium is, what to achieve, and the planned motion (world frame, m)."""

    task: Task
    medium_region: Region
    """Where the medium lies (the particles' start area; the chippings' spawn area)."""
    strokes: tuple[Stroke, ...]
    surface_z_m: float
    board: BoardSpec | None = None
    goal_region: Region | None = None
    surface_region: Region | None = None
    """skim: the board, off whose edge the chippings go."""
    medium_ellipse: tuple[tuple[float, float], tuple[float, float]] | None = None
    """absorb: the dirt area as (centre, radii) (m)."""


@dataclass(frozen=True)
class HapticOptions:
    """What the user chose for one `bootstrap haptic` run."""

    task: str = "collect"
    pushes: int = 0
    seed: int = 0
    chippings: int = 300
    particles: int = 3000


# ------------------------------------------------------------------ geometry
def lane_positions(low_m: float, high_m: float, half_width_m: float, overlap: float = 0.2) -> np.ndarray:
    """Centres of parallel lanes of a tool ``2 half_width_m`` wide covering [low, high] (m).

    Neighbouring lanes overlap by at least ``overlap`` of the tool's width; the outer
    lanes' edges are on the interval's ends.
    """
    width = high_m - low_m
    if width <= 2 * half_width_m:
        return np.array([(low_m + high_m) / 2])
    n = int(math.ceil((width - 2 * half_width_m) / (2 * half_width_m * (1 - overlap)))) + 1
    return np.linspace(low_m + half_width_m, high_m - half_width_m, n)


def build_scenario(
    task: Task | str,
    config: WorldConfig,
    tool: Footprint,
    reachable: Callable[[float, float], bool] | None = None,
) -> HapticScenario:
    """The scene and planned motion of a task around the world's wiping centre.

    Layout (cx, cy = `WorldConfig.wipe_centre_xy_m`), chosen inside the arm's reach with
    the tool pressed level:

    * collect: board 30 x 22 cm centred on (cx, cy); chippings over 13 x 13 cm on its
      -x side; goal region 9 x 13 cm on its +x side; strokes in +x from behind the
      chippings, converging on the goal (the paper's arrow), each ending with the tool
      in the goal.
    * skim: board 24 x 22 cm whose +x edge is 9 cm right of cx; chippings over
      13 x 13 cm; strokes in +x from behind the chippings until the tool's trailing edge
      has passed the board's edge.
    * absorb: the task's dirt ellipse (`WorldConfig.patch_radii_m`): a serpentine of lanes
      along the tool's longer side (y for the sponge: 9 cm under each point per pass),
      1 cm beyond the ellipse (`_absorb_serpentine`), with neighbouring lanes overlapping
      by 2 cm, then the same path back as a second stroke, so every point is wiped twice.
      ``reachable(x, y)`` (the arm's reach with the tool pressed level) shortens lanes the
      arm cannot finish (the +y ends).
    """
    task = Task(task)
    cx, cy = config.wipe_centre_xy_m
    ex, ey = footprint_half_extents(tool)
    margin = 0.005
    if task is Task.ABSORB:
        rx, ry = config.patch_radii_m
        return HapticScenario(
            task=task,
            medium_region=(cx - rx, cy - ry, cx + rx, cy + ry),
            strokes=(Stroke(path := _absorb_serpentine((cx, cy), (rx, ry), (ex, ey), reachable)), Stroke(path[::-1])),
            surface_z_m=config.table_top_z_m,
            medium_ellipse=((cx, cy), (rx, ry)),
        )
    medium_half_y = 0.065
    lanes = lane_positions(cy - medium_half_y - margin, cy + medium_half_y + margin, ey)
    if task is Task.COLLECT:
        board = BoardSpec((cx, cy), (0.15, 0.11))
        medium = (cx - 0.09, cy - medium_half_y, cx + 0.04, cy + medium_half_y)
        goal = (cx + 0.05, cy - medium_half_y, cx + 0.14, cy + medium_half_y)
        x_start = medium[0] - ex - margin
        x_end = goal[0] + 0.06 - ex  # leading edge 6 cm into the goal
        y_room = max(medium_half_y - ey, 0.0)
        strokes = tuple(
            Stroke(((x_start, float(y)), (x_end, float(cy + np.clip((y - cy) / 2, -y_room, y_room))))) for y in lanes
        )
        return HapticScenario(task, medium, strokes, config.table_top_z_m + board.thickness_m, board, goal_region=goal)
    board = BoardSpec((cx - 0.03, cy), (0.12, 0.11))
    medium = (cx - 0.07, cy - medium_half_y, cx + 0.06, cy + medium_half_y)
    edge = board.region[2]
    x_start = medium[0] - ex - margin
    x_exit = edge + ex + 0.008  # the trailing edge passes the board's edge
    strokes = tuple(Stroke(((x_start, float(y)), (x_exit, float(y)))) for y in lanes)
    return HapticScenario(
        task, medium, strokes, config.table_top_z_m + board.thickness_m, board, surface_region=board.region
    )


def _absorb_serpentine(
    centre: tuple[float, float],
    radii: tuple[float, float],
    half: tuple[float, float],
    reachable: Callable[[float, float], bool] | None,
    margin_m: float = 0.01,
) -> tuple[tuple[float, float], ...]:
    """Serpentine over an ellipse: lanes along the tool's longer side, each as long as the ellipse there.

    Lanes are ``lane_positions`` across the ellipse (plus ``margin_m``); a lane runs
    until the tool has fully passed the ellipse's extent at the lane's edge nearest the
    centre, plus the margin, then shortened by bisection to what is ``reachable``.
    Returns the path's points (world x-y, m).
    """
    (cx, cy), (rx, ry), (ex, ey) = centre, radii, half
    along_y = ey >= ex
    # u: across the lanes, v: along them (world x/y or y/x).
    cu, cv, ru, rv, hu, hv = (cx, cy, rx, ry, ex, ey) if along_y else (cy, cx, ry, rx, ey, ex)

    def point(u: float, v: float) -> tuple[float, float]:
        return (float(u), float(v)) if along_y else (float(v), float(u))

    def clip(u: float, inner: float, outer: float) -> float:
        if reachable is None or reachable(*point(u, outer)):
            return outer
        for _ in range(12):  # bisection to 0.1 mm on a 30 cm lane
            middle = (inner + outer) / 2
            inner, outer = (middle, outer) if reachable(*point(u, middle)) else (inner, middle)
        return inner

    path: list[tuple[float, float]] = []
    for i, u in enumerate(lane_positions(cu - ru - margin_m, cu + ru + margin_m, hu)):
        nearest = max(abs(u - cu) - hu, 0.0)
        extent = rv * math.sqrt(max(1.0 - (nearest / ru) ** 2, 0.0)) + margin_m + hv
        ends = [clip(u, cv, cv - extent), clip(u, cv, cv + extent)]
        if i % 2:
            ends.reverse()
        path += [point(u, ends[0]), point(u, ends[1])]
    return tuple(path)


def plan_pushes(
    rng: np.random.Generator,
    n: int,
    strokes: Sequence[Stroke],
    slide_speed_m_s: float,
    settings: PushSettings = PushSettings(),
) -> tuple[Push, ...]:
    """``n`` seeded pushes spread over the strokes (at most one per stroke while strokes last).

    Strokes are drawn without replacement (then again for the rest).  A stroke's pushes
    share its window from ``settle_s`` after the slide starts to ``tail_s`` before it
    ends, split evenly; each starts uniformly where it still ends in its share (at the
    share's start when the share is shorter than the push).
    """
    if n <= 0:
        return ()
    order: list[int] = []
    while len(order) < n:
        order += [int(i) for i in rng.permutation(len(strokes))]
    order = order[:n]
    pushes = []
    for stroke in sorted(set(order)):
        count = order.count(stroke)
        slide_s = strokes[stroke].length_m / slide_speed_m_s
        share = max(slide_s - settings.settle_s - settings.tail_s, 0.0) / count
        for k in range(count):
            duration = float(rng.uniform(*settings.duration_s))
            begin = settings.settle_s + k * share
            start = float(rng.uniform(begin, begin + max(share - duration, 0.0)))
            up = float(rng.uniform(*settings.up_force_n))
            side = float(rng.uniform(*settings.side_force_n))
            angle = float(rng.uniform(0.0, 2 * math.pi))
            pushes.append(Push(stroke, start, duration, (side * math.cos(angle), side * math.sin(angle), up)))
    return tuple(pushes)


# ------------------------------------------------------------------ recovery
def recovery_bandwidth(tool: Footprint) -> float:
    """KDE bandwidth (m) of the recovery waypoints: a third of the tool's smaller half extent (1 cm for sponge_s).

    Heaps left by a push are a tool width long and a few centimetres across; with the
    estimator's default of 2 cm the heaps of two lanes merge into one basin and one
    waypoint (seen here), and the strokes from it miss the other heap.
    """
    return min(footprint_half_extents(tool)) / 3.0


def recovery_strokes(
    scenario: HapticScenario,
    waypoints_m: np.ndarray,
    tool: Footprint,
    approach_m: float = 0.025,
    reachable: Callable[[float, float], bool] | None = None,
) -> tuple[Stroke, ...]:
    """The recovery motion planned from KDE waypoints (K, 2) of the remaining particles (Sec. V).

    collect: from ``approach_m`` behind each waypoint (seen from the goal) to the goal,
    farthest waypoint first; skim: from behind each waypoint off the board's edge, as
    the planned strokes; absorb: one pass along the tool's longer side over each
    waypoint, two tool lengths long, as the planned serpentine (ends shortened to what
    is ``reachable``).  A single waypoint gets two lanes, half a tool width either side
    of it: a trail left by a push is a lane wide, and one straight stroke alone is a
    line of samples, through which the estimator's RANSAC plane (eq. 5) can tilt freely.
    """
    ex, ey = footprint_half_extents(tool)
    points = np.asarray(waypoints_m, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return ()
    single = len(points) == 1
    if scenario.task is Task.ABSORB:
        along_y = ey >= ex
        hu, hv = (ex, ey) if along_y else (ey, ex)
        out = []
        for x, y in points:
            u, v = (x, y) if along_y else (y, x)
            lanes = (u - hu / 2, u + hu / 2) if single else (u,)
            path: list[tuple[float, float]] = []
            for i, lane in enumerate(lanes):
                ends = [v - 2 * hv, v + 2 * hv][:: -1 if i % 2 else 1]
                for end in ends:
                    xy = (lane, end) if along_y else (end, lane)
                    if reachable is not None and not reachable(*xy):
                        inner, outer = v, end
                        for _ in range(12):
                            middle = (inner + outer) / 2
                            probe = (lane, middle) if along_y else (middle, lane)
                            inner, outer = (middle, outer) if reachable(*probe) else (inner, middle)
                        xy = (lane, inner) if along_y else (inner, lane)
                    path.append((float(xy[0]), float(xy[1])))
            out.append(Stroke(tuple(path)))
        return tuple(out)
    offsets = (-ey / 2, ey / 2) if single else (0.0,)
    board = scenario.board.region
    y_min, y_max = board[1] + ey, board[3] - ey
    if scenario.task is Task.SKIM:
        x_exit = scenario.strokes[0].path_xy_m[-1][0]
        out = []
        for x, y in points:
            x_start = max(x - ex - approach_m, board[0] + ex)
            for dy in offsets:
                lane = float(np.clip(y + dy, y_min, y_max))
                out.append(Stroke(((x_start, lane), (x_exit, lane))))
        return tuple(out)
    goal = scenario.goal_region
    x_end = scenario.strokes[0].path_xy_m[-1][0]
    y_room = max((goal[3] - goal[1]) / 2 - ey, 0.0)
    y_goal = (goal[1] + goal[3]) / 2
    order = np.argsort(-np.abs(points[:, 0] - x_end), kind="stable")
    out = []
    for x, y in points[order]:
        for dy in offsets:
            here = np.array([x, y + dy])
            target = np.array([x_end, y_goal + np.clip(here[1] - y_goal, -y_room, y_room)])
            direction = target - here
            norm = float(np.linalg.norm(direction))
            u = direction / norm if norm > 1e-9 else np.array([1.0, 0.0])
            reach = abs(u[0]) * ex + abs(u[1]) * ey
            start = here - u * (reach + approach_m)
            start[0] = max(start[0], board[0] + ex)
            start[1] = float(np.clip(start[1], y_min, y_max))
            if start[0] >= target[0] - 0.04:  # already at the goal's doorstep: a short push in
                start[0] = target[0] - 0.04
            out.append(Stroke((tuple(start.tolist()), tuple(target.tolist()))))
    return tuple(out)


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
        raise BadInput(f"--push = {options.pushes}: must be an integer from 0 to {MAX_PUSHES}")
    if options.seed < 0:
        raise BadInput(f"--seed = {options.seed}: must be an integer >= 0")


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
) -> AbsorbCalibration:
    """The contact models a scenario estimates with: ``calibration`` (default: shipped), with an absorb tool it
    lacks calibrated first from camera-observed trials (`bootstrap.experiments.haptic_calibration.calibration_for`).

    Collect and skim use the paper's sponge model, so they need no tool calibration.
    """
    base = calibration_or_shipped(calibration)
    if Task(options.task) is not Task.ABSORB:
        return base
    return calibration_for(spec, base, config.surface, lambda: calibrate_object(spec, catalog, options.seed), notify=notify)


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
