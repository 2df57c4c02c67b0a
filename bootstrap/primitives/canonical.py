"""Two-dimensional canonical system (phi, r) of the periodic DMP, eq. (17) of learn-to-wipe.

The state s = (phi, r) is read as polar coordinates on a phase plane:

* ``phi' = Omega`` (17a): the phase of the periodic pattern grows linearly, in rad.
* ``r' = eta (mu^alpha - r^alpha) r^beta`` (17b): the radius converges monotonically
  to the limit-cycle radius ``mu`` from either side; its distance from ``mu`` says how
  far the movement still is from the periodic pattern (the transient part).

``r = 0`` is a fixed point of (17b) for ``beta > 0``, so the radius must start > 0.
Everything here is a pure function of plain floats / numpy arrays; the phase is never
wrapped (the stateful integrator in `bootstrap.primitives.integrator` wraps it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


# Largest |dr'/dr| * dt an RK4 substep of (17b) may take: keeps it accurate and monotone.
_MAX_STIFF_STEP = 0.25
# Relative distance from mu below which the radius is set to mu exactly.
_SNAP = 1e-12


@dataclass(frozen=True)
class CanonicalSystem:
    """Constants of the canonical system, eq. (17).

    Attributes
    ----------
    omega : float
        Angular velocity of the phase, Omega = 2 pi / period (rad/s), eq. (17a).
    mu : float
        Limit-cycle radius (dimensionless), > 0.
    eta : float
        Convergence gain of the radius (1/s), > 0.
    alpha, beta : float
        Exponents of eq. (17b), > 0.
    """

    omega: float
    mu: float
    eta: float
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        for name in ("omega", "mu", "eta", "alpha", "beta"):
            check_positive(f"CanonicalSystem.{name}", getattr(self, name))


def check_positive(label: str, value: object) -> None:
    """TypeError unless ``value`` is a real number, ValueError unless it is finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{label} = {value!r}: must be a number, not {type(value).__name__}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{label} = {value!r}: must be a finite number > 0")


def _rate(r: float, s: CanonicalSystem) -> float:
    """Right-hand side of eq. (17b), ``eta (mu^alpha - r^alpha) r^beta`` (1/s)."""
    return s.eta * (s.mu**s.alpha - r**s.alpha) * r**s.beta


def _stiffness(r: float, s: CanonicalSystem) -> float:
    """|d/dr| of eq. (17b) at r (1/s): the local rate of the radius dynamics."""
    return abs(
        s.eta
        * (-s.alpha * r ** (s.alpha + s.beta - 1.0) + s.beta * (s.mu**s.alpha - r**s.alpha) * r ** (s.beta - 1.0))
    )


def canonical_step(phase: float, radius: float, dt: float, system: CanonicalSystem) -> tuple[float, float]:
    """Advance the canonical system, eq. (17), by ``dt`` seconds.

    The phase is integrated exactly (17a).  The radius (17b) uses classical RK4 with as
    many equal substeps as keep ``|dr'/dr| * h <= 0.25``, so the radius approaches
    ``mu`` monotonically and never overshoots it; within 1e-12 mu it is set to mu.

    Parameters
    ----------
    phase : float
        phi (rad), not wrapped.
    radius : float
        r > 0.
    dt : float
        Time step (s), >= 0.
    system : CanonicalSystem

    Returns
    -------
    (phase, radius) : tuple of float
        State after ``dt``.
    """
    phase = phase + system.omega * dt
    mu = system.mu
    if radius == mu or dt == 0.0:
        return phase, radius
    stiffness = max(_stiffness(radius, system), _stiffness(mu, system))
    n_sub = max(1, math.ceil(stiffness * dt / _MAX_STIFF_STEP))
    h = dt / n_sub
    r = radius
    below = radius < mu
    for _ in range(n_sub):
        k1 = _rate(r, system)
        k2 = _rate(r + 0.5 * h * k1, system)
        k3 = _rate(r + 0.5 * h * k2, system)
        k4 = _rate(r + h * k3, system)
        r = r + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
    # Guard against round-off crossing the limit cycle (the exact flow never does), and
    # land on it once within 1e-12: callers can then skip the radius entirely.
    if below:
        r = min(r, mu)
    else:
        r = max(r, mu)
    if abs(r - mu) <= _SNAP * mu:
        r = mu
    return phase, r


def canonical_trajectory(
    t_s: ArrayLike,
    system: CanonicalSystem,
    radius0: float,
    phase0: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Solution of eq. (17) sampled at the times ``t_s``, starting at t = 0 from (phase0, radius0).

    Parameters
    ----------
    t_s : array, shape (T,)
        Non-decreasing sample times (s) on the canonical clock, t >= 0.
    system : CanonicalSystem
    radius0 : float
        r(0) > 0.
    phase0 : float
        phi(0) (rad).

    Returns
    -------
    phase : ndarray, shape (T,)
        phi(t) = phase0 + Omega t (rad), unwrapped.
    radius : ndarray, shape (T,)
        r(t), by successive `canonical_step` calls between the sample times.
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"canonical_trajectory: t_s has shape {t.shape}: must be 1-D")
    if t.size and (t[0] < 0 or np.any(np.diff(t) < 0)):
        raise ValueError("canonical_trajectory: t_s must be >= 0 and non-decreasing")
    if not radius0 > 0:
        raise ValueError(f"canonical_trajectory: radius0 = {radius0!r}: must be > 0")
    radius = np.empty_like(t)
    r, now = float(radius0), 0.0
    for i, ti in enumerate(t.tolist()):
        _, r = canonical_step(0.0, r, ti - now, system)
        now = ti
        radius[i] = r
    return phase0 + system.omega * t, radius


def radius_travel_time(radius_from: float, radius_to: float, system: CanonicalSystem) -> float:
    """Time (s) eq. (17b) takes to move the radius from ``radius_from`` to ``radius_to``.

    ``T = integral dr / (eta (mu^alpha - r^alpha) r^beta)``; both radii must lie on the
    same side of ``mu`` (strictly, for ``radius_to``), with ``radius_to`` between
    ``radius_from`` and ``mu``.
    """
    mu = system.mu
    lo, hi = sorted((radius_from, radius_to))
    if not (lo > 0 and (hi < mu or lo > mu) and abs(radius_to - mu) <= abs(radius_from - mu)):
        raise ValueError(
            f"radius_travel_time: radii {radius_from!r} -> {radius_to!r} must be > 0, on one side of mu = {mu!r}, "
            "and move towards it"
        )
    from scipy.integrate import quad  # imported here: scipy's import costs more than most commands

    value, _ = quad(lambda r: 1.0 / _rate(r, system), radius_from, radius_to, limit=200)
    return float(value)
