"""The press probe's settings and result, and its force-depth line fit: pure data and numpy, no simulator.

The probe itself (`bootstrap.skills.press`) drives the simulated arm; these are kept apart
so that reading a run's log needs no simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bootstrap.records import Record, check_range

NOMINAL_FORCE_N = 25.0
"""The force the depth is reported at: the wiping force f0 (N)."""


@dataclass(frozen=True)
class PressSettings(Record):
    """How the press probe is executed (SI units).

    Attributes
    ----------
    spot_offset_xy_m : where the object is pressed, from the centre of the area to wipe
        (world x, y): right of and in front of the dirt patch, on bare table.
    clearance_m : height of the object's bottom above the table where the descent starts.
    approach_speed_m_s : speed of the descent to the touch.
    contact_force_n : the normal force that ends the descent (touch).
    ramp_speed_m_s : speed of the force ramp after the touch.
    stop_force_n : the normal force that ends the ramp.
    fit_band_n : (low, high) normal forces of the samples the line is fitted to.
    max_descent_m : the probe gives up (`ControlError`) this far below its start.
    """

    spot_offset_xy_m: tuple[float, float] = (0.22, -0.12)
    clearance_m: float = 0.01
    approach_speed_m_s: float = 0.03
    contact_force_n: float = 2.0
    ramp_speed_m_s: float = 0.005
    stop_force_n: float = 28.0
    fit_band_n: tuple[float, float] = (8.0, 26.0)
    max_descent_m: float = 0.08

    def __post_init__(self) -> None:
        for name in ("approach_speed_m_s", "contact_force_n", "ramp_speed_m_s", "stop_force_n", "max_descent_m"):
            check_range(name, getattr(self, name), 0.0, low_open=True)
        check_range("clearance_m", self.clearance_m, 0.0)
        low, high = self.fit_band_n
        if not 0.0 <= low < high <= self.stop_force_n:
            raise ValueError(f"fit_band_n = {self.fit_band_n!r}: must be (low, high) with 0 <= low < high <= stop_force_n")


@dataclass(frozen=True)
class PressResult(Record):
    """One press probe: the press stiffness and depth.

    Attributes
    ----------
    stiffness_n_per_m : k = -dF/dz of the force-depth line (N/m).
    depth_at_25n_mm : how far the tool went down from the line's zero crossing until the
        force reached 25 N (mm).
    samples : control steps the line was fitted to.
    sim_s : simulated time of the probe (s).
    """

    stiffness_n_per_m: float
    depth_at_25n_mm: float
    samples: int
    sim_s: float


def fit_press(tcp_z_m: np.ndarray, forces_n: np.ndarray) -> tuple[float, float]:
    """The force-depth line F = k (z0 - z) through samples (least squares): k (N/m) and z0 (m).

    ``tcp_z_m`` and ``forces_n`` are (T,) arrays, T >= 2, of tool heights (m) and normal forces (N).

    Raises
    ------
    ValueError
        Fewer than two samples, or a force that does not grow as the tool goes down.
    """
    z = np.asarray(tcp_z_m, dtype=float)
    force = np.asarray(forces_n, dtype=float)
    if z.shape != force.shape or z.ndim != 1 or z.size < 2:
        raise ValueError(f"fit_press needs two or more samples of equal length, got {z.shape} and {force.shape}")
    slope, intercept = np.polyfit(z, force, 1)
    if not slope < 0.0:
        raise ValueError(f"fit_press: the force does not grow with depth (slope {slope:.4g} N/m)")
    return -float(slope), -float(intercept) / float(slope)
