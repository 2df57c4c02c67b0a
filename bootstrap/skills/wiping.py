"""The wiping skill: ground the periodic DMP on the surface, then wipe with amplitude adaptation.

learn-to-wipe Sec. III-B/C and IV-A, on the simulated world (`bootstrap.sim.world`):

* `ground_action` (iteration 1, the reference object): learn x, y of the periodic DMP
  from the shipped human demonstration, then adapt it to the table by force feedback,
  eqs. (2)-(3), and learn the z transformation system from the resulting z_w(t).  The
  DMP is reproduced repeatedly (learned z as feedforward, eq. (2) correcting on top)
  until the force meets its band and the correction has died out.
* `wipe_trial`: reproduce the grounded DMP with amplitude a; with adaptation on, a is
  explored online by eq. (5) during the periodic part; the trial's amplitude is the
  mean of a(t) over that part.

The z system is anchored at the approach height (not at its mean, as the paper does for
x and y), so its forcing term encodes the press depth below the approach height and the
amplitude scales pattern size and press depth together.  The movement is commanded for
the reference object's height (the DMP lives in hand coordinates), so a taller or a
stiffer object pushes harder for the same command and ends with a smaller amplitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from bootstrap.errors import ControlError
from bootstrap.primitives.demonstration import load_demonstration
from bootstrap.primitives.fitting import fit_dimension, learn_from_demonstration
from bootstrap.primitives.integrator import DMPIntegrator
from bootstrap.primitives.learned import LearnedDMP
from bootstrap.records import check_range
from bootstrap.skills.action import GroundedAction
from bootstrap.skills.force_adaptation import amplitude_update, fraction_in_band, surface_velocity
from bootstrap.skills.limits import MAX_FORCE_TARGET_N, MAX_PERIODS
from bootstrap.sim.world import World


@dataclass(frozen=True)
class WipeParameters:
    """Settings of the wiping skill (SI units).

    Attributes
    ----------
    force_target_n : f0 of eqs. (2) and (5), the paper's 25 N.
    force_band_n : rho of eq. (5): the force counts as optimal within f0 +- rho.
    b_minus : b- of eq. (5), per control step; b+ = 2 - b-.
    surface_gain_m_s_n : k_f of eq. (2).
    clearance_m : approach height of the reference object's bottom above the table; it
        must exceed the tallest safe object's height minus the reference's (71 mm).
    adaptation_periods : periods per reproduction during surface adaptation.
    adaptation_max_reproductions : bound on the reproductions of surface adaptation.
    adaptation_band_fraction : share of in-band contact samples that ends adaptation.
    adaptation_correction_m : largest remaining eq. (2) correction that ends adaptation.
    contact_threshold_n : wrist force norm above which a sample counts as in contact.
    settled_band_fraction : share of a period's in-contact samples within the force band
        before an effect sensor's eq. (1) may end an adaptive trial: a dirt level that has
        stopped changing while the amplitude is still far from its band (a tall object
        pressing at 100 N) has not converged.
    """

    force_target_n: float = 25.0
    force_band_n: float = 2.5
    b_minus: float = 0.995
    surface_gain_m_s_n: float = 0.004
    clearance_m: float = 0.08
    adaptation_periods: int = 2
    adaptation_max_reproductions: int = 6
    adaptation_band_fraction: float = 0.8
    adaptation_correction_m: float = 0.002
    contact_threshold_n: float = 5.0
    settled_band_fraction: float = 0.5

    def __post_init__(self) -> None:
        check_range("force_target_n", self.force_target_n, 0.0, MAX_FORCE_TARGET_N, low_open=True)
        check_range("b_minus", self.b_minus, 0.0, 1.0, low_open=True, high_open=True)
        for name in ("force_band_n", "surface_gain_m_s_n", "clearance_m"):
            check_range(name, getattr(self, name), 0.0, low_open=True)
        check_range("adaptation_periods", self.adaptation_periods, 1, MAX_PERIODS, integer=True)
        check_range("adaptation_max_reproductions", self.adaptation_max_reproductions, 1, 60, integer=True)  # 10x the default
        for name in ("adaptation_band_fraction", "settled_band_fraction"):
            check_range(name, getattr(self, name), 0.0, 1.0)
        for name in ("adaptation_correction_m", "contact_threshold_n"):
            check_range(name, getattr(self, name), 0.0)


@dataclass
class Telemetry:
    """Per-control-step record of a trial (arrays of length T, world frame, SI units)."""

    t_s: list[float] = field(default_factory=list)
    command_m: list[np.ndarray] = field(default_factory=list)
    tcp_m: list[np.ndarray] = field(default_factory=list)
    force_n: list[np.ndarray] = field(default_factory=list)
    amplitude: list[float] = field(default_factory=list)
    period: list[int] = field(default_factory=list)
    normal_force_truth_n: list[float] = field(default_factory=list)

    def append(self, world: World, t: float, command: np.ndarray, force: np.ndarray, amplitude: float, period: int) -> None:
        """Add one control step (the TCP pose and the true contact force are read from ``world``)."""
        self.t_s.append(t)
        self.command_m.append(command)
        self.tcp_m.append(world.tcp_position())
        self.force_n.append(force)
        self.amplitude.append(amplitude)
        self.period.append(period)
        self.normal_force_truth_n.append(world.last_normal_force)

    def arrays(self) -> dict[str, np.ndarray]:
        """The record as numpy arrays: t_s (T,), command_m (T, 3), tcp_m (T, 3), force_n (T, 3), ..."""
        return {
            "t_s": np.asarray(self.t_s),
            "command_m": np.asarray(self.command_m).reshape(-1, 3),
            "tcp_m": np.asarray(self.tcp_m).reshape(-1, 3),
            "force_n": np.asarray(self.force_n).reshape(-1, 3),
            "amplitude": np.asarray(self.amplitude),
            "period": np.asarray(self.period, dtype=int),
            "normal_force_truth_n": np.asarray(self.normal_force_truth_n),
        }


@dataclass(frozen=True)
class PeriodRecord:
    """Figures of one wiping period."""

    index: int
    amplitude: float
    force_mean_n: float
    force_in_band: float
    dirt_truth: float
    readings: dict[str, float | None] = field(default_factory=dict)


class TrialObserver(Protocol):
    """Something that watches a trial: an effect sensor, a recorder.

    `start` is called once the arm is at its start pose, `step` after every control
    step, `end_period` when a period of the periodic part ends; the readings it returns
    (e.g. ``{"dirt_camera": 0.31}``) are kept in that period's `PeriodRecord`.
    """

    def start(self, world: World) -> None: ...

    def step(self, world: World, t_s: float, period: int) -> None: ...

    def end_period(self, world: World, period: int) -> dict[str, float | None]: ...


@dataclass
class WipeTrial:
    """One wiping trial: its periods, amplitudes and telemetry."""

    object_id: str
    amplitude_start: float
    amplitude: float
    adapt: bool
    dirt_truth_start: float
    periods: list[PeriodRecord]
    telemetry: Telemetry
    sim_s: float
    physics_steps: int
    dirt_fields: dict[str, np.ndarray] = field(default_factory=dict)
    """Ground-truth dirt mass grids ``before`` and ``after`` the trial, (ny, nx) float32, for plots."""

    @property
    def dirt_truth(self) -> float:
        """Ground-truth dirt level after the last period."""
        return self.periods[-1].dirt_truth if self.periods else self.dirt_truth_start


def _move_to_start(world: World, position: np.ndarray, tool_height_m: float) -> None:
    """Set up the arm at the movement's start pose in free air and tare the wrist sensor."""
    world.place_tcp(position, tool_height_m)
    world.settle(0.3)
    world.tare_force_sensor()


