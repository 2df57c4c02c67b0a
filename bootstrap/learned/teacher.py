"""The privileged teacher: plans the paper's wiping task from the target's known geometry.

It stands in for the person of the paper's direct teaching (Sec. III) and is used only to
make training data and as the upper-bound baseline; the learned policy never sees it.
From a fixed home pose the pad approaches the bottom of the left side, wipes up the left
side, across the top from left to right and down the right side, keeping its face on the
surface along the normal with a small press, then returns home (paper Sec. V-C).  At a
corner of the profile (a frustum's edges, the triangle's apex) it switches back: lifts
off by `SWITCHBACK_RADIUS_M`, turns about the edge to the next face's normal and presses
again (the force drops to 0 in between, the paper's Fig. 11); over a dome it rolls
continuously.

A demonstration varies as a person's would (`TeachingStyle`): the speed profile (the
approach's and the wipe's durations, the ease within each run), the press depth and the
placement of the target by a few millimetres, all drawn from a seeded generator.

Plans are 108 joint-angle waypoints at 5 Hz (`STEPS`, `STEP_S`), the commands a replay
interpolates at the control rate.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np

from bootstrap.errors import BadInput, ControlError
from bootstrap.sim.kinematics import LOWER_RAD, UPPER_RAD
from bootstrap.sim.target_scene import PadSpec, TargetScene, TargetSceneConfig, face_rotation
from bootstrap.targets import TargetSpec

STEPS: int = 108
"""Steps of one motion (the paper: 21.6 s at 5 Hz)."""

STEP_S: float = 0.2
"""Period of the sensorimotor data and of the policy (s)."""

SWITCHBACK_RADIUS_M: float = 0.02
"""How far the pad stands off an edge while it turns to the next face (m)."""

CORNER_DEG: float = 15.0
"""A turn of the outline's normal by more than this between 1 mm segments is an edge."""

APPROACH_STANDOFF_M: float = 0.04
"""Where the approach ends, off the start point along its normal, before pressing (m)."""

PAD_HALF_WIDTH_M: float = PadSpec().size_mm[1] / 2000.0
"""Half the pad's width across the hand (along the profile), m."""

TABLE_CLEARANCE_M: float = 0.008
"""The pad's lower edge stays this far above the table while it wipes (m)."""

RETREAT_CLEARANCE_M: float = 0.06
"""On the way home the pad passes this far above the target's top (m)."""

HOME_OFFSET_M: tuple[float, float] = (-0.15, 0.14)
"""Home TCP (x, z) relative to the nominal target position (m)."""

HOME_NORMAL: tuple[float, float] = (-0.7071, 0.7071)
"""At home the pad faces down and right, toward the target (the normal it would press on)."""

NOMINAL_S = {"hold": 0.6, "approach": 3.0, "press": 0.6, "wipe": 10.0, "switchback": 1.0, "lift": 0.6, "retreat": 3.0}
"""Nominal phase durations (s); a style scales the approach and the wipe."""


@dataclass(frozen=True)
class TeachingStyle:
    """How one demonstration (or trial placement) varies.

    Attributes
    ----------
    approach_scale, wipe_scale : float
        Factors on the nominal approach and wipe durations.
    ease : float
        Exponent of the time warp within each wiping run (1: symmetric ease in and out).
    press_m : float
        Press depth of the pad's face into the surface (m).
    offset_xy_m : tuple of float
        Placement jitter of the target (m), world x and y.
    """

    approach_scale: float = 1.0
    wipe_scale: float = 1.0
    ease: float = 1.0
    press_m: float = 0.005
    offset_xy_m: tuple[float, float] = (0.0, 0.0)

    def to_dict(self) -> dict:
        """JSON form."""
        return {**asdict(self), "offset_xy_m": list(self.offset_xy_m)}


def sample_style(rng: np.random.Generator, jitter_m: float) -> TeachingStyle:
    """A person's variation: speeds within +-12 %, ease 0.85-1.15, press 3-6 mm, placement +-``jitter_m``."""
    return TeachingStyle(
        approach_scale=float(rng.uniform(0.88, 1.12)),
        wipe_scale=float(rng.uniform(0.88, 1.12)),
        ease=float(rng.uniform(0.85, 1.15)),
        press_m=float(rng.uniform(0.003, 0.006)),
        offset_xy_m=(float(rng.uniform(-jitter_m, jitter_m)), float(rng.uniform(-jitter_m, jitter_m))),
    )


def placement_jitter(rng: np.random.Generator, jitter_m: float) -> tuple[float, float]:
    """A trial's seeded placement of the target (m), world x and y."""
    return (float(rng.uniform(-jitter_m, jitter_m)), float(rng.uniform(-jitter_m, jitter_m)))


def _angle(normal: np.ndarray) -> float:
    """Angle (rad) of an outward normal (x, z) from straight up, positive toward +x."""
    return float(np.arctan2(normal[0], normal[1]))


