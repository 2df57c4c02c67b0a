"""Transformation system of the periodic DMP, eq. (18) of learn-to-wipe: its exact discretisation and inverse.

Per dimension the transformation system, eq. (18), is a critically damped spring in the
paper's naming (``v`` the position, ``x`` the velocity scaled by 1/Omega)::

    x' = Omega (alpha_z (beta_z (g - v) - x) + a f(phi, r)),     v' = Omega x,

driven by the canonical system (phi, r) of eq. (17) (`bootstrap.primitives.canonical`).
At equilibrium ``v = g + a f / (alpha_z beta_z)``; the system is linear in ``(v - g, x)``
with input ``a f``, so once the start-up has decayed the offsets from the anchor ``g``
scale exactly with the amplitude ``a``.

The linear part is discretised exactly (matrix exponential) with the input ``a f`` held
first-order (linearly interpolated over each step), so a step is stable for any dt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.parameters import DMPParameters


def target_forcing(
    position: ArrayLike,
    velocity: ArrayLike,
    acceleration: ArrayLike,
    anchor: ArrayLike,
    params: DMPParameters,
) -> NDArray[np.float64]:
    """Forcing term that makes eq. (18) follow a trajectory with a = 1.

    ``f = v'' / Omega^2 - alpha_z (beta_z (g - v) - v' / Omega)``.

    Parameters
    ----------
    position, velocity, acceleration : array, shape (T, D)
        v (m), v' (m/s), v'' (m/s^2).
    anchor : array, shape (D,)
        g (m).
    params : DMPParameters

    Returns
    -------
    ndarray, shape (T, D)
    """
    v = np.asarray(position, dtype=float)
    scaled_velocity = np.asarray(velocity, dtype=float) / params.omega  # x of eq. (18)
    scaled_acceleration = np.asarray(acceleration, dtype=float) / params.omega**2  # x' / Omega
    g = np.asarray(anchor, dtype=float)
    return scaled_acceleration - params.alpha_z * (params.beta_z * (g - v) - scaled_velocity)


@dataclass(frozen=True, eq=False)
class Discretization:
    """Exact first-order-hold discretisation of eq. (18) over a step h.

    For the state s = (v - g, x) and the input u = a f, linear over the step:
    ``s(t + h) = phi @ s(t) + gamma0 * u(t) + gamma1 * u(t + h)``.

    Attributes
    ----------
    step_s : float
        h (s).
    phi : ndarray, shape (2, 2)
        State transition exp(A h).
    gamma0, gamma1 : ndarray, shape (2,)
        Input gains of u at the start and at the end of the step.
    """

    step_s: float
    phi: NDArray[np.float64]
    gamma0: NDArray[np.float64]
    gamma1: NDArray[np.float64]


def discretize_transformation(params: DMPParameters, step_s: float) -> Discretization:
    """First-order-hold discretisation of eq. (18) over ``step_s`` (s), by one 4x4 matrix exponential.

    ``A = Omega [[0, 1], [-alpha_z beta_z, -alpha_z]]`` and ``B = (0, Omega)`` for s = (v - g, x).
    """
    omega = params.omega
    a = omega * np.array([[0.0, 1.0], [-params.alpha_z * params.beta_z, -params.alpha_z]])
    b = np.array([0.0, omega])
    augmented = np.zeros((4, 4))
    augmented[:2, :2] = a * step_s
    augmented[:2, 2] = b * step_s
    augmented[2, 3] = 1.0
    import scipy.linalg  # here, not at the top: its import costs more than many commands

    e = scipy.linalg.expm(augmented)
    gamma_hold, gamma_ramp = e[:2, 2], e[:2, 3]
    return Discretization(step_s=step_s, phi=e[:2, :2].copy(), gamma0=gamma_hold - gamma_ramp, gamma1=gamma_ramp.copy())
