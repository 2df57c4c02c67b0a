"""Online integration of a learned periodic DMP, eqs. (17)-(19) of learn-to-wipe: what the controller runs.

One `DMPIntegrator.step` per control step advances the canonical system (17) by RK4
(`bootstrap.primitives.canonical`) and the transformation systems (18) by their exact
first-order-hold discretisation (`bootstrap.primitives.transformation`), in internal
substeps that sample the forcing term (19) at least four times per periodic basis
spacing.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.basis import basis_layout
from bootstrap.primitives.canonical import canonical_step
from bootstrap.primitives.forcing import forcing_term
from bootstrap.primitives.learned import LearnedDMP
from bootstrap.primitives.parameters import DMPParameters
from bootstrap.primitives.transformation import discretize_transformation

# A forcing term sample per at most this fraction of a basis-function spacing per step.
_SUBSTEPS_PER_SPACING = 4
# Substeps whose canonical state and forcing term are evaluated ahead in one call.
_AHEAD_SUBSTEPS = 32


def _substeps(params: DMPParameters, dt: float) -> int:
    """Substeps per ``dt`` so the forcing term is sampled at least 4x per periodic basis spacing."""
    max_step = params.period_s / (params.n_periodic * _SUBSTEPS_PER_SPACING)
    return max(1, math.ceil(dt / max_step - 1e-9))


def _start_state(
    learned: LearnedDMP, position_m: ArrayLike | None, velocity_m_s: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    d = learned.n_dims
    position = learned.start_position_m.copy() if position_m is None else np.array(position_m, dtype=float)
    velocity = np.zeros(d) if velocity_m_s is None else np.array(velocity_m_s, dtype=float)
    if position.shape != (d,) or velocity.shape != (d,):
        raise ValueError(
            f"start state has shapes {position.shape} and {velocity.shape}: need ({d},) for {learned.dimension_names}"
        )
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
        raise ValueError("start state contains non-finite values")
    return position, velocity


class DMPIntegrator:
    """Online integration of a `LearnedDMP` for a control loop (thin holder of state).

    ``step(dt, amplitude)`` advances the canonical system (17) and the transformation
    systems (18) by dt and returns position and velocity.  The canonical system does not
    depend on the transformation state or the amplitude, so its states and the forcing
    term (19, `forcing_term`) are evaluated ahead for 32 substeps at a time; the
    amplitude multiplies f at each step.

    Parameters
    ----------
    learned : LearnedDMP
    position_m, velocity_m_s : array, shape (D,), optional
        Start state, see `reset`.
    """

    def __init__(self, learned: LearnedDMP, position_m: ArrayLike | None = None,
                 velocity_m_s: ArrayLike | None = None) -> None:
        self.learned = learned
        p = learned.parameters
        self._params = p
        self._system = p.canonical
        self._layout = basis_layout(p)
        d = learned.n_dims
        self._omega = p.omega
        self._anchors = learned.anchors_m
        # Canonical states and forcing term at the substeps ahead; row `_now` is the current
        # substep, rows up to `_ready` (exclusive) are evaluated.
        self._phase_ahead = np.zeros(_AHEAD_SUBSTEPS + 1)
        self._radius_ahead = np.zeros(_AHEAD_SUBSTEPS + 1)
        self._f_ahead = np.zeros((_AHEAD_SUBSTEPS + 1, d))
        self._now = 0
        self._ready = 1
        # Z = [v - g; x; a f(t); a f(t + h)], shape (4, D); a substep is one (2, 4) . (4, D)
        # product.  Two buffers, swapped each substep.
        self._z = np.zeros((4, d))
        self._z_next = np.zeros((4, d))
        self._dt = -1.0
        self._h = 0.0
        self._n_sub = 1
        self._step_matrix = np.zeros((2, 4))
        self.reset(position_m, velocity_m_s)

    # -- state
    @property
    def time_s(self) -> float:
        """Time since the last `reset` (s)."""
        return self._time

    @property
    def phase(self) -> float:
        """Canonical phase phi in [0, 2 pi) (rad)."""
        return float(self._phase_ahead[self._now])

    @property
    def radius(self) -> float:
        """Canonical radius r."""
        return float(self._radius_ahead[self._now])

    @property
    def position_m(self) -> NDArray[np.float64]:
        """Current position v, shape (D,) (m), a copy."""
        return self._z[0] + self._anchors

    @property
    def velocity_m_s(self) -> NDArray[np.float64]:
        """Current velocity dv/dt = Omega x, shape (D,) (m/s), a copy."""
        return self._z[1] * self._omega

    def reset(
        self,
        position_m: ArrayLike | None = None,
        velocity_m_s: ArrayLike | None = None,
        phase: float = 0.0,
        radius: float | None = None,
    ) -> None:
        """Restart from a given state at time 0.

        Parameters
        ----------
        position_m : array, shape (D,), optional
            Position (m); default the start of the learned trajectory.
        velocity_m_s : array, shape (D,), optional
            Velocity (m/s); default 0.
        phase : float
            Canonical phase (rad); 0 replays the demonstration's timing.
        radius : float, optional
            Canonical radius; default r0 (the transient replays).  ``radius = mu``
            skips the transient part: the periodic family alone drives the system.
        """
        position, velocity = _start_state(self.learned, position_m, velocity_m_s)
        r = self._params.initial_radius if radius is None else float(radius)
        if not r > 0:
            raise ValueError(f"DMPIntegrator.reset: radius = {r!r}: must be > 0")
        self._time = 0.0
        self._phase_ahead[0] = float(phase) % (2.0 * math.pi)
        self._radius_ahead[0] = r
        self._f_ahead[:1] = self._forcing(self._phase_ahead[:1], self._radius_ahead[:1])
        self._now, self._ready = 0, 1
        self._z[0] = position - self._anchors
        self._z[1] = velocity / self._omega

    # -- stepping
    def _forcing(self, phase: NDArray[np.float64], radius: NDArray[np.float64]) -> NDArray[np.float64]:
        learned = self.learned
        return forcing_term(phase, radius, self._layout, learned.transient_weights, learned.periodic_weights)

    def _evaluate_ahead(self) -> None:
        """Move the current substep to row 0 and evaluate the canonical state and f for the rows after it."""
        now = self._now
        for ahead in (self._phase_ahead, self._radius_ahead, self._f_ahead):
            ahead[0] = ahead[now]
        phase, radius = float(self._phase_ahead[0]), float(self._radius_ahead[0])
        two_pi = 2.0 * math.pi
        for i in range(1, _AHEAD_SUBSTEPS + 1):
            phase, radius = canonical_step(phase, radius, self._h, self._system)
            if phase >= two_pi:
                phase -= two_pi
            self._phase_ahead[i] = phase
            self._radius_ahead[i] = radius
        self._f_ahead[1:] = self._forcing(self._phase_ahead[1:], self._radius_ahead[1:])
        self._now, self._ready = 0, _AHEAD_SUBSTEPS + 1

    def _set_dt(self, dt: float) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"DMPIntegrator.step: dt = {dt!r}: must be > 0")
        self._n_sub = _substeps(self._params, dt)
        self._h = dt / self._n_sub
        disc = discretize_transformation(self._params, self._h)
        self._step_matrix = np.column_stack([disc.phi, disc.gamma0, disc.gamma1])
        self._dt = dt
        self._ready = self._now + 1  # rows ahead were spaced by the old substep

    def step(self, dt: float, amplitude: float | NDArray[np.float64] = 1.0) -> tuple[
            NDArray[np.float64], NDArray[np.float64]]:
        """Advance eqs. (17)-(18) by ``dt`` seconds with amplitude ``a``.

        Parameters
        ----------
        dt : float
            Step (s); a change of dt costs one 4x4 matrix exponential.
        amplitude : float or ndarray, shape (D,)
            a of eq. (18), held over this step (may change every call).

        Returns
        -------
        position_m : ndarray, shape (D,)
            v after the step (m).
        velocity_m_s : ndarray, shape (D,)
            dv/dt after the step (m/s).
        """
        if dt != self._dt:
            self._set_dt(dt)
        for _ in range(self._n_sub):
            if self._now + 1 >= self._ready:
                self._evaluate_ahead()
            now = self._now
            z = self._z
            np.multiply(self._f_ahead[now : now + 2], amplitude, out=z[2:])
            np.dot(self._step_matrix, z, out=self._z_next[:2])
            self._z, self._z_next = self._z_next, z
            self._now = now + 1
        self._time += dt
        z = self._z
        return z[0] + self._anchors, z[1] * self._omega
