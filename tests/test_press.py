"""The press probe (issue 11): the force-depth line fit, and the probe on the simulated table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bootstrap.catalog import load_catalog
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.press import press_probe
from bootstrap.skills.press_record import PressSettings, fit_press

CATALOG = load_catalog()
EXAMPLES = load_catalog(Path(__file__).resolve().parent.parent / "examples" / "objects")


def test_fit_press_recovers_a_known_line():
    """F = k (z0 - z) with noise: the fit gives k within 1 % and z0 within 0.1 mm."""
    rng = np.random.default_rng(3)
    z = np.linspace(0.800, 0.780, 200)
    force = 900.0 * (0.8012 - z) + rng.normal(0.0, 0.3, z.size)
    stiffness, zero = fit_press(z, force)
    assert stiffness == pytest.approx(900.0, rel=0.01)
    assert zero == pytest.approx(0.8012, abs=1e-4)


@pytest.mark.parametrize("z, force", [([0.8], [10.0]), ([0.8, 0.79], [10.0]), ([0.80, 0.79], [20.0, 10.0])])
def test_fit_press_refuses_what_is_not_a_press(z, force):
    """One sample, mismatched lengths, or a force falling with depth: ValueError."""
    with pytest.raises(ValueError, match="fit_press"):
        fit_press(np.array(z), np.array(force))


@pytest.mark.slow
@pytest.mark.parametrize(
    "spec", [CATALOG["sponge_s"], CATALOG["styrofoam_cube_s"], CATALOG["styrofoam_ball"], EXAMPLES["glass_jar"]],
    ids=lambda spec: spec.id,
)
def test_press_stiffness_is_the_simulated_contact_stiffness(spec):
    """The probe measures the simulator's contact stiffness (object and grasp in series) within 10 %, and 25 N / k as the depth within 0.5 mm."""
    config = WorldConfig()
    with World(spec, config, np.random.default_rng(0)) as world:
        result, trace = press_probe(world, config.table_top_z_m)
        ideal = world.compliance.stiffness_n_m
    assert result.stiffness_n_per_m == pytest.approx(ideal, rel=0.10)
    assert result.depth_at_25n_mm == pytest.approx(25.0 / result.stiffness_n_per_m * 1000.0, abs=0.5)
    assert trace["force_n"][-1] >= PressSettings().stop_force_n and len(trace["tcp_z_m"]) == len(trace["force_n"])


@pytest.mark.slow
def test_press_ranks_softer_objects_lower():
    """The towel (E = 1.4e4 Pa, tall) presses softer than the cardboard box, which presses softer than glass."""
    config = WorldConfig()
    stiffness = {}
    for spec in (CATALOG["rolled_towel"], CATALOG["cardboard_box"], EXAMPLES["glass_jar"]):
        with World(spec, config, np.random.default_rng(1)) as world:
            stiffness[spec.id] = press_probe(world, config.table_top_z_m)[0].stiffness_n_per_m
    assert stiffness["rolled_towel"] < stiffness["cardboard_box"] < stiffness["glass_jar"]