def _ease(tau: np.ndarray, exponent: float = 1.0) -> np.ndarray:
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(tau, 0.0, 1.0) ** exponent)


def wipe_runs(spec) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Contact runs of the wipe: (first, last) dense-profile indices, and the smoothed normals (N, 2).

    The wipe starts on the left side where the pad's lower edge clears the table and ends
    at the mirror point on the right; it is cut into runs at the outline's edges.
    """
    path = spec.profile_path
    normals = path.normals
    angles = np.arctan2(normals[:, 0], normals[:, 1])
    turn = np.degrees(np.abs(np.diff(angles)))
    corners = np.flatnonzero(turn > CORNER_DEG) + 1
    # Smooth the polyline's piecewise-constant normals within each run (a dome's 3.75 degree steps).
    bounds = [0, *corners.tolist(), len(angles)]
    smooth = angles.copy()
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b - a > 9:
            kernel = np.ones(9) / 9
            padded = np.pad(angles[a:b], 4, mode="edge")
            smooth[a:b] = np.convolve(padded, kernel, mode="valid")
    normal = np.column_stack((np.sin(smooth), np.cos(smooth)))
    tangent_z = np.abs(normal[:, 0])  # |t_z| of the tangent (-n_z, n_x)
    clear = path.points_m[:, 1] - PAD_HALF_WIDTH_M * tangent_z >= TABLE_CLEARANCE_M
    start = int(np.argmax(clear))
    end = int(len(clear) - 1 - np.argmax(clear[::-1]))
    cuts = [c for c in corners if start < c < end]
    runs, a = [], start
    for c in cuts:
        runs.append((a, c - 1))
        a = c
    runs.append((a, end))
    return runs, normal


def teacher_path(spec, style: TeachingStyle, home_xz_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The task as TCP points (STEPS, 2), target frame (x, z) in m, and pad normals (STEPS, 2), at 5 Hz.

    ``home_xz_m`` is the home TCP in the target frame (it moves with the placement jitter).
    The normal is the outward normal of the surface the pad faces (the pad looks along -normal).
    """
    path = spec.profile_path
    runs, normal = wipe_runs(spec)
    points = path.points_m
    lengths = np.array([path.arc_m[b] - path.arc_m[a] for a, b in runs])
    switchbacks = len(runs) - 1
    wipe_s = NOMINAL_S["wipe"] * style.wipe_scale
    run_s = wipe_s * lengths / lengths.sum()
    # Timeline: (start time, duration, kind, data) of each segment.
    segments = []
    t = NOMINAL_S["hold"]
    first, last = runs[0][0], runs[-1][1]
    start_in = points[first] - style.press_m * normal[first]
    start_off = points[first] + APPROACH_STANDOFF_M * normal[first]
    end_off = points[last] + APPROACH_STANDOFF_M * normal[last]
    home_angle = _angle(np.asarray(HOME_NORMAL))

    def add(duration: float, fn) -> None:
        nonlocal t
        segments.append((t, duration, fn))
        t += duration

    def move(p0, a0, p1, a1):
        return lambda tau: (p0 + _ease(tau)[:, None] * (p1 - p0), a0 + _ease(tau) * (a1 - a0))

    add(NOMINAL_S["approach"] * style.approach_scale, move(home_xz_m, home_angle, start_off, _angle(normal[first])))
    add(NOMINAL_S["press"], move(start_off, _angle(normal[first]), start_in, _angle(normal[first])))
    for k, (a, b) in enumerate(runs):
        def run(tau, a=a, b=b):
            s = path.arc_m[a] + _ease(tau, style.ease) * (path.arc_m[b] - path.arc_m[a])
            i = np.clip(np.searchsorted(path.arc_m, s), a, b)
            return points[i] - style.press_m * normal[i], np.arctan2(normal[i, 0], normal[i, 1])

        add(run_s[k], run)
        if k < switchbacks:
            corner = points[b + 1]
            a0, a1 = _angle(normal[b]), _angle(normal[b + 1])

            def switchback(tau, corner=corner, a0=a0, a1=a1, press=style.press_m):
                # Lift a quarter, turn about the edge half, press a quarter of the time.
                lift = np.clip(tau / 0.25, 0, 1)
                turn = np.clip((tau - 0.25) / 0.5, 0, 1)
                drop = np.clip((tau - 0.75) / 0.25, 0, 1)
                angle = a0 + _ease(turn) * (a1 - a0)
                radius = -press + _ease(lift) * (SWITCHBACK_RADIUS_M + press) - _ease(drop) * (SWITCHBACK_RADIUS_M + press)
                return corner + radius[:, None] * np.column_stack((np.sin(angle), np.cos(angle))), angle

            add(NOMINAL_S["switchback"], switchback)
    end_in = points[last] - style.press_m * normal[last]
    add(NOMINAL_S["lift"], move(end_in, _angle(normal[last]), end_off, _angle(normal[last])))
    # Back home over the top of the target, never through it.
    over = max(float(home_xz_m[1]), spec.height_mm / 1000.0 + RETREAT_CLEARANCE_M)
    above_end, above_home = np.array([end_off[0], over]), np.array([home_xz_m[0], over])
    retreat = NOMINAL_S["retreat"]
    add(0.3 * retreat, move(end_off, _angle(normal[last]), above_end, 0.0))
    add(0.5 * retreat, move(above_end, 0.0, above_home, home_angle))
    add(0.2 * retreat, move(above_home, home_angle, home_xz_m, home_angle))
    if t > STEPS * STEP_S:
        raise ValueError(f"the teacher's plan takes {t:.1f} s, more than the {STEPS * STEP_S:.1f} s of a motion")
    times = np.arange(STEPS) * STEP_S
    tcp = np.repeat(home_xz_m[None, :], STEPS, axis=0).astype(float)
    angle = np.full(STEPS, home_angle)
    for start, duration, fn in segments:
        inside = (times >= start) & (times < start + duration)
        if inside.any():
            p, a = fn((times[inside] - start) / duration)
            tcp[inside], angle[inside] = p, a
    return tcp, np.column_stack((np.sin(angle), np.cos(angle)))


