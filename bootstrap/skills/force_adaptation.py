"""Force-driven adaptation of the wiping movement: pure functions, no simulator.

Implements learn-to-wipe Sec. III-B (surface adaptation, eqs. 2-3) and Sec. III-C
(online amplitude exploration, eq. 5), and the trial statistics built on them.
The measured force is the norm of the wrist force, as the paper does "since it forces
the robot to move upwards when the robot collides with anything from any direction".
"""

from __future__ import annotations

import numpy as np


def surface_velocity(force_norm_n: float, f0_n: float, gain_m_s_n: float) -> float:
    """Vertical velocity (m/s) of the surface adaptation, eq. (2): z' = k_f (|f| - f0).

    Positive (up) when pressing harder than f0, negative (down, toward the surface)
    when pressing less, so the tool descends in free air at k_f * f0.
    """
    return gain_m_s_n * (force_norm_n - f0_n)


def amplitude_update(
    amplitude: float, force_norm_n: float, f0_n: float, rho_n: float, z_dot: float, b_minus: float
) -> float:
    """Amplitude update rule, eq. (5) of learn-to-wipe.

    Outside the band [f0 - rho, f0 + rho] the amplitude is multiplied by b- (< 1) or by
    b+ = 2 - b- according to the sign of the force error and of ``z_dot``::

        f - f0 >  rho, z' < 0 : b- a        f - f0 < -rho, z' < 0 : b+ a
        f - f0 >  rho, z' > 0 : b+ a        f - f0 < -rho, z' > 0 : b- a

    ``z_dot`` is the vertical direction in which the amplitude moves the tool.  In the
    paper's z system (an excursion about its mean) a larger amplitude carries the tool
    further along its current motion, so that is the sign of z'.  Our z system is
    anchored at the approach height and the amplitude scales the press depth below it,
    so a larger amplitude always moves the tool down: the wiping skill passes the sign
    of (z_command - anchor), which is negative while pressing.
    """
    if not 0.0 < b_minus <= 1.0:
        raise ValueError(f"b_minus = {b_minus}: must be in (0, 1]")
    b_plus = 2.0 - b_minus
    error = force_norm_n - f0_n
    if error > rho_n:
        return amplitude * (b_minus if z_dot < 0 else b_plus)
    if error < -rho_n:
        return amplitude * (b_plus if z_dot < 0 else b_minus)
    return amplitude


def fraction_in_band(force_norm_n: np.ndarray, in_contact: np.ndarray, f0_n: float, rho_n: float) -> float:
    """Share of in-contact samples with |f - f0| <= rho; 0.0 when no sample is in contact.

    ``force_norm_n`` and ``in_contact`` are (T,) arrays over one period.
    """
    contact = np.asarray(in_contact, dtype=bool)
    if not contact.any():
        return 0.0
    error = np.abs(np.asarray(force_norm_n)[contact] - f0_n)
    return float(np.mean(error <= rho_n))



def steps_to_band(
    force_norm_n: np.ndarray, in_contact: np.ndarray, f0_n: float, rho_n: float, hold_steps: int
) -> int | None:
    """Control steps from the first contact until the force enters the band and stays ``hold_steps``.

    The learning-curve measure of the paper's Fig. 5: a better initial amplitude reaches
    the band sooner.  ``force_norm_n`` and ``in_contact`` are (T,) arrays; None when
    there is no contact or the force never settles.
    """
    contact = np.asarray(in_contact, dtype=bool)
    first = np.flatnonzero(contact)
    if first.size == 0:
        return None
    ok = contact & (np.abs(np.asarray(force_norm_n) - f0_n) <= rho_n)
    run = 0
    for i in range(int(first[0]), ok.size):
        run = run + 1 if ok[i] else 0
        if run >= hold_steps:
            return i - hold_steps + 1 - int(first[0])
    return None
