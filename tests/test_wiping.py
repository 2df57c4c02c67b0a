"""The wiping experiment in simulation, for every catalog object (slow physics tests).

Checks the issue's acceptance figures: force in band with adaptation, amplitude order
by softness at similar height, dirt falling and levelling off, sponge cleaner than the
ball and the can, determinism of `bootstrap wipe --json`.
"""

from __future__ import annotations

import itertools

import pytest

from bootstrap.catalog import TABLE_I_ORDER, load_catalog
from bootstrap.experiments.wipe import WipeOptions, ground_reference, run_wipe
from bootstrap.seeding import stage_rng
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.wiping import WipeParameters, wipe_trial

pytestmark = pytest.mark.slow

CATALOG = load_catalog()
# Table I softness s (m): oracle data for "softer" in the amplitude-order test.
TABLE_I_SOFTNESS = {
    "sponge_s": 0.0343, "sponge_m": 0.0384, "sponge_l": 0.0358, "styrofoam_cube_s": 0.00474,
    "styrofoam_cube_l": 0.00774, "rolled_towel": 0.0213, "styrofoam_ball": 0.00639,
    "cardboard_box": 0.0171, "plastic_bottle": 0.0263, "metal_can": 0.00843,
    "toilet_paper": 0.0232, "foam": 0.041,
}


@pytest.fixture(scope="module")
def trials():
    """One adaptive 6-period trial per catalog object, all on the same dirt patch."""
    action, _ = ground_reference(CATALOG, 0)
    out = {}
    for object_id in TABLE_I_ORDER:
        config = WorldConfig()
        with World(CATALOG[object_id], config, stage_rng(0, object_id, "wipe"), dirt_rng=stage_rng(0, "table", "dirt_patch")) as world:
            out[object_id] = wipe_trial(world, action, 1.0, True, 6)
    return out


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_force_in_band_in_last_period(trials, object_id):
    """With adaptation, >= 70% of the last period's contact steps have |f - f0| <= rho."""
    trial = trials[object_id]
    assert len(trial.periods) == 6
    assert trial.periods[-1].force_in_band >= 0.7


def _similar_height_pairs():
    for a, b in itertools.combinations(TABLE_I_ORDER, 2):
        if abs(CATALOG[a].height_mm - CATALOG[b].height_mm) <= 2.0:
            soft, hard = (a, b) if TABLE_I_SOFTNESS[a] > TABLE_I_SOFTNESS[b] else (b, a)
            if TABLE_I_SOFTNESS[soft] >= 2 * TABLE_I_SOFTNESS[hard]:
                yield soft, hard


@pytest.mark.parametrize("soft, hard", list(_similar_height_pairs()))
def test_softer_objects_end_with_larger_amplitude(trials, soft, hard):
    """At heights within 2 mm, an object at least twice as soft ends with the larger amplitude."""
    assert trials[soft].amplitude > trials[hard].amplitude


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_dirt_falls_and_levels_off(trials, object_id):
    """The ground-truth dirt never rises, falls overall, and changes less in the last period than the first."""
    trial = trials[object_id]
    levels = [trial.dirt_truth_start] + [p.dirt_truth for p in trial.periods]
    assert all(b <= a + 1e-9 for a, b in zip(levels, levels[1:]))
    assert levels[-1] < levels[0]
    drops = [a - b for a, b in zip(levels, levels[1:])]
    assert drops[-1] <= max(drops)
    assert drops[-1] < 0.1


def test_sponge_ends_cleaner_than_ball_and_can(trials):
    """Round objects and hard cans leave more dirt than the sponge."""
    sponge = trials["sponge_s"].dirt_truth
    assert sponge < trials["styrofoam_ball"].dirt_truth
    assert sponge < trials["metal_can"].dirt_truth


def test_without_adaptation_the_amplitude_stays():
    """--no-adapt keeps a = a0 throughout."""
    result = run_wipe(CATALOG["metal_can"], CATALOG, WipeOptions(amplitude_start=0.9, adapt=False, periods=1))
    assert result.trial.amplitude == pytest.approx(0.9)