def home_tcp_world(scene: TargetScene) -> np.ndarray:
    """The home TCP (3,), world frame: fixed relative to the nominal target position."""
    x, y = scene.config.target_xy_m
    return np.array([x + HOME_OFFSET_M[0], y - 0.08, scene.config.table_top_z_m + HOME_OFFSET_M[1]])


def home_pose(scene: TargetScene) -> np.ndarray:
    """Joint angles (7,) of the home pose (the same for every target and placement)."""
    return solve_seeded(scene, np.zeros(7), home_tcp_world(scene), face_rotation(np.asarray(HOME_NORMAL)))


def solve_seeded(scene: TargetScene, q_seed: np.ndarray, tcp: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """IK from ``q_seed``, then from fixed other seeds; ControlError when none reaches the pose."""
    seeds = [np.asarray(q_seed, float), np.zeros(7)]
    rng = np.random.default_rng(1)
    seeds += [rng.uniform(LOWER_RAD, UPPER_RAD) for _ in range(8)]
    error: ControlError | None = None
    for seed in seeds:
        try:
            return scene.solve_face(seed, tcp, rotation)
        except ControlError as exc:
            error = exc
    raise error


def plan_joints(scene: TargetScene, style: TeachingStyle) -> np.ndarray:
    """The teacher's joint waypoints (STEPS, 7) for the scene's target and placement.

    They are solved for `teacher_path`'s TCP points and normals, step by step from the home pose.
    """
    home_world = home_tcp_world(scene)
    home_xz = (home_world - scene.origin_m)[[0, 2]]
    tcp, normals = teacher_path(scene.spec, style, home_xz)
    world = scene.to_world(tcp)
    q = home_pose(scene)
    joints = np.zeros((STEPS, 7))
    for k in range(STEPS):
        q = solve_seeded(scene, q, world[k], face_rotation(normals[k]))
        joints[k] = q
    return joints


def check_reachable(targets: Mapping[str, TargetSpec], config: TargetSceneConfig, jitter_m: float) -> None:
    """Refuse, before a run starts, a target whose wipe the arm cannot follow.

    The teacher's nominal plan (5 mm press, nominal speeds) is solved for every target at
    the four corners of its placement jitter (+-``jitter_m`` in world x and y).  A
    demonstration that draws a pose the arm cannot take draws again (`bootstrap.learned.run`).

    Raises
    ------
    BadInput
        Naming the target's file, its size and what the arm failed to reach.
    """
    # + 0.0: no "-0" placement in the message; without a jitter the four corners are one
    corners = list(dict.fromkeys((sx * jitter_m + 0.0, sy * jitter_m + 0.0) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)))
    for spec in targets.values():
        for offset in corners:
            error = nominal_plan_error(spec, config, offset)
            if error is not None:
                size = f"{spec.bottom_width_mm:g}/{'-' if spec.upper_width_mm is None else f'{spec.upper_width_mm:g}'}/{spec.height_mm:g} mm"
                raise BadInput(
                    f"{spec.source}: the arm cannot wipe this {spec.profile} ({size}, placed "
                    f"{offset[0] * 1000:+.0f}/{offset[1] * 1000:+.0f} mm): {error}; the shipped targets "
                    f"(objects/targets) are all reachable"
                )


def nominal_plan_error(spec: TargetSpec, config: TargetSceneConfig, offset_xy_m: tuple[float, float]) -> ControlError | None:
    """Why the teacher's nominal plan (5 mm press, nominal speeds) fails for ``spec`` placed at ``offset_xy_m`` (m); None if the arm can follow it."""
    with TargetScene(spec, config, np.random.default_rng(0), offset_xy_m) as scene:
        try:
            plan_joints(scene, TeachingStyle(offset_xy_m=offset_xy_m))
        except ControlError as error:
            return error
    return None

