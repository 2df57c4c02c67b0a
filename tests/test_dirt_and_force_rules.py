"""Pure numerics of the world and the wiping skill: dirt removal, compliance, eq. (5)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bootstrap.catalog import ObjectSpec
from bootstrap.sim.compliance import contact_compliance, object_stiffness
from bootstrap.dirt.field import DirtField, DirtParameters, removal_factor
from bootstrap.geometry import Footprint, footprint_mask
from bootstrap.skills.force_adaptation import amplitude_update, fraction_in_band, steps_to_band, surface_velocity


def _spec(shape: str, size_mm: list[float], youngs_modulus_pa: float, poisson_ratio: float) -> ObjectSpec:
    return ObjectSpec("test", "test", shape, tuple(map(float, size_mm)), 0.05, youngs_modulus_pa, poisson_ratio, 0.5, 0.5, Path("test.toml"))


def _field(seed: int = 0) -> DirtField:
    return DirtField((0.0, 0.0), (0.2, 0.2), np.random.default_rng(seed), (0.1, 0.1), (0.06, 0.05))


def test_footprint_mask_box_area_matches_geometry():
    """A 60 x 90 mm box footprint covers its area in 2 mm cells, rotated or not."""
    cells = (np.arange(100) + 0.5) * 0.002
    for yaw in (0.0, math.pi / 2, 0.3):
        fp = Footprint("box", (0.1, 0.1), yaw, half_x_m=0.045, half_y_m=0.03)
        area = footprint_mask(fp, cells, cells).sum() * 0.002**2
        assert area == pytest.approx(fp.area_m2, rel=0.05)


def test_footprint_mask_annulus_excludes_hole():
    """An annulus footprint marks the ring and not the hole."""
    cells = (np.arange(100) + 0.5) * 0.002
    fp = Footprint("annulus", (0.1, 0.1), 0.0, radius_m=0.055, inner_radius_m=0.0225)
    mask = footprint_mask(fp, cells, cells)
    assert not mask[50, 50]
    assert mask.sum() * 0.002**2 == pytest.approx(fp.area_m2, rel=0.05)


def test_removal_grows_with_pressure_speed_and_efficacy():
    """The removal factor falls with pressure, speed and efficacy, and is 1 below the threshold."""
    params = DirtParameters()
    base = removal_factor(5000.0, 0.1, 0.01, 0.5, params)
    assert removal_factor(8000.0, 0.1, 0.01, 0.5, params) < base
    assert removal_factor(5000.0, 0.2, 0.01, 0.5, params) < base
    assert removal_factor(5000.0, 0.1, 0.01, 0.9, params) < base
    assert removal_factor(params.threshold_pressure_pa * 0.5, 0.1, 0.01, 0.9, params) == 1.0
    assert removal_factor(5000.0, 0.0, 0.01, 0.9, params) == 1.0


def test_wipe_only_touches_cells_under_the_footprint():
    """Wiping lowers the dirt under the footprint and leaves every other cell as it was."""
    field = _field()
    before = field.mass.copy()
    fp = Footprint("disk", (0.101, 0.101), 0.0, radius_m=0.0195)  # centred on a cell: no snapping
    field.wipe(fp, 25.0, 0.2, 0.05, 0.9)
    mask = footprint_mask(fp, field.cell_x, field.cell_y)
    assert np.all(field.mass[~mask] == before[~mask])
    dirty = mask & (before > 0)
    assert np.all(field.mass[dirty] < before[dirty])


def test_wipe_at_the_field_edge_clips_the_footprint():
    """A footprint hanging over the field's corner wipes exactly the cells of it inside the field; one off the field wipes nothing."""
    field = _field()
    field.mass[:] = 1.0
    fp = Footprint("box", (0.001, 0.199), 0.3, half_x_m=0.045, half_y_m=0.03)  # centred on the corner cell
    field.wipe(fp, 25.0, 0.2, 0.05, 0.9)
    inside = footprint_mask(fp, field.cell_x, field.cell_y)
    assert 0 < inside.sum() < footprint_mask(fp, np.arange(-60, 60) * 0.002 + 0.001, np.arange(-60, 60) * 0.002 + 0.199).sum()
    assert np.all(field.mass[inside] < 1.0)
    assert np.all(field.mass[~inside] == 1.0)
    before = field.mass.copy()
    far = Footprint("box", (5.0, 5.0), 0.0, half_x_m=0.045, half_y_m=0.03)
    field.wipe(far, 25.0, 0.2, 0.05, 0.9)
    assert np.array_equal(field.mass, before)


