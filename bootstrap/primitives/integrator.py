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
from bootstrap.primitives.learned import LearnedDMP
from bootstrap.primitives.parameters import DMPParameters
from bootstrap.primitives.transformation import discretize_transformation

# A forcing term sample per at most this fraction of a basis-function spacing per step.
_SUBSTEPS_PER_SPACING = 4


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
    systems (18) by dt and returns position and velocity; buffers are preallocated.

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
        self._d = d
        self._omega = p.omega
        self._mu = p.mu
        self._rho_scale = 1.0 / abs(p.initial_radius - p.mu)
        self._inv_log_residual = 1.0 / self._layout.log_residual
        self._onset = p.handover_onset
        self._anchors = learned.anchors_m
        # Weights with a row of ones appended: one product gives numerator and denominator.
        self._wp = np.vstack([learned.periodic_weights, np.ones((1, p.n_periodic))])
        self._wt = np.vstack([learned.transient_weights, np.ones((1, p.n_transient))])
        # h (cos(phi - c_i) - 1) = [h cos c_i, h sin c_i, -h] . [cos phi, sin phi, 1]
        c, h = self._layout.periodic_centres, self._layout.periodic_width
        self._von_mises = np.column_stack([h * np.cos(c), h * np.sin(c), np.full(c.size, -h)])
        self._trig = np.array([1.0, 0.0, 1.0])
        self._ct = self._layout.transient_centres
        self._ht = -self._layout.transient_widths
        # Z = [v - g; x; a f(t); a f(t + h)], shape (4, D); a step is one (2, 4) . (4, D)
        # product.  Two buffers, swapped each substep; F = [f(t); f(t + h)], normalised.
        self._z = np.zeros((4, d))
        self._z_next = np.zeros((4, d))
        self._f = np.zeros((2, d))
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
        return self._phase

    @property
    def radius(self) -> float:
        """Canonical radius r."""
        return self._radius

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
        self._phase = float(phase) % (2.0 * math.pi)
        self._radius = r
        self._z[0] = position - self._anchors
        self._z[1] = velocity / self._omega
        self._normalised_forcing(self._phase, self._radius, self._f[0])

    # -- stepping
    def _gate(self, radius: float) -> float:
        rho = abs(radius - self._mu) * self._rho_scale
        if rho <= 1e-300:
            return 1.0
        u = (math.log(rho) * self._inv_log_residual - self._onset) / (1.0 - self._onset)
        if u >= 1.0:
            return 1.0
        if u <= 0.0:
            return 0.0
        return u * u * u * (u * (6.0 * u - 15.0) + 10.0)

    def _forcing(self, phase: float, radius: float) -> NDArray[np.float64]:
        """Numerator and denominator of eq. (19) at one canonical state, shape (D + 1,)."""
        gate = 1.0 if radius == self._mu else self._gate(radius)
        if gate > 0.0:
            trig = self._trig
            trig[0] = math.cos(phase)
            trig[1] = math.sin(phase)
            activation = self._von_mises.dot(trig)
            np.exp(activation, out=activation)
            periodic = self._wp.dot(activation)
            if gate >= 1.0:
                return periodic
        xi = math.log(max(abs(radius - self._mu) * self._rho_scale, 1e-300)) * self._inv_log_residual
        activation = xi - self._ct
        np.square(activation, out=activation)
        np.multiply(activation, self._ht, out=activation)
        np.exp(activation, out=activation)
        transient = self._wt.dot(activation)
        if gate <= 0.0:
            return transient
        return gate * periodic + (1.0 - gate) * transient

    def _normalised_forcing(self, phase: float, radius: float, out: NDArray[np.float64]) -> None:
        """Eq. (19) at one canonical state, written into ``out`` (D,)."""
        raw = self._forcing(phase, radius)
        np.divide(raw[: self._d], raw[self._d], out=out)

    def _set_dt(self, dt: float) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"DMPIntegrator.step: dt = {dt!r}: must be > 0")
        self._n_sub = _substeps(self._params, dt)
        self._h = dt / self._n_sub
        disc = discretize_transformation(self._params, self._h)
        self._step_matrix = np.column_stack([disc.phi, disc.gamma0, disc.gamma1])
        self._dt = dt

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
        h = self._h
        two_pi = 2.0 * math.pi
        f = self._f
        for _ in range(self._n_sub):
            if self._radius != self._mu:
                self._phase, self._radius = canonical_step(self._phase, self._radius, h, self._system)
            else:
                self._phase += self._omega * h
            if self._phase >= two_pi:
                self._phase -= two_pi
            self._normalised_forcing(self._phase, self._radius, f[1])
            z = self._z
            np.multiply(f, amplitude, out=z[2:])
            np.dot(self._step_matrix, z, out=self._z_next[:2])
            self._z, self._z_next = self._z_next, z
            f[0] = f[1]
        self._time += dt
        z = self._z
        return z[0] + self._anchors, z[1] * self._omega
