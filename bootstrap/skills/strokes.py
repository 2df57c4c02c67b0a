"""Strokes over a surface with force control on z: the stroke controller of the haptic scenarios.

A stroke is: travel in the air at the clearance height, a guarded approach, a press by
the tool's compression, a slide with eq. (2) of learn-to-wipe on z
(z' = k_f (|f| - f0), f0 = 25 N), and a lift (`_Vertical`).  The held sponge sinks 3 cm
into the surface at 25 N, so on its way in and out it presses with 5-17 N while more
than the estimator's 1 cm above the contact plane, which the estimator must call a
disturbance: approach (0.7 m/s), press by the tool's compression and lift (0.5 m/s)
are fast to keep that transit to 1-2 samples.  The wrist force is read averaged over
each control period (`bootstrap.sim.world.World.filtered_wrist_force`); the
end-of-period sample reads a motion-dependent bias that looks like pressing on every lift.

External pushes (`Push`) act on the held object at given times of a stroke's slide; the
steps with a push acting are the truth labels of disturbance in `MotionTelemetry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from bootstrap.errors import ControlError
from bootstrap.geometry import Region
from bootstrap.haptic import HapticRecord
from bootstrap.sim.world import World
from bootstrap.skills.wiping import WipeParameters

PHASE_TRAVEL, PHASE_APPROACH, PHASE_SLIDE, PHASE_LIFT = 0, 1, 2, 3
PHASE_NAMES = ("travel", "approach", "slide", "lift")


@dataclass(frozen=True)
class StrokeParameters:
    """How a stroke is executed (SI units).

    Attributes
    ----------
    force_target_n : f0 of eq. (2), the paper's 25 N.
    surface_gain_m_s_n : k_f of eq. (2) (as `bootstrap.skills.wiping.WipeParameters`), for
        tools whose contact damping c keeps k_f c <= ``max_damping_gain``; a stiffer tool
        slides with k_f = max_damping_gain / c (see `_Vertical`).
    max_damping_gain : bound on k_f c.  The wrist force is read as its mean over each
        control period, and eq. (2)'s own step dz moves the tool at dz / dt on average
        over the next one, so that reading carries a damping force c dz / dt = k_f c
        (|f| - f0) against the correction.  With the paper's k_f (0.004) the tools of
        k_f c >= 0.361 bounced at half the control rate (+43 / -5 N on alternate samples,
        off the table every other one: the toilet roll, the cardboard box, the styrofoam
        ball and cubes), those of <= 0.335 (the metal can and every softer tool) did not.
        The bound is that measured onset with some margin, not a derived limit (a linear
        loop would ring only near 1; the tool leaving the table breaks it sooner): a third
        lowers the can's k_f by 0.3 % and keeps every softer tool's.
    contact_force_n : touch: the guarded approach stops at this normal force, and below
        it (for a few steps) the force counts as lost; the estimator's f_contact.
    approach_speed_m_s, lift_speed_m_s : vertical speeds of the guarded approach (and
        press) and of the lift.
    slide_speed_m_s : speed along the stroke in contact, slow as the paper's.  The
        estimator's absorb draws once per sample, so its effect grows with the samples a
        point spends under the tool (45 at 8 cm/s under the 6 cm sponge) while the dirt
        field's removal grows with the distance slid: the estimate depends on this speed.
    travel_speed_m_s : speed in the air between strokes.
    acceleration_m_s2 : acceleration limit of approach, lift and travel: the wrist sensor
        also reads the hand's inertia (0.8 kg: 4 N at 5 m/s^2), below
        ``contact_force_n`` so that a lift in free air is not mistaken for contact.
    clearance_m : height of the tool's bottom above the surface when travelling.
    max_descent_m : the guarded approach gives up (ControlError) this far below the
        travel height.
    """

    force_target_n: float = WipeParameters.force_target_n
    surface_gain_m_s_n: float = WipeParameters.surface_gain_m_s_n
    contact_force_n: float = WipeParameters.contact_threshold_n
    max_damping_gain: float = 1.0 / 3.0
    approach_speed_m_s: float = 0.7
    lift_speed_m_s: float = 0.5
    slide_speed_m_s: float = 0.08
    travel_speed_m_s: float = 0.25
    acceleration_m_s2: float = 5.0
    clearance_m: float = 0.05
    max_descent_m: float = 0.12


@dataclass(frozen=True)
class Stroke:
    """A stroke: land at the first point, slide through the others in contact, lift (world x-y, m)."""

    path_xy_m: tuple[tuple[float, float], ...]

    @property
    def length_m(self) -> float:
        """Length of the slide (m)."""
        points = np.asarray(self.path_xy_m)
        return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())

    def point_at(self, distance_m: float) -> np.ndarray:
        """Point (2,) at ``distance_m`` along the path (clipped to its ends)."""
        points = np.asarray(self.path_xy_m, dtype=float)
        for a, b in zip(points[:-1], points[1:]):
            segment = float(np.linalg.norm(b - a))
            if distance_m <= segment or segment == 0.0:
                return a + (b - a) * (min(max(distance_m, 0.0), segment) / segment if segment else 0.0)
            distance_m -= segment
        return points[-1].copy()


@dataclass(frozen=True)
class Push:
    """One external push: on stroke ``stroke``, ``start_s`` after its slide began, for ``duration_s``, force (3,) N."""

    stroke: int
    start_s: float
    duration_s: float
    force_n: tuple[float, float, float]


# ----------------------------------------------------------------- execution
@dataclass(frozen=True)
class MotionTelemetry:
    """Per-control-step record of a motion (T samples, world frame, SI units).

    ``disturbed`` is the truth label: a push acted during the step.  ``phase`` is one
    of `PHASE_NAMES` by index, ``stroke`` the stroke's index.
    """

    t_s: np.ndarray
    command_m: np.ndarray
    tcp_m: np.ndarray
    force_n: np.ndarray
    disturbed: np.ndarray
    phase: np.ndarray
    stroke: np.ndarray

    def record(self) -> HapticRecord:
        """What the estimator may read: times, TCP positions, wrist forces."""
        return HapticRecord(self.t_s, self.tcp_m, self.force_n)

    def __len__(self) -> int:
        return len(self.t_s)


class _Recorder:
    """Collects one telemetry row per control step and keeps the motion's clock."""

    def __init__(self) -> None:
        self.t = 0.0
        self.rows: list[tuple] = []

    def add(self, world: World, command: np.ndarray, force: np.ndarray, disturbed: bool, phase: int, stroke: int) -> None:
        self.rows.append((self.t, command.copy(), world.tcp_position().copy(), force.copy(), disturbed, phase, stroke))

    def telemetry(self) -> MotionTelemetry:
        if not self.rows:
            empty = np.zeros((0, 3))
            return MotionTelemetry(np.zeros(0), empty, empty, empty, np.zeros(0, bool), np.zeros(0, int), np.zeros(0, int))
        t, command, tcp, force, disturbed, phase, stroke = zip(*self.rows)
        return MotionTelemetry(
            np.asarray(t), np.asarray(command), np.asarray(tcp), np.asarray(force),
            np.asarray(disturbed, dtype=bool), np.asarray(phase, dtype=int), np.asarray(stroke, dtype=int),
        )


