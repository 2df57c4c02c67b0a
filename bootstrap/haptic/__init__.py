"""Haptic particle effect estimator (haptic-effect-inference, seed paper 2).

Infers what a wiping motion did to the medium from the recorded TCP positions and
wrist forces alone: normalized force (eq. 3), high-confidence samples (eq. 4), RANSAC
surface plane (eq. 5), a log-normal contact model (eq. 6) deciding per contact sample
whether the particles under the tool footprint are absorbed, collected or skimmed, and
KDE waypoints for a recovery motion (Sec. V).  numpy, scipy and scikit-learn, with collect's and
skim's time loop compiled by numba: nothing here imports PyBullet.

Modules, one concept each: `record` (the telemetry), `contact_model` (eqs. 3, 6 and
the force-to-effect mapping), `surface` (eqs. 4-5 and sample labels), `particles`
(eq. 1), `effects` (absorb, collect, skim), `estimator` (the pipeline), `recovery`
(KDE waypoints).
"""

from bootstrap.haptic.contact_model import HIGH_CONFIDENCE_BAND, PAPER_SPONGE, ContactModel
from bootstrap.haptic.effects import Task
from bootstrap.haptic.estimator import HapticEstimate, estimate_effect
from bootstrap.haptic.particles import ParticleSet
from bootstrap.haptic.record import HapticRecord
from bootstrap.haptic.recovery import recovery_waypoints
from bootstrap.haptic.surface import Plane, SampleLabel

__all__ = [
    "HIGH_CONFIDENCE_BAND",
    "PAPER_SPONGE",
    "ContactModel",
    "HapticEstimate",
    "HapticRecord",
    "ParticleSet",
    "Plane",
    "SampleLabel",
    "Task",
    "estimate_effect",
    "recovery_waypoints",
]
