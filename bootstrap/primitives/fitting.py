"""Learning the periodic DMP from a demonstrated trajectory: locally weighted regression of eq. (19).

The target forcing term inverts eq. (18) with a = 1 on the demonstration (position,
velocity and acceleration from a Savitzky-Golay filter); each weight is the
activation-weighted mean of the target (LWR with a constant local model).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.basis import basis_activations, basis_layout
from bootstrap.primitives.canonical import canonical_trajectory
from bootstrap.primitives.demonstration import Demonstration
from bootstrap.primitives.learned import LearnedDMP
from bootstrap.primitives.parameters import DMPParameters
from bootstrap.primitives.segmentation import Segmentation, segmentation_of
from bootstrap.primitives.transformation import target_forcing

# Relative regulariser of the LWR denominators: a basis function that saw no data gets
# weight 0, i.e. its share of the forcing term pulls towards the anchor.
_LWR_RIDGE = 1e-9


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


def _uniform_samples(t_s: ArrayLike, values: ArrayLike, what: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate a sampled trajectory; resample onto a uniform grid (linear) if the steps vary."""
    t = np.asarray(t_s, dtype=float)
    y = np.array(values, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if t.ndim != 1 or y.ndim != 2 or y.shape[0] != t.shape[0]:
        raise ValueError(f"{what}: t_s has shape {t.shape} and the trajectory {y.shape}: need (T,) and (T, D)")
    if t.size < 8:
        raise ValueError(f"{what}: {t.size} samples: need at least 8")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError(f"{what}: contains non-finite values")
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise ValueError(f"{what}: t_s must be strictly increasing")
    if t[0] < 0:
        raise ValueError(f"{what}: t_s[0] = {t[0]}: must be >= 0 (time on the DMP's canonical clock)")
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
    import scipy.signal  # here, not at the top: its import costs more than many commands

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
        raise ValueError(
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
            raise ValueError(f"fit_dmp: canonical_state arrays have shapes {phase_in.shape}, {radius_in.shape}: "
                           f"need ({n_in},) like t_s")
        if not np.all(radius_in > 0):
            raise ValueError("fit_dmp: canonical_state radius must be > 0")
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
        raise ValueError(f"fit_dmp: anchor_m has {anchor.size} entries: need one per dimension ({n_dims})")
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


def learn_from_demonstration(
    demo: Demonstration, segmentation: Segmentation | None = None, **parameter_overrides: Any
) -> LearnedDMP:
    """Segment (unless given) and learn the planar wiping DMP (x, y) of a demonstration.

    Parameters
    ----------
    demo : Demonstration
    segmentation : Segmentation, optional
        Default `segmentation_of` ``demo`` (the stored record for the shipped demonstration).
    **parameter_overrides
        `DMPParameters` fields other than period / eta (e.g. n_periodic).

    Returns
    -------
    LearnedDMP
        Two dimensions ("x", "y"), anchors = means of the periodic part, on the
        demonstration's clock (t = 0 at its start).
    """
    seg = segmentation_of(demo) if segmentation is None else segmentation
    return learn_periodic_dmp(
        demo.t_s - demo.t_s[0], demo.xy_m, seg.period_s, seg.transient_end_s, **parameter_overrides
    )