def _inside(region: Region | None, xy: np.ndarray) -> bool:
    """The point ``xy`` (the tool's centre) lies within ``region`` (True without one)."""
    if region is None:
        return True
    x0, y0, x1, y1 = region
    return x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1


class _Vertical:
    """The z command of a stroke: guarded approach, press, eq. (2), hold.

    * approach: down at the (ramped) approach speed until the normal force -f_z reaches
      ``contact_force_n`` (touch);
    * press: on by the tool's compression at f0, ``f0 / k_tool``, braking to rest at the
      end, as an impedance controller commands a position into the surface; this keeps
      the transit through light contact (pressing, but well above the contact plane)
      short;
    * regulate: eq. (2) of learn-to-wipe on the wrist force's norm, as there: up while
      the force exceeds f0 (a push saturates it and lifts the tool off), down while below,
      with k_f lowered for a stiff tool (`StrokeParameters.max_damping_gain`);
      back to approach once the force has been lost for ``lost_steps`` control steps
      (one low sample is the rebound of a landing, not a loss);
    * hold: the tool's centre is past the surface's edge (skim, ``over_surface`` False):
      never down, neither to find the surface again nor by eq. (2) -- half off the board
      the sponge would tip over the edge and be pressed down onto the table.
    """

    lost_steps = 3

    def __init__(
        self, params: StrokeParameters, dt_s: float, tool_stiffness_n_m: float, z_top_m: float,
        tool_damping_n_s_m: float = 0.0,
    ) -> None:
        self.params, self.dt, self.k_tool, self.z_top = params, dt_s, tool_stiffness_n_m, z_top_m
        self.mode, self.speed, self.press_to, self.lost = "approach", 0.0, 0.0, 0
        self.gain = params.surface_gain_m_s_n
        if self.gain * tool_damping_n_s_m > params.max_damping_gain:
            self.gain = params.max_damping_gain / tool_damping_n_s_m

    def update(self, z_m: float, force_n: np.ndarray, over_surface: bool = True) -> float:
        """The next z command (m) after a step that read ``force_n`` (3,)."""
        params, dt = self.params, self.dt
        f0, normal = params.force_target_n, -float(force_n[2])
        self.lost = self.lost + 1 if normal < params.contact_force_n else 0
        if not over_surface:
            self.mode, self.speed = "hold", 0.0
        elif self.mode == "approach" and normal >= params.contact_force_n:
            self.mode, self.press_to = "press", z_m - f0 / self.k_tool
        elif self.mode == "regulate" and self.lost >= self.lost_steps:
            self.mode, self.speed = "approach", 0.0
        elif self.mode == "hold":
            self.mode = "regulate" if self.lost == 0 else "approach"
        if self.mode == "hold":
            # Eq. (2) may only lift the tool here (a push, or more force than f0).
            z_m += max(self.gain * (float(np.linalg.norm(force_n)) - f0), 0.0) * dt
        elif self.mode == "approach":
            self.speed = min(params.approach_speed_m_s, self.speed + params.acceleration_m_s2 * dt)
            z_m -= self.speed * dt
        elif self.mode == "press":
            remaining = z_m - self.press_to
            # Brake to rest on the press target: v = sqrt(2 a d) with a = v0^2 / (2 d0).
            braking = params.approach_speed_m_s * math.sqrt(max(remaining, 0.0) * self.k_tool / f0)
            self.speed = min(self.speed, max(braking, 0.002 / dt))
            z_m -= min(self.speed * dt, remaining)
            if z_m <= self.press_to + 1e-9:
                self.mode = "regulate"
        elif self.mode == "regulate":
            z_m += self.gain * (float(np.linalg.norm(force_n)) - f0) * dt
        return min(z_m, self.z_top)


