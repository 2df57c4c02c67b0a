"""Haptic effect estimation: re-execute recorded telemetry on a particle model.

haptic-effect-inference Sec. IV-V, from tool centre point positions and wrist forces
alone (no camera, no ground truth):

1. reject invalid samples (NaN, infinities, missing rows) and count them;
2. normal force (``-f_z``) and normalized force f'_n, eq. (3);
3. high-confidence samples, eq. (4), and their RANSAC surface plane, eq. (5); then,
   for compliant tools, a RANSAC fit of the TCP's sinking below that plane against the
   force, over all pressing samples (`bootstrap.haptic.surface.fit_pressed_surface`);
4. label every sample CONTACT / REJECTED (force off the plane: a disturbance) /
   NO_CONTACT / INVALID, with the force now along the plane's normal
   (`bootstrap.haptic.surface`);
5. each contact sample acts with the probability of the contact model, eq. (6)
   (`bootstrap.haptic.contact_model` documents the mapping), one uniform draw per
   sample from the caller's generator;
6. the acting samples absorb, collect or skim the particles under the tool footprint
   (`bootstrap.haptic.effects`).

Randomness comes only from the ``rng`` argument: first one integer seeds RANSAC, then
(per-grain absorb only) one uniform number per particle, then one per telemetry
sample, so equal seeds give equal estimates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from bootstrap.haptic.contact_model import ContactModel
from bootstrap.haptic.effects import Task, absorbed, check_footprint, exposure, motion_directions, push
from bootstrap.haptic.particles import ParticleSet
from bootstrap.haptic.record import HapticRecord
from bootstrap.haptic.surface import (
    Plane,
    SampleLabel,
    fit_plane,
    fit_pressed_surface,
    high_confidence,
    label_samples,
    normal_force_n,
)
from bootstrap.geometry import Footprint


@dataclass(frozen=True)
class HapticEstimate:
    """The estimated effect of one recorded wiping motion.

    Attributes
    ----------
    particles : the particle set after the motion (a new set).
    remaining_fraction : share of all particles still active (absorb, skim); for
        collect use ``particles.fraction_outside(goal)``.
    labels : (T,) int8 `SampleLabel` per telemetry sample.
    plane : the fitted surface z = a x + b y + c (world, m), or None without one.
    invalid_samples : number of rows with missing or non-finite data.
    effect_samples : number of contact samples that acted (eq. (6) draw succeeded).
    f_prime : (T,) normalized normal force, eq. (3) (0 on invalid rows).
    acted : (T,) bool, the samples that acted.
    """

    particles: ParticleSet
    remaining_fraction: float
    labels: np.ndarray
    plane: Plane | None
    invalid_samples: int
    effect_samples: int
    f_prime: np.ndarray
    acted: np.ndarray

    def label_counts(self) -> dict[str, int]:
        """Number of samples per label name."""
        return {label.name.lower(): int(np.count_nonzero(self.labels == label)) for label in SampleLabel}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-sample or per-particle arrays), for the run log."""
        return {
            "remaining_fraction": self.remaining_fraction,
            "plane": None if self.plane is None else list(self.plane),
            "invalid_samples": self.invalid_samples,
            "effect_samples": self.effect_samples,
            "labels": self.label_counts(),
            "particles": len(self.particles),
            "active_particles": self.particles.n_active,
        }


