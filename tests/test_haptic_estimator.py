"""The haptic particle estimator (haptic-effect-inference): pure numerics, no PyBullet."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from bootstrap.haptic import (
    PAPER_SPONGE,
    ContactModel,
    HapticRecord,
    ParticleSet,
    SampleLabel,
    Task,
    estimate_effect,
    recovery_waypoints,
)
from bootstrap.haptic.effects import absorbed, centred, exit_distance, exposure, push
from bootstrap.haptic.particles import points_in_region
from bootstrap.haptic.surface import fit_plane
from bootstrap.geometry import Footprint, footprint_mask, points_in_footprint

TABLE_Z = 0.75
SURE = ContactModel(mu=50.0, sigma=1.0, f_max_n=25.0, f_norm_n=25.0)
"""A contact model whose every contact sample acts (P = 1 down to f' = 0.2)."""
BOX = Footprint("box", (0.0, 0.0), 0.3, half_x_m=0.045, half_y_m=0.03)
FOOTPRINTS = {
    "box": BOX,
    "box_level": Footprint("box", (0.0, 0.0), 0.0, half_x_m=0.045, half_y_m=0.03),
    "disk": Footprint("disk", (0.0, 0.0), 0.0, radius_m=0.035),
    "annulus": Footprint("annulus", (0.0, 0.0), 0.0, radius_m=0.055, inner_radius_m=0.0225),
}
PATCH = (0.2, -0.1, 0.4, 0.1)


def _wipe_path(n: int = 600, rate_hz: float = 60.0) -> np.ndarray:
    """A Lissajous wiping pattern over PATCH (n, 2), world x-y (m)."""
    t = np.arange(n) / rate_hz
    return np.column_stack([0.3 + 0.08 * np.sin(2 * np.pi * t / 3.0), 0.07 * np.sin(2 * np.pi * t / 7.0)])


def _record(xy: np.ndarray, z: np.ndarray | float = TABLE_Z, force_n: np.ndarray | float = 25.0) -> HapticRecord:
    """Telemetry pressing with ``force_n`` (N, positive down) at TCP (x, y, z)."""
    n = len(xy)
    force = np.zeros((n, 3))
    force[:, 2] = -np.broadcast_to(force_n, (n,))
    tcp = np.column_stack([xy, np.broadcast_to(z, (n,))])
    return HapticRecord(np.arange(n) / 60.0, tcp, force)


def _union(points: np.ndarray, centres: np.ndarray, footprint: Footprint) -> np.ndarray:
    """Oracle: points under the footprint at any centre, one centre at a time."""
    hit = np.zeros(len(points), dtype=bool)
    for cx, cy in centres:
        placed = Footprint(footprint.kind, (cx, cy), footprint.yaw_rad, footprint.half_x_m, footprint.half_y_m, footprint.radius_m, footprint.inner_radius_m)
        hit |= points_in_footprint(placed, points[:, 0], points[:, 1])
    return hit


def _naive_push(positions, active, centres, directions, footprint, region=None):
    """Oracle: the sequential push, every sample against every particle, world frame."""
    positions, active = positions.copy(), active.copy()
    for (cx, cy), (ux, uy) in zip(centres, directions):
        if ux == 0.0 and uy == 0.0:
            continue
        placed = Footprint(footprint.kind, (cx, cy), footprint.yaw_rad, footprint.half_x_m, footprint.half_y_m, footprint.radius_m, footprint.inner_radius_m)
        under = np.flatnonzero(points_in_footprint(placed, positions[:, 0], positions[:, 1]) & active)
        step = exit_distance(centred(footprint), positions[under, 0] - cx, positions[under, 1] - cy, ux, uy)
        positions[under] += step[:, None] * np.array([ux, uy])
        if region is not None:
            active[under] = points_in_region(positions[under], region)
    return positions, active


def _particles(seed: int = 0, n: int = 3000) -> ParticleSet:
    return ParticleSet.uniform_box(np.random.default_rng(seed), n, PATCH)


# --- footprint geometry shared with the dirt field -------------------------------------------


def test_points_in_footprint_broadcasts_and_matches_footprint_mask():
    """points_in_footprint broadcasts over point arrays and is what footprint_mask evaluates."""
    cells = (np.arange(60) + 0.5) * 0.002
    fp = Footprint("box", (0.06, 0.06), 0.4, half_x_m=0.03, half_y_m=0.02)
    grid = points_in_footprint(fp, cells[None, :], cells[:, None])
    assert grid.shape == (60, 60)
    np.testing.assert_array_equal(grid, footprint_mask(fp, cells, cells))
    xx, yy = np.meshgrid(cells, cells)
    np.testing.assert_array_equal(points_in_footprint(fp, xx.ravel(), yy.ravel()), grid.ravel())


# --- contact model, eqs. (3) and (6) --------------------------------------------------------


@pytest.mark.parametrize("mu, sigma", [(1.0, 0.8), (0.3, 0.2), (2.0, 0.1), (0.0, 3.0), (-1.0, 0.5)])
def test_effect_probability_is_monotone_and_in_unit_interval(mu, sigma):
    """P(effect | f') lies in [0, 1], never falls with force, is 0 without force and 1/2 at exp(-mu)."""
    model = ContactModel(mu=mu, sigma=sigma, f_max_n=30.0, f_norm_n=25.0)
    f_prime = np.linspace(-1.0, 3.0, 2001)
    p = model.effect_probability(f_prime)
    assert p.shape == f_prime.shape
    assert np.all((p >= 0.0) & (p <= 1.0))
    assert np.all(np.diff(p) >= 0.0)
    assert np.all(p[f_prime <= 0.0] == 0.0)
    assert model.effect_probability(np.array([np.exp(-mu)]))[0] == pytest.approx(0.5)


def test_effect_probability_follows_fig6_reading():
    """A steep, narrow model acts even at low force; a flat, wide one may fail even at nominal force."""
    steep = ContactModel(mu=1.5, sigma=0.2, f_max_n=25.0, f_norm_n=25.0)  # window wiper on water
    flat = ContactModel(mu=0.5, sigma=2.5, f_max_n=25.0, f_norm_n=25.0)  # broom on fine sand
    low, nominal = steep.effect_probability(np.array([0.4, 1.0]))
    assert low > 0.9 and nominal > 0.99
    assert flat.effect_probability(np.array([1.0]))[0] < 0.6
    sponge = PAPER_SPONGE.effect_probability(np.array([0.2, 0.5, 1.0]))
    np.testing.assert_allclose(sponge, [0.223, 0.649, 0.894], atol=1e-3)


def test_normalized_force_saturates_eq3():
    """Eq. (3): f' = min(f_max, f) / f_norm."""
    model = ContactModel(mu=1.0, sigma=0.8, f_max_n=30.0, f_norm_n=25.0)
    np.testing.assert_allclose(model.normalized_force(np.array([0.0, 12.5, 25.0, 40.0])), [0.0, 0.5, 1.0, 1.2])


def test_contact_model_round_trips_and_rejects_bad_values():
    """to_dict/from_dict round-trip; bad or unknown parameters raise ValueError naming them."""
    assert ContactModel.from_dict(PAPER_SPONGE.to_dict()) == PAPER_SPONGE
    with pytest.raises(ValueError, match="sigma"):
        ContactModel(mu=1.0, sigma=0.0, f_max_n=25.0, f_norm_n=25.0)
    with pytest.raises(ValueError, match="f_max_n"):
        ContactModel(mu=1.0, sigma=0.5, f_max_n=10.0, f_norm_n=25.0)
    with pytest.raises(ValueError, match="mu"):
        ContactModel(mu=float("nan"), sigma=0.5, f_max_n=25.0, f_norm_n=25.0)
    with pytest.raises(ValueError, match="colour"):
        ContactModel.from_dict({**PAPER_SPONGE.to_dict(), "colour": 1})
    with pytest.raises(ValueError, match="missing"):
        ContactModel.from_dict({"mu": 1.0})


# --- surface plane, eqs. (4)-(5), and labels --------------------------------------------------


def test_ransac_recovers_known_plane_with_30_percent_outliers():
    """RANSAC (eq. 5) recovers z = a x + b y + c from points with 30 % gross outliers."""
    rng = np.random.default_rng(1)
    a, b, c = 0.05, -0.03, TABLE_Z
    xy = rng.uniform(-0.2, 0.2, (1000, 2))
    z = a * xy[:, 0] + b * xy[:, 1] + c + rng.normal(0.0, 0.0005, 1000)
    outliers = rng.choice(1000, 300, replace=False)
    z[outliers] += rng.uniform(0.03, 0.15, 300) * rng.choice([-1.0, 1.0], 300)
    plane = fit_plane(np.column_stack([xy, z]), 0.005, seed=0)
    assert plane is not None
    np.testing.assert_allclose(plane, (a, b, c), atol=1e-3)
    labelled_in = plane.distance_m(np.column_stack([xy, z])) <= 0.005
    assert not labelled_in[outliers].any()


def test_plane_through_estimate_effect_labels_outliers_rejected():
    """Through the estimator, the plane is found despite 30 % lifted high-force samples, which are REJECTED."""
    rng = np.random.default_rng(2)
    xy = _wipe_path(1000)
    z = np.full(1000, TABLE_Z) + rng.normal(0.0, 0.0005, 1000)
    lifted = rng.choice(1000, 300, replace=False)
    z[lifted] += rng.uniform(0.03, 0.1, 300)
    estimate = estimate_effect(_record(xy, z), _particles(), BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    np.testing.assert_allclose(estimate.plane, (0.0, 0.0, TABLE_Z), atol=1e-3)
    assert np.all(estimate.labels[lifted] == SampleLabel.REJECTED)
    on_table = np.setdiff1d(np.arange(1000), lifted)
    assert np.all(estimate.labels[on_table] == SampleLabel.CONTACT)


def test_pushed_lifted_high_force_samples_are_rejected_and_have_no_effect():
    """A human push (TCP lifted 4 cm, saturated force) is REJECTED and absorbs nothing under it (Sec. V)."""
    x = np.linspace(0.2, 0.4, 480)
    xy = np.column_stack([x, np.zeros_like(x)])
    z = np.full(480, TABLE_Z)
    pushed = (x > 0.25) & (x < 0.35)  # longer than the 90 mm box
    z[pushed] += 0.04
    estimate = estimate_effect(_record(xy, z), _particles(), FOOTPRINTS["box_level"], Task.ABSORB, SURE, np.random.default_rng(0))
    assert np.all(estimate.labels[pushed] == SampleLabel.REJECTED)
    assert np.all(estimate.labels[~pushed] == SampleLabel.CONTACT)
    # Particles that only the pushed samples' footprints covered stay.
    particles = _particles()
    only_pushed = _union(particles.positions, xy[pushed], FOOTPRINTS["box_level"]) & ~_union(particles.positions, xy[~pushed], FOOTPRINTS["box_level"])
    assert only_pushed.sum() > 10
    assert estimate.particles.active[only_pushed].all()


def test_labels_contact_needs_force_and_plane():
    """On the plane with force: CONTACT; on the plane without force, or off it without force: NO_CONTACT."""
    xy = _wipe_path(300)
    force = np.full(300, 25.0)
    z = np.full(300, TABLE_Z)
    force[100:150] = 1.0  # hovering on the surface, hardly touching
    z[200:250] += 0.05  # lifted, no force
    force[200:250] = 0.0
    estimate = estimate_effect(_record(xy, z, force), _particles(), BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    assert np.all(estimate.labels[100:150] == SampleLabel.NO_CONTACT)
    assert np.all(estimate.labels[200:250] == SampleLabel.NO_CONTACT)
    assert np.all(estimate.labels[:100] == SampleLabel.CONTACT)


def test_compliant_tool_pressed_below_the_plane_is_in_contact():
    """A TCP sunk below the surface under a higher force is CONTACT; one lifted above it is REJECTED."""
    xy = _wipe_path(300)
    force = np.full(300, 25.0)
    z = np.full(300, TABLE_Z)
    z[100:150] -= 0.04  # a soft tool compressed 4 cm by 80 N
    force[100:150] = 80.0
    z[200:250] += 0.04  # lifted by a push that reads as 80 N
    force[200:250] = 80.0
    estimate = estimate_effect(_record(xy, z, force), _particles(), BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    assert np.all(estimate.labels[100:150] == SampleLabel.CONTACT)
    assert np.all(estimate.labels[200:250] == SampleLabel.REJECTED)


def test_inclined_surface_uses_force_along_its_normal():
    """On a 20 degree incline, a 25 N push along the surface normal is nominal contact (f' = 1)."""
    slope = np.tan(np.radians(20.0))
    xy = _wipe_path(400)
    z = TABLE_Z + slope * (xy[:, 0] - 0.3)
    normal = np.array([-slope, 0.0, 1.0]) / np.hypot(slope, 1.0)
    force = np.tile(-25.0 * normal, (400, 1))
    record = HapticRecord(np.arange(400) / 60.0, np.column_stack([xy, z]), force)
    estimate = estimate_effect(record, _particles(), BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    np.testing.assert_allclose(estimate.plane, (slope, 0.0, TABLE_Z - 0.3 * slope), atol=1e-6)
    np.testing.assert_allclose(estimate.f_prime, 1.0)
    assert np.all(estimate.labels == SampleLabel.CONTACT)


def test_fewer_than_three_high_confidence_samples_give_no_plane_and_no_change():
    """With only 2 samples in the eq. (4) band there is no plane: nothing is CONTACT and nothing changes."""
    xy = _wipe_path(300)
    force = np.full(300, 15.0)  # f' = 0.6, outside 0.9..1.0
    force[[10, 20]] = 24.0
    force[200:] = 0.0
    particles = _particles()
    estimate = estimate_effect(_record(xy, TABLE_Z, force), particles, BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    assert estimate.plane is None
    assert set(np.unique(estimate.labels)) <= {SampleLabel.NO_CONTACT, SampleLabel.REJECTED}
    assert np.all(estimate.labels[:200] == SampleLabel.REJECTED)
    assert estimate.effect_samples == 0
    np.testing.assert_array_equal(estimate.particles.positions, particles.positions)
    np.testing.assert_array_equal(estimate.particles.active, particles.active)


def test_path_without_contact_changes_nothing():
    """A path in the air with no force: all NO_CONTACT, no plane, the particles as they were."""
    particles = _particles()
    for task in Task:
        estimate = estimate_effect(_record(_wipe_path(), TABLE_Z + 0.1, 0.0), particles, BOX, task, SURE, np.random.default_rng(0), surface_region=PATCH)
        assert estimate.plane is None
        assert np.all(estimate.labels == SampleLabel.NO_CONTACT)
        np.testing.assert_array_equal(estimate.particles.positions, particles.positions)
        np.testing.assert_array_equal(estimate.particles.active, particles.active)
        assert estimate.remaining_fraction == 1.0


# --- invalid telemetry ----------------------------------------------------------------------


def test_nan_inf_and_missing_samples_are_rejected_and_counted():
    """NaN/inf rows and rows missing from one array are INVALID, counted, and never reach the result."""
    xy = _wipe_path(400)
    record = _record(xy)
    tcp, force, t = record.tcp_m.copy(), record.force_n.copy(), record.t_s.copy()
    tcp[5, 0] = np.nan
    tcp[17, 2] = np.inf
    force[33, 1] = np.nan
    force[34, 2] = -np.inf
    t[50] = np.nan
    damaged = HapticRecord.from_arrays({"t_s": t, "tcp_m": tcp, "force_n": force[:-6], "amplitude": np.ones(400)})
    assert len(damaged) == 400
    estimate = estimate_effect(damaged, _particles(), BOX, Task.COLLECT, PAPER_SPONGE, np.random.default_rng(0))
    bad = np.r_[5, 17, 33, 34, 50, np.arange(394, 400)]
    assert estimate.invalid_samples == len(bad)
    assert np.all(estimate.labels[bad] == SampleLabel.INVALID)
    assert np.count_nonzero(estimate.labels == SampleLabel.INVALID) == len(bad)
    assert np.isfinite(estimate.f_prime).all()
    assert np.isfinite(estimate.particles.positions).all()
    assert estimate.plane is not None and np.isfinite(estimate.plane).all()
    assert not estimate.acted[bad].any()


def test_record_from_telemetry_dict_and_its_errors():
    """from_arrays reads t_s/tcp_m/force_n and ignores extras; a missing key or bad shape raises ValueError."""
    arrays = {"t_s": np.arange(3.0), "tcp_m": np.zeros((3, 3)), "force_n": np.zeros((3, 3)), "period": np.zeros(3, int)}
    record = HapticRecord.from_arrays(arrays)
    assert len(record) == 3 and record.valid.all()
    assert not record.tcp_m.flags.writeable
    with pytest.raises(ValueError, match="force_n"):
        HapticRecord.from_arrays({"t_s": np.arange(3.0), "tcp_m": np.zeros((3, 3))})
    with pytest.raises(ValueError, match=r"tcp_m has shape \(3, 2\)"):
        HapticRecord(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 3)))
    empty = estimate_effect(HapticRecord([], [], []), _particles(), BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    assert empty.labels.shape == (0,) and empty.plane is None and empty.remaining_fraction == 1.0


# --- effects ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(FOOTPRINTS))
def test_absorb_deletes_exactly_the_particles_under_the_footprints(name):
    """Absorb with P = 1 deletes exactly the particles under some contact sample's footprint."""
    footprint = FOOTPRINTS[name]
    xy = _wipe_path(240)
    particles = _particles(n=4000)
    estimate = estimate_effect(_record(xy), particles, footprint, Task.ABSORB, SURE, np.random.default_rng(0))
    assert estimate.effect_samples == 240
    inside = _union(particles.positions, xy, footprint)
    assert 0 < inside.sum() < len(particles)
    np.testing.assert_array_equal(estimate.particles.active, ~inside)
    np.testing.assert_array_equal(estimate.particles.positions, particles.positions)
    assert estimate.remaining_fraction == pytest.approx(1.0 - inside.mean())


@pytest.mark.parametrize("name", sorted(FOOTPRINTS))
def test_absorbed_matches_the_union_oracle_on_random_centres(name):
    """The k-d tree / cell cover test equals footprint-by-footprint testing on scattered centres."""
    rng = np.random.default_rng(7)
    footprint = FOOTPRINTS[name]
    centres = rng.uniform(-0.1, 0.1, (25, 2))
    points = rng.uniform(-0.15, 0.15, (4000, 2))
    np.testing.assert_array_equal(absorbed(points, centres, footprint), _union(points, centres, footprint))


@pytest.mark.parametrize("name", sorted(FOOTPRINTS))
def test_exposure_counts_the_footprints_covering_each_particle(name):
    """Per-grain exposure equals the number of covering footprints, except within a cell of an edge."""
    rng = np.random.default_rng(3)
    footprint = FOOTPRINTS[name]
    centres = rng.uniform(-0.05, 0.05, (30, 2))
    points = rng.uniform(-0.12, 0.12, (3000, 2))
    counted = exposure(points, centres, np.ones(len(centres)), footprint)
    exact = np.zeros(len(points))
    near_edge = np.zeros(len(points), dtype=bool)
    for centre in centres:
        placed = Footprint(footprint.kind, tuple(centre), footprint.yaw_rad, footprint.half_x_m,
                           footprint.half_y_m, footprint.radius_m, footprint.inner_radius_m)
        exact += points_in_footprint(placed, points[:, 0], points[:, 1])
        for dx, dy in ((0.003, 0), (-0.003, 0), (0, 0.003), (0, -0.003)):
            near_edge |= points_in_footprint(placed, points[:, 0] + dx, points[:, 1] + dy) != points_in_footprint(
                placed, points[:, 0], points[:, 1])
    assert exact.max() > 3
    np.testing.assert_allclose(counted[~near_edge], exact[~near_edge], atol=1e-9)


def test_per_grain_absorb_with_certain_effect_deletes_the_covered_particles():
    """Per-grain absorb with P = 1 deletes the particles under the path, and none far from it."""
    xy = _wipe_path(240)
    particles = _particles(n=4000)
    estimate = estimate_effect(_record(xy), particles, BOX, Task.ABSORB, SURE, np.random.default_rng(0), per_grain=True)
    inside = _union(particles.positions, xy, BOX)
    agree = np.mean(estimate.particles.active == ~inside)
    assert agree > 0.98  # up to the 2 mm cells along the footprints' edges
    far = ~_union(particles.positions, xy, Footprint("box", (0.0, 0.0), 0.3, half_x_m=0.05, half_y_m=0.035))
    assert estimate.particles.active[far].all()


def test_per_grain_absorb_expectation_matches_per_sample():
    """Per grain and per sample remove the same share on average (same P), per grain with less spread."""
    xy = _wipe_path(300)
    model = ContactModel(mu=-1.0, sigma=0.8, f_max_n=25.0, f_norm_n=25.0)
    shares = {False: [], True: []}
    for seed in range(12):
        for grain in (False, True):
            estimate = estimate_effect(_record(xy), _particles(n=3000), BOX, Task.ABSORB, model,
                                       np.random.default_rng(seed), per_grain=grain)
            shares[grain].append(estimate.remaining_fraction)
    assert np.mean(shares[True]) == pytest.approx(np.mean(shares[False]), abs=0.05)
    assert np.std(shares[True]) < np.std(shares[False])


def test_absorb_keeps_already_inactive_particles_inactive():
    """Particles inactive before the motion stay inactive; active ones outside the path stay active."""
    particles = _particles()
    active = particles.active.copy()
    active[::3] = False
    before = ParticleSet(particles.positions, active)
    estimate = estimate_effect(_record(_wipe_path(60)), before, BOX, Task.ABSORB, SURE, np.random.default_rng(0))
    assert not estimate.particles.active[::3].any()
    assert estimate.particles.n_active <= before.n_active


@pytest.mark.parametrize("name", sorted(FOOTPRINTS))
def test_collect_conserves_particles(name):
    """Collect keeps every particle active and moves only particles the tool reached."""
    particles = _particles()
    xy = _wipe_path(400)
    estimate = estimate_effect(_record(xy), particles, FOOTPRINTS[name], Task.COLLECT, SURE, np.random.default_rng(0))
    assert len(estimate.particles) == len(particles)
    assert estimate.particles.active.all()
    assert estimate.remaining_fraction == 1.0
    moved = np.any(estimate.particles.positions != particles.positions, axis=1)
    assert moved.any()
    assert not moved[~_union(particles.positions, xy, FOOTPRINTS[name])].any()


@pytest.mark.parametrize("name", ["box_level", "disk", "annulus"])
@pytest.mark.parametrize("region", [None, (0.23, -0.08, 0.37, 0.08)])
def test_push_equals_the_naive_sequential_reference(name, region):
    """Collect and skim equal the every-sample-every-particle loop (bit for bit at zero yaw)."""
    rng = np.random.default_rng(3)
    xy = _wipe_path(300)
    directions = np.gradient(xy, axis=0)
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    positions = rng.uniform(0.2, 0.4, (2000, 2)) - [0.0, 0.3]
    active = rng.random(2000) > 0.1
    got = push(positions, active, xy, directions, FOOTPRINTS[name], region)
    want = _naive_push(positions, active, xy, directions, FOOTPRINTS[name], region)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("region", [None, (0.23, -0.08, 0.37, 0.08)])
def test_push_with_a_yawed_box_equals_the_naive_reference_up_to_rounding(region):
    """A yawed box is pushed in its own frame; the result equals the world-frame loop to rounding."""
    rng = np.random.default_rng(4)
    xy = _wipe_path(300)
    directions = np.gradient(xy, axis=0)
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    positions = rng.uniform(0.2, 0.4, (2000, 2)) - [0.0, 0.3]
    active = np.ones(2000, dtype=bool)
    got = push(positions, active, xy, directions, BOX, region)
    want = _naive_push(positions, active, xy, directions, BOX, region)
    assert np.any(got[0] != positions)
    np.testing.assert_allclose(got[0], want[0], rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(got[1], want[1])


def test_collect_gathers_particles_at_the_leading_edge():
    """A straight stroke along the yawed box's x axis leaves the swept band empty and piles it at the front."""
    yaw = BOX.yaw_rad
    axis = np.array([np.cos(yaw), np.sin(yaw)])
    s = np.linspace(0.0, 0.12, 241)  # 0.5 mm steps
    xy = np.array([0.26, -0.02]) + s[:, None] * axis
    particles = _particles(n=4000)
    estimate = estimate_effect(_record(xy), particles, BOX, Task.COLLECT, SURE, np.random.default_rng(0))
    offset = particles.positions - xy[0]
    along, across = offset @ axis, offset @ np.array([-axis[1], axis[0]])
    band = (np.abs(across) <= BOX.half_y_m) & (along >= -BOX.half_x_m) & (along <= s[-1] + BOX.half_x_m)
    final = estimate.particles.positions[band] - xy[0]
    front = s[-1] + BOX.half_x_m
    np.testing.assert_allclose(final @ axis, front, atol=1e-9)
    # Nothing of the band is left behind the final front edge.
    after = estimate.particles.positions - xy[0]
    swept = (np.abs(after @ np.array([-axis[1], axis[0]])) < BOX.half_y_m - 1e-9) & (after @ axis < front - 1e-9) & (after @ axis > -BOX.half_x_m)
    assert not swept.any()


def test_skim_drops_particles_pushed_off_the_surface():
    """Skim deactivates the particles pushed beyond the surface region, and only those."""
    surface = (0.2, -0.1, 0.33, 0.1)
    x = np.linspace(0.24, 0.36, 241)
    xy = np.column_stack([x, np.zeros_like(x)])
    particles = _particles(n=4000)
    level = FOOTPRINTS["box_level"]
    estimate = estimate_effect(_record(xy), particles, level, Task.SKIM, SURE, np.random.default_rng(0), surface_region=surface)
    band = _union(particles.positions, xy, level)
    dropped = ~estimate.particles.active
    assert dropped.sum() > 100
    assert dropped[band].all()  # the whole band was pushed past x = 0.33
    assert not dropped[~band].any()
    assert estimate.remaining_fraction == pytest.approx(1.0 - dropped.mean())
    with pytest.raises(ValueError, match="surface_region"):
        estimate_effect(_record(xy), particles, level, Task.SKIM, SURE, np.random.default_rng(0))


def test_estimate_does_not_change_its_inputs():
    """The input particle set and record are left untouched (read-only arrays)."""
    particles = _particles()
    positions, active = particles.positions.copy(), particles.active.copy()
    record = _record(_wipe_path())
    estimate_effect(record, particles, BOX, Task.COLLECT, SURE, np.random.default_rng(0))
    np.testing.assert_array_equal(particles.positions, positions)
    np.testing.assert_array_equal(particles.active, active)
    with pytest.raises(ValueError):
        particles.positions[0, 0] = 1.0


# --- randomness ------------------------------------------------------------------------------


@pytest.mark.parametrize("task", list(Task))
def test_same_seed_same_result(task):
    """Equal seeds give equal estimates; another seed draws other acting samples."""
    record = _record(_wipe_path(), force_n=np.random.default_rng(4).uniform(8.0, 26.0, 600))
    run = lambda seed: estimate_effect(record, _particles(), BOX, task, PAPER_SPONGE, np.random.default_rng(seed), surface_region=PATCH)  # noqa: E731
    first, second, other = run(11), run(11), run(12)
    np.testing.assert_array_equal(first.labels, second.labels)
    np.testing.assert_array_equal(first.acted, second.acted)
    np.testing.assert_array_equal(first.particles.positions, second.particles.positions)
    np.testing.assert_array_equal(first.particles.active, second.particles.active)
    assert first.plane == second.plane
    assert not np.array_equal(first.acted, other.acted)


def test_share_of_acting_samples_follows_effect_probability():
    """At constant f' = 0.5 the share of contact samples that act is P(0.5) of the model."""
    n = 4000
    force = np.full(n, 12.5)
    force[:200] = 24.0  # enough high-confidence samples for the plane
    estimate = estimate_effect(_record(_wipe_path(n), TABLE_Z, force), _particles(n=100), BOX, Task.ABSORB, PAPER_SPONGE, np.random.default_rng(5))
    share = estimate.acted[200:].mean()
    expected = PAPER_SPONGE.effect_probability(np.array([0.5]))[0]
    assert share == pytest.approx(expected, abs=0.03)


# --- particles and recovery ------------------------------------------------------------------


def test_particle_constructors_and_fractions():
    """uniform_box and uniform_ellipse place particles inside their shapes; fractions add up."""
    rng = np.random.default_rng(0)
    box = ParticleSet.uniform_box(rng, 5000, PATCH)
    assert box.inside(PATCH).all() and box.remaining_fraction() == 1.0
    ellipse = ParticleSet.uniform_ellipse(rng, 5000, (0.3, 0.0), (0.1, 0.05))
    u = (ellipse.positions - [0.3, 0.0]) / [0.1, 0.05]
    assert np.all(np.hypot(u[:, 0], u[:, 1]) <= 1.0)
    half = (0.2, -0.1, 0.3, 0.1)
    assert box.fraction_inside(half) + box.fraction_outside(half) == pytest.approx(1.0)
    assert box.fraction_inside(half) == pytest.approx(0.5, abs=0.03)
    assert ParticleSet(np.empty((0, 2)), np.empty(0, bool)).remaining_fraction() == 0.0


def test_kde_waypoints_land_on_synthetic_clusters():
    """Waypoints sit on the cluster centres, most populated first, and noise makes no waypoint."""
    rng = np.random.default_rng(0)
    centres = np.array([[0.24, 0.05], [0.36, -0.05], [0.33, 0.07]])  # >= 4 bandwidths apart
    sizes = [2500, 1500, 800]
    clusters = [rng.normal(c, 0.006, (n, 2)) for c, n in zip(centres, sizes)]
    noise = rng.uniform([0.2, -0.1], [0.4, 0.1], (400, 2))
    positions = np.vstack(clusters + [noise])
    waypoints = recovery_waypoints(ParticleSet(positions, np.ones(len(positions), bool)))
    assert waypoints.shape == (3, 2)
    np.testing.assert_allclose(waypoints, centres, atol=0.004)


def test_kde_waypoints_skip_done_particles():
    """Inactive particles and, for collect, those in the goal region make no waypoint; nothing left: none."""
    rng = np.random.default_rng(1)
    positions = np.vstack([rng.normal([0.25, 0.0], 0.005, (500, 2)), rng.normal([0.35, 0.0], 0.005, (500, 2))])
    everything = ParticleSet(positions, np.ones(1000, bool))
    goal = (0.3, -0.1, 0.4, 0.1)
    np.testing.assert_allclose(recovery_waypoints(everything, goal=goal), [[0.25, 0.0]], atol=0.003)
    half_done = ParticleSet(positions, np.arange(1000) >= 500)
    np.testing.assert_allclose(recovery_waypoints(half_done), [[0.35, 0.0]], atol=0.003)
    assert recovery_waypoints(ParticleSet(positions, np.zeros(1000, bool))).shape == (0, 2)
    assert len(recovery_waypoints(everything, n_max=1)) == 1


def _imports(path: Path) -> set[str]:
    """Modules a source file imports (absolute names)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_package_does_not_import_pybullet():
    """Nothing that bootstrap.haptic imports, directly or through its packages, imports pybullet."""
    root = Path(__file__).resolve().parent.parent

    def source(module: str) -> Path:
        base = root.joinpath(*module.split("."))
        return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")

    assert "pybullet" in _imports(source("bootstrap.sim.bullet"))  # the scan sees a real import
    haptic = root / "bootstrap" / "haptic"
    pending = ["bootstrap.haptic"] + [f"bootstrap.haptic.{p.stem}" for p in haptic.glob("*.py") if p.stem != "__init__"]
    seen: set[str] = set()
    while pending:
        module = pending.pop()
        if module in seen:
            continue
        seen.add(module)
        imported = _imports(source(module))
        assert not any(name.split(".")[0] == "pybullet" for name in imported), f"{module} imports pybullet"
        parts = module.split(".")
        pending += [".".join(parts[:i]) for i in range(1, len(parts))]
        pending += [name for name in imported if name.split(".")[0] == "bootstrap"]
    assert {"bootstrap.geometry", "bootstrap.haptic.effects"} <= seen
