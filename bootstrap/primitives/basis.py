"""Basis functions of the forcing term, eq. (19) of learn-to-wipe, and the hand-over gate.

With ``rho = |r - mu| / |r0 - mu|`` the radius's normalised distance from the limit
cycle, the transient progress ``xi = ln(rho) / ln(rho_e)`` is 0 at the start, 1 at the
end of the hand-over (`DMPParameters.transient_s`) and grows on as r -> mu.  The gate
gamma(xi), a quintic smoothstep from 0 at ``xi <= xi_on`` to 1 at ``xi >= 1``, weighs
the two families:

* transient, M Gaussians in xi: ``psi_j = (1 - gamma) exp(-h~_j (xi - c~_j)^2)``,
  centred at c~_j = xi(t_j) for times t_j evenly spread over [0, transient_s],
  ``h~_j = 1 / (2 sigma_j^2)``; exactly zero once the hand-over is complete;
* periodic, N von Mises bumps in phase: ``varphi_i = gamma exp(h (cos(phi - c_i) - 1))``,
  c_i evenly spaced, ``h = 1 / sigma^2``; alone on the limit cycle;

with sigma = width ratio x centre spacing.  The paper leaves the basis open; why this
one is in docs/decisions.md, "Primitives (DMP)".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.canonical import canonical_trajectory
from bootstrap.primitives.parameters import DMPParameters

_TWO_PI = 2.0 * math.pi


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
    """Centres and widths of the basis functions of eq. (19) for ``params`` (see the module docstring)."""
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
    """Quintic smoothstep 6u^5 - 15u^4 + 10u^3 of u clipped to [0, 1]: the gate gamma."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0)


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
