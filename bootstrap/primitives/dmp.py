"""Periodic DMP with a transient part, eqs. (15)-(19) of learn-to-wipe (after Ernesti et al.).

Per dimension the transformation system, eq. (18), is a critically damped spring in the
paper's naming (``v`` the position, ``x`` the velocity scaled by 1/Omega)::

    x' = Omega (alpha_z (beta_z (g - v) - x) + a f(phi, r)),     v' = Omega x,

driven by the canonical system (phi, r) of eq. (17) (`bootstrap.primitives.canonical`).
At equilibrium ``v = g + a f / (alpha_z beta_z)``; the system is linear in ``(v - g, x)``
with input ``a f``, so once the start-up has decayed the offsets from the anchor ``g``
scale exactly with the amplitude ``a``.

Forcing term, eq. (19): a normalised mix of M transient basis functions psi_j and N
periodic ones varphi_i::

    f = (sum_j psi_j w~_j + sum_i varphi_i w_i) / (sum_j psi_j + sum_i varphi_i).

Basis design (the paper leaves it open; this is our choice)
-----------------------------------------------------------
The distance of the radius from the limit cycle, normalised by its start,
``rho = |r - mu| / |r0 - mu|``, falls from 1 to 0.  Its log,
``xi = ln(rho) / ln(rho_e)``, is a *transient progress* that is 0 at the start, reaches
1 when rho has fallen to the hand-over residual ``rho_e`` (at ``DMPParameters.transient_s``)
and keeps growing afterwards; near the limit cycle r converges exponentially, so xi is
close to linear in time.  A gate ``gamma(xi)`` (quintic smoothstep, 0 for
``xi <= xi_on``, 1 for ``xi >= 1``) hands the forcing term over from one family to the other:

* transient:  ``psi_j = (1 - gamma) exp(-h~_j (xi - c~_j)^2)``, Gaussians in xi centred
  at ``c~_j = xi(t_j)`` for times t_j evenly spread over ``[0, transient_s]``; active
  early, exactly zero once the radius is within ``rho_e`` of mu;
* periodic:   ``varphi_i = gamma exp(h (cos(phi - c_i) - 1))``, von Mises bumps evenly
  spaced in phase; they weigh in as r -> mu and alone form f on the limit cycle.

Widths are set from the spacing: sigma = width_ratio * spacing, ``h = 1 / sigma^2``
(von Mises) and ``h~_j = 1 / (2 sigma_j^2)`` (Gaussians).

Learning is locally weighted regression with a constant local model: each weight is
the activation-weighted mean of the target forcing term, computed by inverting (18)
on the demonstration (positions, velocities, accelerations from a Savitzky-Golay
filter), with a = 1.

Integration: the linear part of (18) is discretised exactly (matrix exponential) with
the forcing term held first-order (linearly interpolated over each step), so a step
is stable for any dt; internal substeps only keep the forcing term resolved in phase.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Sequence

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from bootstrap.errors import BadInput
from bootstrap.primitives.canonical import (
    CanonicalSystem,
    canonical_step,
    canonical_trajectory,
    radius_travel_time,
)

FORMAT_TAG = "learn-to-wipe periodic DMP v1"
_TWO_PI = 2.0 * math.pi
# A forcing term sample per at most this fraction of a basis-function spacing per step.
_SUBSTEPS_PER_SPACING = 4
# Relative regulariser of the LWR denominators: a basis function that saw no data gets
# weight 0, i.e. its share of the forcing term pulls towards the anchor.
_LWR_RIDGE = 1e-9


@dataclass(frozen=True)
class DMPParameters:
    """Constants of the periodic DMP, eqs. (17)-(19).

    Attributes
    ----------
    period_s : float
        Period p of the pattern (s); Omega = 2 pi / p (`omega`).
    eta : float
        Radius gain of eq. (17b) (1/s).  `from_timing` picks it from the transient length.
    mu : float
        Limit-cycle radius of eq. (17b).
    initial_radius : float
        r0, the radius at the start of a movement (> 0, != mu); the canonical system
        starts from (phi, r) = (0, r0) unless told otherwise.
    alpha, beta : float
        Exponents of eq. (17b).
    alpha_z, beta_z : float
        Spring constants of eq. (18); alpha_z / beta_z must be 4 (critical damping).
    n_transient, n_periodic : int
        M transient and N periodic basis functions of eq. (19).
    transient_width_ratio, periodic_width_ratio : float
        Basis width sigma as a fraction of the centre spacing.
    handover_residual : float
        rho_e: the periodic family has fully taken over when
        |r - mu| <= rho_e |r0 - mu| (0 < rho_e < 1).
    handover_onset : float
        xi_on in [0, 1): transient progress at which the periodic family starts to
        weigh in (about the fraction of `transient_s` elapsed).
    """

    period_s: float
    eta: float
    mu: float = 1.0
    initial_radius: float = 0.5
    alpha: float = 1.0
    beta: float = 1.0
    alpha_z: float = 25.0
    beta_z: float = 6.25
    n_transient: int = 10
    n_periodic: int = 40
    transient_width_ratio: float = 0.5
    periodic_width_ratio: float = 0.5
    handover_residual: float = 0.02
    handover_onset: float = 0.6

    def __post_init__(self) -> None:
        positive = ("period_s", "eta", "mu", "initial_radius", "alpha", "beta", "alpha_z", "beta_z",
                    "transient_width_ratio", "periodic_width_ratio")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise BadInput(f"DMPParameters.{name} = {value!r}: must be a finite number > 0")
        for name, least in (("n_transient", 2), ("n_periodic", 3)):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= least):
                raise BadInput(f"DMPParameters.{name} = {value!r}: must be an integer >= {least}")
            object.__setattr__(self, name, int(value))
        if abs(self.initial_radius - self.mu) <= 1e-9 * self.mu:
            raise BadInput(f"DMPParameters.initial_radius = {self.initial_radius!r}: must differ from mu = {self.mu!r}")
        if not abs(self.alpha_z / self.beta_z - 4.0) <= 1e-9:
            raise BadInput(
                f"DMPParameters: alpha_z / beta_z = {self.alpha_z}/{self.beta_z}: must be 4 (critical damping, eq. 18)"
            )
        if not 0.0 < self.handover_residual < 1.0:
            raise BadInput(f"DMPParameters.handover_residual = {self.handover_residual!r}: must be in (0, 1)")
        if not 0.0 <= self.handover_onset < 1.0:
            raise BadInput(f"DMPParameters.handover_onset = {self.handover_onset!r}: must be in [0, 1)")

    @classmethod
    def from_timing(cls, period_s: float, transient_s: float, **overrides: Any) -> DMPParameters:
        """Parameters whose canonical system finishes the hand-over at ``transient_s``.

        Solves eq. (17b) for the gain eta such that the radius reaches
        ``|r - mu| = rho_e |r0 - mu|`` exactly ``transient_s`` seconds after the start.

        Parameters
        ----------
        period_s : float
            Period of the pattern (s).
        transient_s : float
            Duration of the transient part (s), > 0.
        **overrides
            Any other `DMPParameters` field except ``eta``.
        """
        if "eta" in overrides:
            raise BadInput("DMPParameters.from_timing: eta is derived from transient_s; do not pass it")
        if not (math.isfinite(transient_s) and transient_s > 0):
            raise BadInput(f"DMPParameters.from_timing: transient_s = {transient_s!r}: must be > 0")
        unit = cls(period_s=period_s, eta=1.0, **overrides)
        return replace(unit, eta=unit.transient_s / transient_s)

    @property
    def omega(self) -> float:
        """Omega = 2 pi / period (rad/s), eq. (17a)."""
        return _TWO_PI / self.period_s

    @property
    def canonical(self) -> CanonicalSystem:
        """The canonical system (17) of these parameters."""
        return CanonicalSystem(omega=self.omega, mu=self.mu, eta=self.eta, alpha=self.alpha, beta=self.beta)

    @property
    def handover_radius(self) -> float:
        """Radius at which the periodic family has fully taken over (xi = 1)."""
        return self.mu + self.handover_residual * (self.initial_radius - self.mu)

    @property
    def transient_s(self) -> float:
        """Time (s) from the start (r = r0) to the end of the hand-over (xi = 1)."""
        return radius_travel_time(self.initial_radius, self.handover_radius, self.canonical)

    @property
    def n_basis(self) -> int:
        """M + N."""
        return self.n_transient + self.n_periodic


@dataclass(frozen=True, eq=False)
class BasisLayout:
    """Centres and widths of the basis functions of eq. (19), derived from `DMPParameters`.

    Attributes
    ----------
    transient_centres, transient_widths : ndarray, shape (M,)
        c~_j (transient progress xi, dimensionless) and h~_j of the Gaussians.
    periodic_centres : ndarray, shape (N,)
        c_i (rad) of the von Mises bumps.
    periodic_width : float
        h of the von Mises bumps.
    mu, initial_radius, log_residual, handover_onset : float
        mu, r0, ln(rho_e) and xi_on, for the transient progress and the gate.
    """

    transient_centres: NDArray[np.float64]
    transient_widths: NDArray[np.float64]
    periodic_centres: NDArray[np.float64]
    periodic_width: float
    mu: float
    initial_radius: float
    log_residual: float
    handover_onset: float


def basis_layout(params: DMPParameters) -> BasisLayout:
    """Place the basis functions of eq. (19) for ``params`` (see the module docstring)."""
    n_p = params.n_periodic
    spacing = _TWO_PI / n_p
    periodic_centres = spacing * np.arange(n_p)
    periodic_width = 1.0 / (params.periodic_width_ratio * spacing) ** 2

    t_j = np.linspace(0.0, params.transient_s, params.n_transient)
    _, radius_j = canonical_trajectory(t_j, params.canonical, params.initial_radius)
    log_residual = math.log(params.handover_residual)
    centres = _progress(radius_j, params.mu, params.initial_radius, log_residual)
    centres[0], centres[-1] = 0.0, 1.0  # exact by construction; remove quadrature round-off
    gaps = np.diff(centres)
    local_spacing = np.concatenate([gaps[:1], 0.5 * (gaps[1:] + gaps[:-1]), gaps[-1:]])
    transient_widths = 1.0 / (2.0 * (params.transient_width_ratio * local_spacing) ** 2)
    layout = BasisLayout(
        transient_centres=centres,
        transient_widths=transient_widths,
        periodic_centres=periodic_centres,
        periodic_width=float(periodic_width),
        mu=params.mu,
        initial_radius=params.initial_radius,
        log_residual=log_residual,
        handover_onset=params.handover_onset,
    )
    for array in (layout.transient_centres, layout.transient_widths, layout.periodic_centres):
        array.flags.writeable = False
    return layout


def _progress(radius: NDArray[np.float64], mu: float, r0: float, log_residual: float) -> NDArray[np.float64]:
    rho = np.maximum(np.abs(radius - mu) / abs(r0 - mu), 1e-300)
    return np.log(rho) / log_residual


def transient_progress(radius: ArrayLike, layout: BasisLayout) -> NDArray[np.float64]:
    """Transient progress xi(r) = ln(|r - mu| / |r0 - mu|) / ln(rho_e), shape of ``radius``.

    0 at the start radius, 1 at the end of the hand-over, growing without bound (capped
    near 690 / |ln rho_e|) as r -> mu.
    """
    return _progress(np.asarray(radius, dtype=float), layout.mu, layout.initial_radius, layout.log_residual)


def _smootherstep(u: NDArray[np.float64]) -> NDArray[np.float64]:
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0)


def handover_gate(radius: ArrayLike, layout: BasisLayout) -> NDArray[np.float64]:
    """Gate gamma(r) in [0, 1] weighting the periodic family (1 - gamma: the transient one).

    Quintic smoothstep of the transient progress between ``handover_onset`` and 1.
    """
    xi = transient_progress(radius, layout)
    return _smootherstep((xi - layout.handover_onset) / (1.0 - layout.handover_onset))


def basis_activations(
    phase: ArrayLike, radius: ArrayLike, layout: BasisLayout
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gated activations psi_j and varphi_i of eq. (19) along a canonical trajectory.

    Parameters
    ----------
    phase, radius : array, shape (T,)
        Canonical state (phi in rad, r).
    layout : BasisLayout

    Returns
    -------
    transient : ndarray, shape (T, M)
        psi_j(phi, r) = (1 - gamma(r)) exp(-h~_j (xi(r) - c~_j)^2).
    periodic : ndarray, shape (T, N)
        varphi_i(phi, r) = gamma(r) exp(h (cos(phi - c_i) - 1)).
    """
    phi = np.atleast_1d(np.asarray(phase, dtype=float))
    r = np.atleast_1d(np.asarray(radius, dtype=float))
    xi = transient_progress(r, layout)
    gate = _smootherstep((xi - layout.handover_onset) / (1.0 - layout.handover_onset))
    with np.errstate(under="ignore"):
        transient = (1.0 - gate)[:, None] * np.exp(
            -layout.transient_widths * (xi[:, None] - layout.transient_centres) ** 2
        )
        periodic = gate[:, None] * np.exp(
            layout.periodic_width * (np.cos(phi[:, None] - layout.periodic_centres) - 1.0)
        )
    return transient, periodic


