"""Forcing term of the periodic DMP, eq. (19) of learn-to-wipe.

A normalised mix of the M transient basis functions psi_j and the N periodic ones
varphi_i (`bootstrap.primitives.basis`)::

    f = (sum_j psi_j w~_j + sum_i varphi_i w_i) / (sum_j psi_j + sum_i varphi_i).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.basis import BasisLayout, basis_activations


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