def estimate_effect(
    record: HapticRecord,
    particles: ParticleSet,
    tool: Footprint,
    task: Task,
    model: ContactModel,
    rng: np.random.Generator,
    surface_region: Sequence[float] | None = None,
    per_grain: bool = False,
) -> HapticEstimate:
    """Estimate what a recorded wiping motion did to the medium (Sec. IV).

    Parameters
    ----------
    record : the telemetry, T samples (world frame).
    particles : the particle model before the motion (not changed).
    tool : the tool's footprint; its kind, size and yaw are used, its centre is
        ignored: it is placed on each sample's TCP x-y.
    task : absorb, collect or skim (or their names).
    model : the tool-medium-surface contact model.
    rng : the only source of randomness (RANSAC's seed, one Bernoulli draw per sample).
    surface_region : (x_min, y_min, x_max, y_max) of the surface (m), required for
        skim: particles pushed out of it fall off.  Not used by absorb and collect.
    per_grain : absorb only.  False (the paper): one draw per sample decides for all
        particles under the footprint together.  True: every grain under a contact
        sample is taken up with that sample's P(effect) on its own, i.e. a particle
        survives with prob. prod(1 - P_j) over the samples j whose footprint covered it
        (one draw per particle, `bootstrap.haptic.effects.exposure`).  The expectation
        is the same; per grain it is not lumpy at a low telemetry rate (60 Hz here,
        where one sample's footprint holds a fifth of the patch).

    Returns
    -------
    HapticEstimate
    """
    task = Task(task)
    check_footprint(tool)
    if task is Task.SKIM and surface_region is None:
        raise ValueError("skim needs surface_region (x_min, y_min, x_max, y_max): particles fall off beyond it")
    ransac_seed = int(rng.integers(2**31 - 1))
    # Per grain: one draw per particle, taken before anything that depends on the record's
    # length, so that re-estimating a growing record with the same seed keeps each
    # particle's draw (a particle once absorbed stays absorbed as the record grows).
    grain_draws = rng.random(len(particles)) if per_grain and task is Task.ABSORB else None
    draws = rng.random(len(record))
    labelled = label_record(record, model, ransac_seed)
    tcp, labels = labelled.tcp_m, labelled.labels
    f_prime = model.normalized_force(labelled.normal_n)
    probability = model.effect_probability(f_prime)
    contact = labels == SampleLabel.CONTACT
    acted = contact & (draws < probability)
    centres = tcp[acted, :2]
    if task is Task.ABSORB and per_grain:
        positions = particles.positions
        active = particles.active & absorb_survivors(positions, tcp[contact, :2], probability[contact], tool, grain_draws)
    elif task is Task.ABSORB:
        positions, active = particles.positions, particles.active.copy()
        candidates = np.flatnonzero(active)
        active[candidates[absorbed(positions[candidates], centres, tool)]] = False
    else:
        directions = motion_directions(tcp[:, :2], labelled.valid)[acted]
        region = surface_region if task is Task.SKIM else None
        positions, active = push(particles.positions, particles.active, centres, directions, tool, region)
    after = ParticleSet(positions, active)
    return HapticEstimate(
        particles=after,
        remaining_fraction=after.remaining_fraction(),
        labels=labels,
        plane=labelled.plane,
        invalid_samples=int(np.count_nonzero(~labelled.valid)),
        effect_samples=int(np.count_nonzero(acted)),
        f_prime=f_prime,
        acted=acted,
    )


@dataclass(frozen=True)
class LabelledRecord:
    """A record after steps 1-4 of the module docstring (what the contact model's mu and sigma do not change).

    Attributes
    ----------
    tcp_m : (T, 3) TCP positions, invalid rows zeroed (world, m).
    valid : (T,) bool, rows with finite data.
    normal_n : (T,) normal force (N) along the fitted plane's normal (along -z without a plane), 0 on invalid rows.
    labels : (T,) int8 `SampleLabel` per sample.
    plane : the fitted surface, or None.
    """

    tcp_m: np.ndarray
    valid: np.ndarray
    normal_n: np.ndarray
    labels: np.ndarray
    plane: Plane | None


def label_record(record: HapticRecord, model: ContactModel, ransac_seed: int) -> LabelledRecord:
    """Steps 1-4 (module docstring): valid rows, normal force, surface plane(s) and sample labels.

    They depend on the model's f_max, f_norm, eps and f_contact, not on mu and sigma, so a
    calibration that searches mu labels each record once (`bootstrap.haptic.calibration`).
    ``ransac_seed`` seeds both RANSAC fits.
    """
    valid = record.valid
    tcp = np.where(valid[:, None], record.tcp_m, 0.0)
    force = np.where(valid[:, None], record.force_n, 0.0)
    normal = np.where(valid, normal_force_n(force), 0.0)
    confident = high_confidence(model.normalized_force(normal), valid)
    plane = fit_plane(tcp[confident], model.plane_eps_m, ransac_seed)
    if plane is not None:
        normal = np.where(valid, normal_force_n(force, plane), 0.0)
    pressed = None
    if plane is not None:
        pressing = valid & (normal >= model.f_contact_n)
        # The compliance can only turn a sample more than eps above the plane and
        # pressing lighter than f_norm into contact; without such samples the labels are
        # the plane's, and the second RANSAC fit is skipped.
        light_above = pressing & (normal < model.f_norm_n)
        light_above[light_above] = plane.height_m(tcp[light_above]) > model.plane_eps_m
        if light_above.any():
            pressed = fit_pressed_surface(tcp, normal, pressing, plane, model.f_norm_n, model.plane_eps_m, ransac_seed)
    labels = label_samples(tcp, normal, valid, plane, model.plane_eps_m, model.f_contact_n, pressed)
    return LabelledRecord(tcp, valid, normal, labels, plane)


def absorb_survivors(
    positions_m: np.ndarray, centres_m: np.ndarray, probability: np.ndarray, tool: Footprint, grain_draws: np.ndarray
) -> np.ndarray:
    """(N,) bool: the particles a per-grain absorb leaves (`estimate_effect` with ``per_grain``).

    ``centres_m`` (M, 2) are the contact samples' TCP x-y and ``probability`` (M,) their
    P(effect); a particle survives with prod(1 - P_j) over the samples whose footprint
    covered it, decided by its uniform draw in ``grain_draws`` (N,).
    """
    weights = -np.log1p(-np.minimum(probability, 1.0 - 1e-12))
    survive = np.exp(-exposure(positions_m, centres_m, weights, tool))
    return grain_draws < survive