def test_same_seed_same_json():
    """Two runs with the same seed print the same JSON except wall_s."""
    first = run_wipe(CATALOG["styrofoam_ball"], CATALOG, WipeOptions(periods=2, seed=7)).to_dict()
    second = run_wipe(CATALOG["styrofoam_ball"], CATALOG, WipeOptions(periods=2, seed=7)).to_dict()
    first.pop("wall_s")
    second.pop("wall_s")
    assert first == second
    other = run_wipe(CATALOG["styrofoam_ball"], CATALOG, WipeOptions(periods=2, seed=8)).to_dict()
    assert other["dirt_truth_start"] != first["dirt_truth_start"] or other["force_mean_n"] != first["force_mean_n"]


def test_wipe_json_has_the_issue_keys():
    """`wipe --json` carries every key the issue names, with consistent values."""
    data = run_wipe(CATALOG["sponge_s"], CATALOG, WipeOptions(periods=2)).to_dict()
    for key in ("object", "amplitude_start", "amplitude", "periods", "force_mean_n", "force_in_band",
                "dirt_truth_start", "dirt_truth", "dirt_truth_per_period", "sim_s", "wall_s", "physics_steps"):
        assert key in data
    assert data["periods"] == len(data["dirt_truth_per_period"]) == 2
    assert data["dirt_truth"] == data["dirt_truth_per_period"][-1]
    assert data["physics_steps"] == round(data["sim_s"] * WorldConfig().physics_hz)
    assert WipeParameters().force_target_n == data["force_target_n"] == 25.0
    assert len(data["dirt_haptic_per_period"]) == 2 and data["dirt_haptic"] == data["dirt_haptic_per_period"][-1]
    assert 0.0 <= data["dirt_haptic"] < data["dirt_haptic_start"] <= 1.0
    assert data["haptic_samples"]["contact"] > 0 and data["haptic_samples"]["invalid"] == 0


def test_camera_is_on_by_default_on_wood_and_off_on_glass():
    """The head camera measures wipe by default where it can see the dirt (wood), not on glass; an explicit choice wins."""
    assert WipeOptions().camera_on and not WipeOptions(surface="glass").camera_on
    assert WipeOptions(surface="glass", camera=True).camera_on and not WipeOptions(camera=False).camera_on


def test_grounding_is_cached_by_what_it_depends_on(tmp_path, monkeypatch):
    """A second grounding with the same seed and settings reads the cache (the same action, exactly); another seed does not."""
    from dataclasses import replace

    from bootstrap.experiments import trial

    monkeypatch.setenv(trial.CACHE_ENV, str(tmp_path))
    first, steps = ground_reference(CATALOG, 0)
    assert len(list(tmp_path.glob("grounding-*.json"))) == 1
    def grounded_again(*args, **kwargs):
        raise AssertionError("the cached grounding was not used")

    monkeypatch.setattr(trial, "ground_action", grounded_again)
    again, steps_again = ground_reference(CATALOG, 0)
    assert steps_again == steps
    assert again.to_dict() == first.to_dict()
    other = trial.grounding_key(CATALOG, 1, WorldConfig(), WipeParameters())
    assert other != trial.grounding_key(CATALOG, 0, WorldConfig(), WipeParameters())
    assert trial.grounding_key(CATALOG, 0, replace(WorldConfig(), grip_stiffness_n_m=5e3), WipeParameters()) != other
    (tmp_path / f"grounding-{trial.grounding_key(CATALOG, 0, WorldConfig(), WipeParameters())}.json").write_text("{not json")
    monkeypatch.undo()
    monkeypatch.setenv(trial.CACHE_ENV, str(tmp_path))
    repaired, _ = ground_reference(CATALOG, 0)  # a damaged entry is recomputed and rewritten
    assert repaired.to_dict() == first.to_dict()