def test_dirt_level_is_share_of_visible_cells_in_the_box():
    """The dirt level starts below 1 (an irregular patch) and is 0 once the box is clean."""
    field = _field()
    start = field.dirt_level()
    assert 0.5 < start < 0.95
    field.mass[:] = 0.0
    assert field.dirt_level() == 0.0


def test_patch_is_seeded():
    """The same seed gives the same patch; another seed another one."""
    assert np.array_equal(_field(1).mass, _field(1).mass)
    assert not np.array_equal(_field(1).mass, _field(2).mass)


def test_column_stiffness_and_grip_in_series():
    """k = E A / h for a box; the grasp in series bounds the stiffness of hard objects."""
    sponge = _spec("box", [90, 60, 79], 3e4, 0.3)
    assert object_stiffness(sponge) == pytest.approx(3e4 * 0.09 * 0.06 / 0.079)
    steel = _spec("cylinder", [66, 86], 2e11, 0.3)
    compliance = contact_compliance(steel, 6e3, 3.0, 0.7)
    assert compliance.stiffness_n_m == pytest.approx(6e3, rel=1e-3)
    assert compliance.damping_n_s_m > 0


def test_column_never_compresses_more_than_its_strain_limit():
    """A laterally soft hollow object still compresses by at most 40 % of its height at 25 N."""
    bottle = _spec("cylinder", [65, 87], 6.7e3, 0.4)
    k = object_stiffness(bottle)
    assert 25.0 / k == pytest.approx(0.4 * 0.087)


def test_sphere_stiffness_is_hertz_slope_at_nominal_force():
    """The sphere's linearised stiffness is the Hertz slope where F = 25 N."""
    ball = _spec("sphere", [100], 1.6e5, 0.1)
    k = object_stiffness(ball)
    e_star = 1.6e5 / (1 - 0.01)
    hertz = lambda d: 4 / 3 * e_star * math.sqrt(0.05) * d**1.5  # noqa: E731
    depth = (3 * 25 / (4 * e_star * math.sqrt(0.05))) ** (2 / 3)
    assert hertz(depth) == pytest.approx(25.0)
    slope = (hertz(depth * 1.001) - hertz(depth * 0.999)) / (depth * 0.002)
    assert k == pytest.approx(slope, rel=1e-4)


@pytest.mark.parametrize(
    "force, z_dot, factor",
    [
        (30.0, -1.0, 0.99),  # too hard while pressing down: less amplitude
        (30.0, 1.0, 1.01),
        (20.0, -1.0, 1.01),  # too soft while pressing down: more amplitude
        (20.0, 1.0, 0.99),
        (26.0, -1.0, 1.0),  # in band: unchanged
        (24.0, 1.0, 1.0),
    ],
)
def test_amplitude_rule_eq5(force, z_dot, factor):
    """Eq. (5): b- or b+ = 2 - b- by the signs of the force error and z', unchanged in band."""
    assert amplitude_update(2.0, force, 25.0, 2.0, z_dot, 0.99) == pytest.approx(2.0 * factor)


def test_amplitude_rule_rejects_bad_factor():
    """b- outside (0, 1] is a programming error, not a silent no-op."""
    with pytest.raises(ValueError):
        amplitude_update(1.0, 30.0, 25.0, 2.0, -1.0, 1.5)


def test_surface_velocity_eq2_descends_in_free_air():
    """Eq. (2): no force moves the tool down at k_f f0; too much force moves it up."""
    assert surface_velocity(0.0, 25.0, 0.002) == pytest.approx(-0.05)
    assert surface_velocity(30.0, 25.0, 0.002) > 0


def test_fraction_in_band_counts_contact_samples_only():
    """Only in-contact samples count, and no contact gives 0."""
    force = np.array([25.0, 25.5, 40.0, 0.0])
    contact = np.array([True, True, True, False])
    assert fraction_in_band(force, contact, 25.0, 2.0) == pytest.approx(2 / 3)
    assert fraction_in_band(force, np.zeros(4, bool), 25.0, 2.0) == 0.0


def test_steps_to_band_counts_from_first_contact():
    """Steps to band count from the first contact to the start of a long enough in-band run."""
    force = np.array([0, 0, 40, 30, 26, 27, 25, 24, 25, 25], dtype=float)
    contact = force > 5
    assert steps_to_band(force, contact, 25.0, 2.5, 3) == 2
    assert steps_to_band(force, contact, 25.0, 2.5, 20) is None
    assert steps_to_band(np.zeros(5), np.zeros(5, bool), 25.0, 2.5, 2) is None