def _profile(distance_m: float, top_speed_m_s: float, accel_m_s2: float, dt_s: float) -> list[float]:
    """Positions (m) along a straight move of ``distance_m``, one per control step: trapezoidal speed, ends at rest."""
    out, travelled, speed = [], 0.0, 0.0
    while travelled < distance_m - 1e-9:
        braking = math.sqrt(2 * accel_m_s2 * max(distance_m - travelled, 0.0))
        speed = min(speed + accel_m_s2 * dt_s, top_speed_m_s, max(braking, accel_m_s2 * dt_s))
        travelled = min(distance_m, travelled + speed * dt_s)
        out.append(travelled)
    return out


def execute_strokes(
    world: World,
    strokes: Sequence[Stroke],
    surface_z_m: float,
    params: StrokeParameters = StrokeParameters(),
    pushes: Sequence[Push] = (),
    surface_region: Region | None = None,
) -> MotionTelemetry:
    """Execute strokes with eq. (2) force control on z and the given pushes; return the telemetry.

    The arm is placed above the first stroke's start at the travel height, settles and
    tares its wrist sensor first; the sensor is read averaged over each control period
    (`bootstrap.sim.world.World.filtered_wrist_force`).  ``surface_z_m`` is the height
    of the surface the robot was told to wipe (travel height = surface + clearance); the
    contact itself is found by the guarded approach (`_Vertical`), whose press depth
    uses the tool's contact stiffness and eq. (2)'s gain its damping (the robot knows
    its tool's compliance).  With
    ``surface_region`` (skim) the tool never moves down once its centre has passed the
    region's edge (`_Vertical`'s hold).
    """
    if not strokes:
        return _Recorder().telemetry()
    dt = world.config.control_dt_s
    z_air = surface_z_m + params.clearance_m
    stiffness = world.compliance.stiffness_n_m
    start = np.array([*strokes[0].path_xy_m[0], z_air])
    world.place_tcp(start)
    world.settle(0.3)
    world.tare_force_sensor()
    world.enable_wrist_filter()
    recorder = _Recorder()
    command = start.copy()

    def step(phase: int, index: int, disturbed: bool) -> np.ndarray:
        world.set_tcp_target(command)
        world.step()
        force = world.filtered_wrist_force()
        recorder.t += dt
        recorder.add(world, command, force, disturbed, phase, index)
        return force

    def straight(target: np.ndarray, speed: float, phase: int, index: int) -> None:
        nonlocal command
        origin = command.copy()
        distance = float(np.linalg.norm(target - origin))
        for travelled in _profile(distance, speed, params.acceleration_m_s2, dt):
            command = origin + (target - origin) * (travelled / distance)
            step(phase, index, False)
        command = target.copy()

    for index, stroke in enumerate(strokes):
        straight(np.array([*stroke.path_xy_m[0], z_air]), params.travel_speed_m_s, PHASE_TRAVEL, index)
        vertical = _Vertical(params, dt, stiffness, z_air, world.compliance.damping_n_s_m)
        while vertical.mode != "regulate":
            command[2] = vertical.update(command[2], step(PHASE_APPROACH, index, False))
            if command[2] < z_air - params.max_descent_m:
                raise ControlError(
                    f"guarded approach at {np.round(command[:2], 3).tolist()} m found no surface within "
                    f"{params.max_descent_m * 100:.0f} cm below the travel height"
                )
        length = stroke.length_m
        n = max(1, int(math.ceil(length / (params.slide_speed_m_s * dt))))
        mine = sorted((p for p in pushes if p.stroke == index), key=lambda p: p.start_s)
        active: Push | None = None
        push_end = 0.0
        for k in range(1, n + 1):
            if active is None and mine and (k - 1) * dt >= mine[0].start_s - 1e-9:
                active = mine.pop(0)
                push_end = recorder.t + active.duration_s
                world.apply_external_force(np.asarray(active.force_n))
            command[:2] = stroke.point_at(length * k / n)
            force = step(PHASE_SLIDE, index, active is not None)
            if active is not None and recorder.t >= push_end - 1e-9:
                world.apply_external_force(None)
                active = None
            command[2] = vertical.update(command[2], force, _inside(surface_region, command[:2]))
        if active is not None:
            world.apply_external_force(None)
        straight(np.array([*command[:2], z_air]), params.lift_speed_m_s, PHASE_LIFT, index)
    return recorder.telemetry()
