"""Plans of the haptic scenarios: where the medium lies, the strokes, the pushes, the recovery motion.

haptic-effect-inference Sec. III-V, as geometry over the world's wiping centre (world
frame, m): `build_scenario` lays out the board, the medium and the goal and plans the
strokes (collect: converging on a goal region; skim: off the board's edge; absorb: a
serpentine over the dirt area and back); `plan_pushes` draws the seeded pushes;
`recovery_strokes` plans the recovery motion from the KDE waypoints of what the
estimator believes is left.  Pure planning: the strokes run on `bootstrap.skills.strokes`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from bootstrap.geometry import Footprint, Region, footprint_half_extents
from bootstrap.haptic import Task
from bootstrap.sim.chippings import BoardSpec
from bootstrap.sim.world import WorldConfig
from bootstrap.skills.strokes import Push, Stroke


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