def forcing_term(
    phase: ArrayLike,
    radius: ArrayLike,
    layout: BasisLayout,
    transient_weights: ArrayLike,
    periodic_weights: ArrayLike,
) -> NDArray[np.float64]:
    """Forcing term f(phi, r) of eq. (19) for every dimension.

    Parameters
    ----------
    phase, radius : array, shape (T,)
        Canonical state.
    layout : BasisLayout
    transient_weights : array, shape (D, M)
        w~ of eq. (19).
    periodic_weights : array, shape (D, N)
        w of eq. (19).

    Returns
    -------
    ndarray, shape (T, D)
        f, in the units of eq. (18) (position units; f / (alpha_z beta_z) is an offset).
    """
    transient, periodic = basis_activations(phase, radius, layout)
    numerator = transient @ np.asarray(transient_weights, dtype=float).T + periodic @ np.asarray(
        periodic_weights, dtype=float
    ).T
    return numerator / (transient.sum(axis=1) + periodic.sum(axis=1))[:, None]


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


def fit_weights(
    transient: NDArray[np.float64], periodic: NDArray[np.float64], target: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Locally weighted regression of eq. (19)'s weights, one weighted mean per basis function.

    ``w_k = sum_t A_k(t) f(t) / sum_t A_k(t)``: the weighted least-squares fit of a
    constant local model to the target forcing term, with the basis activation as weight.

    Parameters
    ----------
    transient, periodic : ndarray, shape (T, M) and (T, N)
        Gated activations (`basis_activations`).
    target : ndarray, shape (T, D)
        Target forcing term (`target_forcing`).

    Returns
    -------
    transient_weights, periodic_weights : ndarray, shape (D, M) and (D, N)
    """
    def lwr(activation: NDArray[np.float64]) -> NDArray[np.float64]:
        mass = activation.sum(axis=0)
        ridge = _LWR_RIDGE * max(float(mass.max()), 1e-300)
        return (activation.T @ target / (mass + ridge)[:, None]).T

    return lwr(transient), lwr(periodic)


@dataclass(frozen=True, eq=False)
class LearnedDMP:
    """A learned periodic DMP: parameters, per-dimension anchors and weights of eq. (19).

    Arrays are stored read-only.  `to_dict` / `from_dict` convert to and from plain
    JSON-able dicts (floats survive a JSON round trip exactly).

    Attributes
    ----------
    parameters : DMPParameters
    anchors_m : ndarray, shape (D,)
        Attractor g per dimension (m), eq. (18).
    start_position_m : ndarray, shape (D,)
        Position at the start of the learned trajectory (m); default `DMPIntegrator.reset` state.
    transient_weights : ndarray, shape (D, M)
        w~ of eq. (19).
    periodic_weights : ndarray, shape (D, N)
        w of eq. (19).
    dimension_names : tuple of str, length D
        E.g. ("x", "y") or ("x", "y", "z").
    """

    parameters: DMPParameters
    anchors_m: NDArray[np.float64]
    start_position_m: NDArray[np.float64]
    transient_weights: NDArray[np.float64]
    periodic_weights: NDArray[np.float64]
    dimension_names: tuple[str, ...]

    def __post_init__(self) -> None:
        p = self.parameters
        names = tuple(str(n) for n in self.dimension_names)
        d = len(names)
        if d == 0 or len(set(names)) != d:
            raise BadInput(f"LearnedDMP.dimension_names = {names!r}: must be non-empty and distinct")
        expected = {
            "anchors_m": (d,),
            "start_position_m": (d,),
            "transient_weights": (d, p.n_transient),
            "periodic_weights": (d, p.n_periodic),
        }
        for name, shape in expected.items():
            array = np.array(getattr(self, name), dtype=float, order="C")
            if array.shape != shape:
                raise BadInput(f"LearnedDMP.{name} has shape {array.shape}: must be {shape} for {d} dimensions")
            if not np.all(np.isfinite(array)):
                raise BadInput(f"LearnedDMP.{name}: contains non-finite values")
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        object.__setattr__(self, "dimension_names", names)

    @property
    def n_dims(self) -> int:
        """D, the number of transformation systems."""
        return len(self.dimension_names)

    def translated(self, offset_m: ArrayLike) -> LearnedDMP:
        """The same DMP moved by ``offset_m`` (shape (D,), m): anchors and start shift, weights unchanged."""
        offset = np.asarray(offset_m, dtype=float)
        return replace(self, anchors_m=self.anchors_m + offset, start_position_m=self.start_position_m + offset)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (str, float, int, lists) of this DMP."""
        return {
            "format": FORMAT_TAG,
            "parameters": asdict(self.parameters),
            "dimension_names": list(self.dimension_names),
            "anchors_m": self.anchors_m.tolist(),
            "start_position_m": self.start_position_m.tolist(),
            "transient_weights": self.transient_weights.tolist(),
            "periodic_weights": self.periodic_weights.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnedDMP:
        """Inverse of `to_dict`; raises `BadInput` naming what is missing or malformed."""
        if not isinstance(data, dict):
            raise BadInput(f"LearnedDMP.from_dict: expected a dict, got {type(data).__name__}")
        if data.get("format") != FORMAT_TAG:
            raise BadInput(f"LearnedDMP.from_dict: format = {data.get('format')!r}: must be {FORMAT_TAG!r}")
        keys = ("parameters", "dimension_names", "anchors_m", "start_position_m", "transient_weights",
                "periodic_weights")
        missing = [k for k in keys if k not in data]
        if missing:
            raise BadInput(f"LearnedDMP.from_dict: missing keys {missing}; expected {list(keys)}")
        raw = data["parameters"]
        known = {f.name for f in fields(DMPParameters)}
        if not isinstance(raw, dict) or set(raw) - known:
            unknown = sorted(set(raw) - known) if isinstance(raw, dict) else raw
            raise BadInput(f"LearnedDMP.from_dict: parameters has unknown entries {unknown}; valid: {sorted(known)}")
        return cls(
            parameters=DMPParameters(**raw),
            anchors_m=np.asarray(data["anchors_m"], dtype=float),
            start_position_m=np.asarray(data["start_position_m"], dtype=float),
            transient_weights=np.asarray(data["transient_weights"], dtype=float).reshape(
                len(data["dimension_names"]), -1
            ),
            periodic_weights=np.asarray(data["periodic_weights"], dtype=float).reshape(
                len(data["dimension_names"]), -1
            ),
            dimension_names=tuple(data["dimension_names"]),
        )


# ----------------------------------------------------------------------------- learning


def _uniform_samples(t_s: ArrayLike, values: ArrayLike, what: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate a sampled trajectory; resample onto a uniform grid (linear) if the steps vary."""
    t = np.asarray(t_s, dtype=float)
    y = np.array(values, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if t.ndim != 1 or y.ndim != 2 or y.shape[0] != t.shape[0]:
        raise BadInput(f"{what}: t_s has shape {t.shape} and the trajectory {y.shape}: need (T,) and (T, D)")
    if t.size < 8:
        raise BadInput(f"{what}: {t.size} samples: need at least 8")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise BadInput(f"{what}: contains non-finite values")
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise BadInput(f"{what}: t_s must be strictly increasing")
    if t[0] < 0:
        raise BadInput(f"{what}: t_s[0] = {t[0]}: must be >= 0 (time on the DMP's canonical clock)")
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
        grid = t[0] + dt * np.arange(n)
        y = np.column_stack([np.interp(grid, t, column) for column in y.T])
        t = grid
    return t, y


def differentiate(
    samples: NDArray[np.float64], dt: float, smoothing_window_s: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Smoothed position, velocity and acceleration of a uniformly sampled trajectory.

    Savitzky-Golay filter (cubic) over ``smoothing_window_s``; a window shorter than
    5 samples falls back to central differences (`numpy.gradient`).

    Parameters
    ----------
    samples : ndarray, shape (T, D)
        Positions (m).
    dt : float
        Sample step (s).
    smoothing_window_s : float
        Filter window (s).

    Returns
    -------
    position (m), velocity (m/s), acceleration (m/s^2) : ndarray, shape (T, D) each
    """
    n = samples.shape[0]
    window = min(int(round(smoothing_window_s / dt)) | 1, n if n % 2 else n - 1)
    if window < 5:
        velocity = np.gradient(samples, dt, axis=0)
        return samples, velocity, np.gradient(velocity, dt, axis=0)
    kw: dict[str, Any] = {"window_length": window, "polyorder": 3, "axis": 0, "mode": "interp"}
    return (
        scipy.signal.savgol_filter(samples, deriv=0, **kw),
        scipy.signal.savgol_filter(samples, deriv=1, delta=dt, **kw),
        scipy.signal.savgol_filter(samples, deriv=2, delta=dt, **kw),
    )


def periodic_mean(
    t_s: NDArray[np.float64], samples: NDArray[np.float64], radius: NDArray[np.float64], params: DMPParameters
) -> NDArray[np.float64]:
    """Mean of the periodic part, g = mean of x_w over whole periods (Sec. IV-A).

    The periodic part is where the hand-over is complete (|r - mu| <= rho_e |r0 - mu|,
    i.e. t >= `DMPParameters.transient_s` after a default start); the mean is taken over
    the largest whole number of periods of it that ends at the last sample (all of it if
    shorter than a period).

    Returns
    -------
    ndarray, shape (D,)
    """
    limit = params.handover_residual * abs(params.initial_radius - params.mu) * (1.0 + 1e-9)
    after = np.abs(radius - params.mu) <= limit
    if not np.any(after):
        raise BadInput(
            f"periodic mean: the trajectory ends at t = {t_s[-1]:.3f} s, before the transient ends "
            f"({params.transient_s:.3f} s after a default start); pass an explicit anchor"
        )
    first = t_s[np.argmax(after)]
    n_periods = math.floor((t_s[-1] - first) / params.period_s + 1e-9)
    if n_periods >= 1:
        after &= t_s > t_s[-1] - n_periods * params.period_s + 1e-9 * params.period_s
    return samples[after].mean(axis=0)


def fit_dmp(
    t_s: ArrayLike,
    positions_m: ArrayLike,
    params: DMPParameters,
    anchor_m: ArrayLike | None = None,
    dimension_names: Sequence[str] | None = None,
    smoothing_window_s: float = 0.15,
    canonical_state: tuple[ArrayLike, ArrayLike] | None = None,
) -> LearnedDMP:
    """Learn the weights of eq. (19) from a demonstrated trajectory (LWR, a = 1).

    Parameters
    ----------
    t_s : array, shape (T,)
        Sample times (s) on the DMP's canonical clock: t = 0 is the start of the
        movement, where (phi, r) = (0, r0).  Non-uniform steps are resampled.
    positions_m : array, shape (T, D) or (T,)
        Demonstrated positions (m).
    params : DMPParameters
        Period and transient timing must match the demonstration (`DMPParameters.from_timing`).
    anchor_m : array, shape (D,), optional
        Attractor g per dimension; None (or NaN entries) = mean of the periodic part
        (`periodic_mean`).  Any other value works: the forcing term then encodes the
        offset from that anchor, and the amplitude a scales it.
    dimension_names : sequence of str, optional
        Default "x", "y", "z", then "d3", "d4", ...
    smoothing_window_s : float
        Savitzky-Golay window for the derivatives (s).
    canonical_state : (phase, radius), arrays of shape (T,), optional
        The canonical state at each sample, e.g. logged from `DMPIntegrator.phase` /
        `.radius` while the trace was recorded.  Default: eq. (17) integrated from
        (0, r0) at t = 0, i.e. ``t_s`` is time since a default `DMPIntegrator.reset`.

    Returns
    -------
    LearnedDMP
    """
    n_in = np.asarray(t_s).shape[0] if np.ndim(t_s) == 1 else -1
    if canonical_state is not None:
        phase_in = np.unwrap(np.asarray(canonical_state[0], dtype=float))
        radius_in = np.asarray(canonical_state[1], dtype=float)
        if phase_in.shape != (n_in,) or radius_in.shape != (n_in,):
            raise BadInput(f"fit_dmp: canonical_state arrays have shapes {phase_in.shape}, {radius_in.shape}: "
                           f"need ({n_in},) like t_s")
        if not np.all(radius_in > 0):
            raise BadInput("fit_dmp: canonical_state radius must be > 0")
        positions_m = np.column_stack([np.asarray(positions_m, dtype=float).reshape(n_in, -1), phase_in, radius_in])
    t, samples = _uniform_samples(t_s, positions_m, "fit_dmp")
    if canonical_state is not None:
        samples, phase, radius = samples[:, :-2], samples[:, -2], samples[:, -1]
    else:
        phase, radius = canonical_trajectory(t, params.canonical, params.initial_radius)
    n_dims = samples.shape[1]
    if dimension_names is None:
        dimension_names = tuple(("x", "y", "z")[i] if i < 3 else f"d{i}" for i in range(n_dims))
    position, velocity, acceleration = differentiate(samples, t[1] - t[0], smoothing_window_s)
    anchor = np.full(n_dims, np.nan) if anchor_m is None else np.array(anchor_m, dtype=float).reshape(-1)
    if anchor.shape != (n_dims,):
        raise BadInput(f"fit_dmp: anchor_m has {anchor.size} entries: need one per dimension ({n_dims})")
    if np.any(np.isnan(anchor)):
        anchor = np.where(np.isnan(anchor), periodic_mean(t, samples, radius, params), anchor)
    layout = basis_layout(params)
    transient, periodic = basis_activations(phase, radius, layout)
    target = target_forcing(position, velocity, acceleration, anchor, params)
    transient_weights, periodic_weights = fit_weights(transient, periodic, target)
    start = samples[0] if t[0] <= (t[1] - t[0]) else anchor
    return LearnedDMP(
        parameters=params,
        anchors_m=anchor,
        start_position_m=start,
        transient_weights=transient_weights,
        periodic_weights=periodic_weights,
        dimension_names=tuple(dimension_names),
    )


def fit_dimension(
    learned: LearnedDMP,
    t_s: ArrayLike,
    trajectory_m: ArrayLike,
    anchor_m: float | None = None,
    name: str = "z",
    smoothing_window_s: float = 0.15,
    canonical_state: tuple[ArrayLike, ArrayLike] | None = None,
) -> LearnedDMP:
    """Add (or replace) one transformation system, learned from ``trajectory_m``.

    Used for the surface-adaptation trace z_w(t) (Sec. III-B, IV-A) once x, y are learned.

    Parameters
    ----------
    learned : LearnedDMP
        The DMP to extend; its parameters (period, timing, bases) are reused.
    t_s : array, shape (T,)
        Times (s) on the canonical clock of ``learned`` (time since its start from
        (0, r0)).  The trace may cover only part of the run, e.g. whole periods after
        the transient: basis functions it never activates get weight 0, so their share
        of the forcing term pulls towards the anchor.
    trajectory_m : array, shape (T,)
        The trace (m).
    anchor_m : float, optional
        Attractor g of the new dimension (m); None = mean of its periodic part.
        E.g. the approach height for z, so the forcing term encodes the press depth.
    name : str
        Dimension name; an existing name is replaced in place, a new one appended.
    smoothing_window_s : float
        Savitzky-Golay window for the derivatives (s).
    canonical_state : (phase, radius), arrays of shape (T,), optional
        Canonical state logged with the trace (`DMPIntegrator.phase`, `.radius`); use
        it if the run was not started by a default `DMPIntegrator.reset`.

    Returns
    -------
    LearnedDMP
        With D + 1 dimensions (or D if ``name`` was replaced).
    """
    anchor = None if anchor_m is None else [float(anchor_m)]
    single = fit_dmp(t_s, np.asarray(trajectory_m, dtype=float).reshape(-1, 1), learned.parameters, anchor,
                     (name,), smoothing_window_s, canonical_state)
    names = list(learned.dimension_names)
    arrays = {
        "anchors_m": (learned.anchors_m, single.anchors_m),
        "start_position_m": (learned.start_position_m, single.start_position_m),
        "transient_weights": (learned.transient_weights, single.transient_weights),
        "periodic_weights": (learned.periodic_weights, single.periodic_weights),
    }
    merged: dict[str, NDArray[np.float64]] = {}
    if name in names:
        index = names.index(name)
        for key, (old, new) in arrays.items():
            array = old.copy()
            array[index] = new[0]
            merged[key] = array
    else:
        names.append(name)
        for key, (old, new) in arrays.items():
            merged[key] = np.concatenate([old, new], axis=0)
    return replace(learned, dimension_names=tuple(names), **merged)


def learn_periodic_dmp(
    t_s: ArrayLike,
    positions_m: ArrayLike,
    period_s: float,
    transient_s: float,
    anchor_m: ArrayLike | None = None,
    smoothing_window_s: float = 0.15,
    **parameter_overrides: Any,
) -> LearnedDMP:
    """`DMPParameters.from_timing` + `fit_dmp`: learn a DMP from a segmented demonstration.

    Parameters
    ----------
    t_s, positions_m : arrays, shape (T,) and (T, D)
        Demonstration; t = 0 is the start of the movement.
    period_s, transient_s : float
        Period and end of the transient part (s), e.g. from `segment_demonstration`.
    anchor_m : array, shape (D,), optional
        See `fit_dmp`.
    **parameter_overrides
        Other `DMPParameters` fields (n_periodic, alpha_z, ...).
    """
    params = DMPParameters.from_timing(period_s, transient_s, **parameter_overrides)
    return fit_dmp(t_s, positions_m, params, anchor_m, smoothing_window_s=smoothing_window_s)


# ----------------------------------------------------------------------------- integration


@dataclass(frozen=True, eq=False)
class Discretization:
    """Exact first-order-hold discretisation of eq. (18) over a step h.

    For the state s = (v - g, x) and input u = a f, linear over the step:
    ``s(t + h) = phi @ s(t) + gamma0 * u(t) + gamma1 * u(t + h)``.
    """

    step_s: float
    phi: NDArray[np.float64]  # (2, 2)
    gamma0: NDArray[np.float64]  # (2,)
    gamma1: NDArray[np.float64]  # (2,)


def _system_matrices(params: DMPParameters) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    omega = params.omega
    a = omega * np.array([[0.0, 1.0], [-params.alpha_z * params.beta_z, -params.alpha_z]])
    b = np.array([0.0, omega])
    return a, b


def discretize_transformation(params: DMPParameters, step_s: float) -> Discretization:
    """First-order-hold discretisation of eq. (18) over ``step_s`` (via one 4x4 matrix exponential)."""
    a, b = _system_matrices(params)
    augmented = np.zeros((4, 4))
    augmented[:2, :2] = a * step_s
    augmented[:2, 2] = b * step_s
    augmented[2, 3] = 1.0
    e = scipy.linalg.expm(augmented)
    gamma_hold, gamma_ramp = e[:2, 2], e[:2, 3]
    return Discretization(step_s=step_s, phi=e[:2, :2].copy(), gamma0=gamma_hold - gamma_ramp, gamma1=gamma_ramp.copy())


def _expm_2x2(a: NDArray[np.float64], times: NDArray[np.float64]) -> NDArray[np.float64]:
    """exp(A t) for a real 2x2 A at many t, shape (T, 2, 2) (Cayley-Hamilton closed form)."""
    m = 0.5 * np.trace(a)
    q2 = m * m - np.linalg.det(a)
    t = times[:, None, None]
    z = q2 * t * t
    small = np.abs(z) < 1e-6
    with np.errstate(invalid="ignore", over="ignore"):
        if q2 >= 0:
            q = math.sqrt(q2)
            c = np.where(small, 1.0 + z / 2.0 + z * z / 24.0, np.cosh(q * t))
            s = np.where(small, t * (1.0 + z / 6.0 + z * z / 120.0), np.sinh(q * t) / (q if q > 0 else 1.0))
        else:
            w = math.sqrt(-q2)
            c = np.where(small, 1.0 + z / 2.0 + z * z / 24.0, np.cos(w * t))
            s = np.where(small, t * (1.0 + z / 6.0 + z * z / 120.0), np.sin(w * t) / w)
    shifted = a - m * np.eye(2)
    return np.exp(m * t) * (c * np.eye(2) + s * shifted)


def _substeps(params: DMPParameters, dt: float) -> int:
    """Substeps per ``dt`` so the forcing term is sampled at least 4x per basis spacing."""
    max_step = params.period_s / (params.n_periodic * _SUBSTEPS_PER_SPACING)
    return max(1, math.ceil(dt / max_step - 1e-9))


def simulate(
    learned: LearnedDMP,
    duration_s: float,
    dt: float,
    amplitude: float | ArrayLike = 1.0,
    position0_m: ArrayLike | None = None,
    velocity0_m_s: ArrayLike | None = None,
    phase0: float = 0.0,
    radius0: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Vectorised rollout of eqs. (17)-(19) with a constant amplitude.

    Same discretisation as `DMPIntegrator.step` (so the two agree to round-off): the
    canonical radius is stepped, the forcing term is evaluated for all samples at once
    and the linear recursion is solved by superposition (matrix powers + FFT convolution).

    Parameters
    ----------
    learned : LearnedDMP
    duration_s : float
        Length of the rollout (s); ``floor(duration_s / dt) + 1`` samples.
    dt : float
        Output sample step (s).
    amplitude : float or array, shape (D,)
        a of eq. (18), held constant.
    position0_m, velocity0_m_s : array, shape (D,), optional
        Start state; defaults: ``learned.start_position_m`` and 0.
    phase0, radius0 : float
        Start of the canonical system; radius0 defaults to r0 (start of the transient).

    Returns
    -------
    t_s : ndarray, shape (T,)
        Time since the start (s).
    position_m : ndarray, shape (T, D)
        v of eq. (18).
    velocity_m_s : ndarray, shape (T, D)
        dv/dt = Omega x.
    """
    t, position, velocity, _ = _simulate(
        learned, duration_s, dt, amplitude, position0_m, velocity0_m_s, phase0, radius0
    )
    return t, position, velocity


def _simulate(
    learned: LearnedDMP,
    duration_s: float,
    dt: float,
    amplitude: float | ArrayLike,
    position0_m: ArrayLike | None,
    velocity0_m_s: ArrayLike | None,
    phase0: float,
    radius0: float | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    params = learned.parameters
    if not (dt > 0 and math.isfinite(dt)):
        raise BadInput(f"simulate: dt = {dt!r}: must be > 0")
    if not (duration_s >= 0 and math.isfinite(duration_s)):
        raise BadInput(f"simulate: duration_s = {duration_s!r}: must be >= 0")
    n_out = int(math.floor(duration_s / dt + 1e-9)) + 1
    n_sub = _substeps(params, dt)
    h = dt / n_sub
    n = (n_out - 1) * n_sub + 1
    position0, velocity0 = _start_state(learned, position0_m, velocity0_m_s)
    r0 = params.initial_radius if radius0 is None else float(radius0)
    if not r0 > 0:
        raise BadInput(f"simulate: radius0 = {r0!r}: must be > 0")

    system = params.canonical
    radius = np.empty(n)
    r = r0
    radius[0] = r
    for i in range(1, n):
        _, r = canonical_step(0.0, r, h, system)
        radius[i] = r
    phase = phase0 + params.omega * h * np.arange(n)
    layout = basis_layout(params)
    u = forcing_term(phase, radius, layout, learned.transient_weights, learned.periodic_weights) * np.asarray(
        amplitude, dtype=float
    )

    disc = discretize_transformation(params, h)
    a_matrix, _ = _system_matrices(params)
    powers = _expm_2x2(a_matrix, h * np.arange(n))  # phi^k, (n, 2, 2)
    b_hat = disc.phi @ disc.gamma1 + disc.gamma0
    s0 = np.stack([position0 - learned.anchors_m, velocity0 / params.omega])  # (2, D)
    s0_hat = s0 - disc.gamma1[:, None] * u[0][None, :]
    free = powers @ s0_hat  # (n, 2, D)
    impulse = powers @ b_hat  # (n, 2)
    forced = np.zeros_like(free)
    if n > 1:
        conv = scipy.signal.fftconvolve(impulse[:, :, None], u[:, None, :], axes=0)
        forced[1:] = conv[: n - 1]
    state = free + forced + disc.gamma1[None, :, None] * u[:, None, :]
    state = state[::n_sub]
    t = dt * np.arange(n_out)
    return t, state[:, 0, :] + learned.anchors_m, state[:, 1, :] * params.omega, float(radius[-1])


def _start_state(
    learned: LearnedDMP, position_m: ArrayLike | None, velocity_m_s: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    d = learned.n_dims
    position = learned.start_position_m.copy() if position_m is None else np.array(position_m, dtype=float)
    velocity = np.zeros(d) if velocity_m_s is None else np.array(velocity_m_s, dtype=float)
    if position.shape != (d,) or velocity.shape != (d,):
        raise BadInput(
            f"start state has shapes {position.shape} and {velocity.shape}: need ({d},) for {learned.dimension_names}"
        )
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
        raise BadInput("start state contains non-finite values")
    return position, velocity


class DMPIntegrator:
    """Online integration of a `LearnedDMP` for a control loop (thin holder of state).

    ``step(dt, amplitude)`` advances the canonical system (17) and the transformation
    systems (18) by dt and returns position and velocity.  Buffers are preallocated
    and the forcing term (19) is a few vectorised numpy calls (the transient family is
    skipped once the gate has closed), so a step costs ~10-20 us.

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

    @property
    def gate(self) -> float:
        """Hand-over gate gamma(r) in [0, 1]: 0 transient family only, 1 periodic only."""
        return self._gate(self._radius)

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
            raise BadInput(f"DMPIntegrator.reset: radius = {r!r}: must be > 0")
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
            raise BadInput(f"DMPIntegrator.step: dt = {dt!r}: must be > 0")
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

    def rollout(self, duration_s: float, dt: float, amplitude: float | ArrayLike = 1.0) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Vectorised `simulate` from the current state; leaves the integrator at the last sample.

        Returns
        -------
        t_s : ndarray, shape (T,)
            Times since the last `reset` (s), starting at the current time.
        position_m, velocity_m_s : ndarray, shape (T, D)
        """
        t, position, velocity, radius = _simulate(
            self.learned, duration_s, dt, amplitude, self.position_m, self.velocity_m_s, self._phase, self._radius
        )
        elapsed = float(t[-1])
        start_time = self._time
        self._time = start_time + elapsed
        self._phase = (self._phase + self._omega * elapsed) % (2.0 * math.pi)
        self._radius = radius
        self._z[0] = position[-1] - self._anchors
        self._z[1] = velocity[-1] / self._omega
        self._normalised_forcing(self._phase, self._radius, self._f[0])
        return t + start_time, position, velocity
