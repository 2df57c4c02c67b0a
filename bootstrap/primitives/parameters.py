"""Constants of the periodic DMP, eqs. (17)-(19) of learn-to-wipe, and the timing derived from them."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from typing import Any

from bootstrap.primitives.canonical import CanonicalSystem, check_positive, radius_travel_time

_TWO_PI = 2.0 * math.pi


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
            check_positive(f"DMPParameters.{name}", getattr(self, name))
        for name, least in (("n_transient", 2), ("n_periodic", 3)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise TypeError(f"DMPParameters.{name} = {value!r}: must be an integer, not {type(value).__name__}")
            if value < least:
                raise ValueError(f"DMPParameters.{name} = {value!r}: must be >= {least}")
            object.__setattr__(self, name, int(value))
        if abs(self.initial_radius - self.mu) <= 1e-9 * self.mu:
            raise ValueError(f"DMPParameters.initial_radius = {self.initial_radius!r}: must differ from mu = {self.mu!r}")
        if not abs(self.alpha_z / self.beta_z - 4.0) <= 1e-9:
            raise ValueError(
                f"DMPParameters: alpha_z / beta_z = {self.alpha_z}/{self.beta_z}: must be 4 (critical damping, eq. 18)"
            )
        if not 0.0 < self.handover_residual < 1.0:
            raise ValueError(f"DMPParameters.handover_residual = {self.handover_residual!r}: must be in (0, 1)")
        if not 0.0 <= self.handover_onset < 1.0:
            raise ValueError(f"DMPParameters.handover_onset = {self.handover_onset!r}: must be in [0, 1)")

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
            raise TypeError("DMPParameters.from_timing: eta is derived from transient_s; do not pass it")
        check_positive("DMPParameters.from_timing: transient_s", transient_s)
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

