"""The press probe: the held object pressed onto the table, its compliance along the pressing axis.

An exploration action beyond learn-to-wipe (whose object percept is the side-squeeze
softness s and the height h, Sec. IV-B).  The side squeeze does not see how the object
yields along its height, which is the axis the wiping force acts on and so what sets
the amplitude: the towel and the cardboard box have similar s and h but different
amplitudes.  The robot therefore presses the held object, level, onto a free part of
the table and reads its wrist force/torque sensor against its own tool position:

1. from `PressSettings.clearance_m` above the table it descends until the normal force
   (``-f_z`` of the wrist sensor, averaged over each control period) reaches
   ``contact_force_n`` (touch);
2. it goes on down at the slow ``ramp_speed_m_s`` until the force reaches
   ``stop_force_n``, recording the tool height z and the force at every control step:
   a slow force ramp, quasi-static (the contact's damping adds a constant force at a
   constant speed, which moves the line but not its slope);
3. `bootstrap.skills.press_record.fit_press` fits the force-depth line F = k (z0 - z) through the samples whose force
   lies in ``fit_band_n`` (least squares): k (N/m) is the press stiffness of object,
   grasp and contact in series as the wrist feels them, and the depth at the nominal
   25 N is read off the record, from the line's zero crossing z0 to where the force
   first reached 25 N.

Both figures are measured from the simulation (wrist forces with their noise, the
tool position from the arm's kinematics), never derived from the catalog.
"""

from __future__ import annotations

import numpy as np

from bootstrap.errors import ControlError
from bootstrap.sim.world import World
from bootstrap.skills.press_record import NOMINAL_FORCE_N, PressResult, PressSettings, fit_press


def press_probe(world: World, surface_z_m: float, settings: PressSettings = PressSettings()) -> tuple[PressResult, dict[str, np.ndarray]]:
    """Press the held object onto the table and measure its compliance (module docstring).

    Parameters
    ----------
    world : the world holding the object; the arm is moved (the dirt is not touched).
    surface_z_m : the table top's height (m) as the robot knows it (where the
        descent starts from; the contact itself is found by the force).
    settings : how the probe runs.

    Returns
    -------
    PressResult
    telemetry : ``tcp_z_m`` and ``force_n``, (T,) arrays of the ramp (m, N).

    Raises
    ------
    ControlError
        The force does not reach ``stop_force_n`` within ``max_descent_m``, or too few
        samples fall in the fit band.
    """
    dt = world.config.control_dt_s
    centre = np.asarray(world.config.wipe_centre_xy_m, dtype=float)
    command = np.array([*(centre + np.asarray(settings.spot_offset_xy_m)), surface_z_m + settings.clearance_m])
    lowest = command[2] - settings.max_descent_m
    start_steps = world.physics_steps
    world.place_tcp(command)
    world.settle(0.3)
    world.tare_force_sensor()
    world.enable_wrist_filter()

    def step(speed_m_s: float) -> float:
        if command[2] - speed_m_s * dt < lowest:
            raise ControlError(
                f"press probe of {world.spec.id}: the force did not reach {settings.stop_force_n:g} N within "
                f"{settings.max_descent_m * 100:.0f} cm below the start height"
            )
        command[2] -= speed_m_s * dt
        world.set_tcp_target(command)
        world.step(wipe=False)
        return -float(world.filtered_wrist_force()[2])

    while step(settings.approach_speed_m_s) < settings.contact_force_n:
        pass
    heights, forces = [], []
    while not forces or forces[-1] < settings.stop_force_n:
        forces.append(step(settings.ramp_speed_m_s))
        heights.append(float(world.tcp_position()[2]))
    z, force = np.asarray(heights), np.asarray(forces)
    low, high = settings.fit_band_n
    band = (force >= low) & (force <= high)
    if np.count_nonzero(band) < 2:
        raise ControlError(f"press probe of {world.spec.id}: fewer than two samples between {low:g} and {high:g} N")
    stiffness, zero_z = fit_press(z[band], force[band])
    reached = int(np.argmax(force >= NOMINAL_FORCE_N)) if (force >= NOMINAL_FORCE_N).any() else len(force) - 1
    result = PressResult(
        stiffness_n_per_m=stiffness,
        depth_at_25n_mm=(zero_z - z[reached]) * 1000.0,
        samples=int(np.count_nonzero(band)),
        sim_s=(world.physics_steps - start_steps) / world.config.physics_hz,
    )
    return result, {"tcp_z_m": z, "force_n": force}