def _period_of(t: float, transient_s: float, period_s: float) -> int:
    """Index of the periodic-part period containing time t (-1 during the transient)."""
    return -1 if t < transient_s else int((t - transient_s) // period_s)


def ground_action(world: World, params: WipeParameters = WipeParameters()) -> tuple[GroundedAction, Telemetry]:
    """Learn the wiping DMP and adapt it to the surface with the held (reference) object.

    Returns the grounded action and the telemetry of the last reproduction (the paper's
    "learning phase" of Fig. 5).  Raises ControlError if the force never meets its band
    within `WipeParameters.adaptation_max_reproductions` reproductions.
    """
    config = world.config
    planar = learn_from_demonstration(load_demonstration()).translated(np.asarray(config.wipe_centre_xy_m))
    height = world.object_height_m
    # The TCP is the object's bottom face: the approach starts `clearance_m` above the table.
    approach_z = config.table_top_z_m + params.clearance_m
    dt = config.control_dt_s
    transient_s = float(planar.parameters.transient_s)
    period_s = float(planar.parameters.period_s)
    n_steps = int(math.ceil((transient_s + params.adaptation_periods * period_s) / dt))
    learned: LearnedDMP | None = None
    telemetry = Telemetry()
    for reproduction in range(1, params.adaptation_max_reproductions + 1):
        dmp = planar if learned is None else learned
        integrator = DMPIntegrator(dmp)
        start = np.append(dmp.start_position_m[:2], approach_z)
        _move_to_start(world, start, height)
        correction = 0.0
        times, z_trace = np.empty(n_steps), np.empty(n_steps)
        telemetry = Telemetry()
        for k in range(n_steps):
            position, _ = integrator.step(dt, 1.0)
            feedforward = approach_z if learned is None else position[2]
            command = np.array([position[0], position[1], min(feedforward + correction, approach_z)])
            world.set_tcp_target(command, height)
            world.step()
            force = world.wrist_force()
            t = (k + 1) * dt
            # Eqs. (2)-(3): integrate the force error into the height correction.
            correction += surface_velocity(float(np.linalg.norm(force)), params.force_target_n, params.surface_gain_m_s_n) * dt
            times[k], z_trace[k] = t, command[2]
            telemetry.append(world, t, command, force, 1.0, _period_of(t, transient_s, period_s))
        arrays = telemetry.arrays()
        last = arrays["period"] == params.adaptation_periods - 1
        norm = np.linalg.norm(arrays["force_n"], axis=1)
        in_band = fraction_in_band(norm[last], norm[last] > params.contact_threshold_n, params.force_target_n, params.force_band_n)
        settled = learned is not None and abs(correction) <= params.adaptation_correction_m
        learned = fit_dimension(planar if learned is None else learned, times, z_trace, anchor_m=approach_z, name="z")
        if settled and in_band >= params.adaptation_band_fraction:
            action = GroundedAction(learned, world.spec.id, height, approach_z, reproduction)
            return action, telemetry
    raise ControlError(
        f"surface adaptation with {world.spec.id} did not keep the force within "
        f"{params.force_target_n} +- {params.force_band_n} N after {params.adaptation_max_reproductions} reproductions"
    )


def wipe_trial(
    world: World,
    action: GroundedAction,
    amplitude_start: float,
    adapt: bool,
    periods: int,
    params: WipeParameters = WipeParameters(),
    stop: Callable[[list[PeriodRecord]], bool] | None = None,
    observers: Sequence[TrialObserver] = (),
) -> WipeTrial:
    """Wipe for up to ``periods`` periods from ``amplitude_start``, adapting it by eq. (5) if ``adapt``.

    ``observers`` watch every control step and report per period (see `TrialObserver`).
    ``stop`` is called after each period with the records so far; returning True ends
    the trial early (the dirt-level convergence rule, eq. (1), plugs in here).
    """
    config = world.config
    dt = config.control_dt_s
    transient_s, period_s = action.transient_s, action.period_s
    anchor_z = float(action.dmp.anchors_m[2])
    integrator = DMPIntegrator(action.dmp)
    _move_to_start(world, action.dmp.start_position_m.copy(), action.reference_height_m)
    steps_before = world.physics_steps
    dirt_start = world.dirt.dirt_level()
    field_before = world.dirt.mass.astype(np.float32)
    telemetry = Telemetry()
    records: list[PeriodRecord] = []
    amplitude = float(amplitude_start)
    n_steps = int(math.ceil((transient_s + periods * period_s) / dt))
    current_period = -1
    period_start = 0
    for observer in observers:
        observer.start(world)

    def close_period() -> None:
        readings: dict[str, float | None] = {}
        for observer in observers:
            readings.update(observer.end_period(world, current_period))
        records.append(_period_record(telemetry, period_start, current_period, world, params, readings))

    for k in range(n_steps):
        position, _ = integrator.step(dt, amplitude)
        world.set_tcp_target(position, action.reference_height_m)
        world.step()
        force = world.wrist_force()
        t = (k + 1) * dt
        # The last step may round past the end of the last period: it still belongs to it.
        index = min(_period_of(t, transient_s, period_s), periods - 1)
        if adapt and index >= 0:
            direction = math.copysign(1.0, position[2] - anchor_z)
            amplitude = amplitude_update(
                amplitude, float(np.linalg.norm(force)), params.force_target_n, params.force_band_n, direction, params.b_minus
            )
        if index != current_period:
            if current_period >= 0:
                close_period()
                if stop is not None and stop(records):
                    break
            current_period, period_start = index, len(telemetry.t_s)
        telemetry.append(world, t, position, force, amplitude, index)
        for observer in observers:
            observer.step(world, t, index)
    else:
        close_period()
    arrays = telemetry.arrays()
    periodic = arrays["period"] >= 0
    mean_amplitude = float(arrays["amplitude"][periodic].mean()) if periodic.any() else amplitude
    return WipeTrial(
        object_id=world.spec.id,
        amplitude_start=float(amplitude_start),
        amplitude=mean_amplitude,
        adapt=adapt,
        dirt_truth_start=dirt_start,
        periods=records,
        telemetry=telemetry,
        sim_s=(world.physics_steps - steps_before) / config.physics_hz,
        physics_steps=world.physics_steps - steps_before,
        dirt_fields={"before": field_before, "after": world.dirt.mass.astype(np.float32)},
    )


def _period_record(
    telemetry: Telemetry, start: int, index: int, world: World, params: WipeParameters, readings: dict[str, float | None]
) -> PeriodRecord:
    force = np.linalg.norm(np.asarray(telemetry.force_n[start:]), axis=1)
    amplitude = np.asarray(telemetry.amplitude[start:])
    contact = force > params.contact_threshold_n
    return PeriodRecord(
        index=index,
        amplitude=float(amplitude.mean()),
        force_mean_n=float(force[contact].mean()) if contact.any() else 0.0,
        force_in_band=fraction_in_band(force, contact, params.force_target_n, params.force_band_n),
        dirt_truth=world.dirt.dirt_level(),
        readings=readings,
    )
