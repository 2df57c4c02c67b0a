"""The grasp-pose model: its draws, the offset transform, the URDF and the world it moves, and the cycle's keys."""

from __future__ import annotations

import re
import types

import numpy as np
import pytest

from bootstrap.catalog import load_catalog
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.stages import CycleContext
from bootstrap.seeding import stage_seed
from bootstrap.sim.arm_model import ArmMount, arm_urdf
from bootstrap.sim.grasp import TRUNCATION_SD, GraspOffset, GraspPoseModel
from bootstrap.sim.world import World, WorldConfig
from conftest import press_tcp

CATALOG = load_catalog()


def test_draws_stay_within_their_truncation_and_spread_as_set():
    """Every component stays within 2 sd; the sample sd is that of a normal truncated at 2 sd (0.88 sd)."""
    model = GraspPoseModel(enabled=True)
    rng = np.random.default_rng(5)
    draws = np.array([[*model.draw(rng).to_dict().values()] for _ in range(2000)])
    scale = np.array([model.lateral_sd_mm] * 2 + [model.slip_sd_mm] + [model.tilt_sd_deg] * 2)
    assert np.all(np.abs(draws) <= TRUNCATION_SD * scale + 1e-12)
    assert draws.std(axis=0) == pytest.approx(0.880 * scale, rel=0.06)
    assert np.abs(draws.mean(axis=0)) == pytest.approx(np.zeros(5), abs=0.1)


def test_the_offset_turns_about_the_top_face_then_moves():
    """The transform keeps the top face's centre where the translation puts it and tilts the height axis."""
    offset = GraspOffset(2.0, -1.0, 1.5, 1.0, -0.5)
    matrix = offset.matrix(0.09)
    top = matrix @ np.array([0.0, 0.0, 0.09, 1.0])
    assert top[:3] == pytest.approx(np.array([0.0, 0.0, 0.09]) + np.array([2.0, -1.0, 1.5]) / 1000, abs=1e-12)
    axis = matrix[:3, 2]
    assert np.degrees(np.arccos(axis[2])) == pytest.approx(np.hypot(1.0, 0.5), abs=0.01)
    assert GraspOffset(0, 0, 0, 0, 0).matrix(0.09) == pytest.approx(np.eye(4))


def _origins(text: str, joint: str | None = None) -> list[str]:
    if joint is not None:
        return re.findall(rf'<joint name="{joint}".*?(<origin[^>]*/>)', text, re.S)
    link = re.search(r'<link name="held_object">(.*?)</link>', text, re.S).group(1)
    return re.findall(r"<origin[^>]*/>", link)


def test_the_urdf_moves_the_object_in_its_link_and_keeps_the_mount():
    """With an offset the held object's geometry and mass move; the mount joint (the TCP the robot believes) does not."""
    spec, mount = CATALOG["metal_can"], ArmMount(WorldConfig().shoulder_xyz_m)
    nominal = arm_urdf(spec, mount)
    assert arm_urdf(spec, mount, None) == nominal
    moved = arm_urdf(spec, mount, GraspOffset(3.0, 0.0, -2.0, 1.0, 0.0).matrix(spec.height_m))
    assert _origins(moved, "object_mount") == _origins(nominal, "object_mount")
    assert all(a != b for a, b in zip(_origins(moved), _origins(nominal)))


def _pressed(spec_id: str, grasp: GraspOffset | None, depth_m: float) -> tuple[np.ndarray, float, np.ndarray, float]:
    """TCP (as the robot reads it), true normal force, contact centre and contact stiffness after pressing depth_m."""
    config = WorldConfig(force_noise_n=0.0)
    with World(CATALOG[spec_id], config, np.random.default_rng(0), grasp=grasp) as world:
        press_tcp(world, depth_m)
        force, _ = world.table_contact()
        centre = world._contact_centre() if grasp is not None else world.tcp_position()
        return world.tcp_position(), force, centre, world.compliance.stiffness_n_m


def test_a_slip_changes_the_force_the_robot_cannot_see_in_its_tcp():
    """An object 2 mm higher in the hand presses about k x 2 mm less at the same command; the TCP reads the same."""
    tcp0, force0, centre0, k = _pressed("styrofoam_cube_s", None, 0.0067)
    tcp1, force1, centre1, _ = _pressed("styrofoam_cube_s", GraspOffset(4.0, 0.0, 2.0, 0.0, 0.0), 0.0067)
    assert tcp1 == pytest.approx(tcp0, abs=2e-4)
    assert force0 - force1 == pytest.approx(k * 0.002, rel=0.25)
    assert np.hypot(*(centre1 - centre0)[:2]) == pytest.approx(0.004, abs=3e-4)


def test_each_world_of_a_cycle_draws_its_own_grasp_from_its_stage_key():
    """The cycle's grasp is keyed by (object, iteration, stage): the same key repeats, other stages differ; off gives None."""
    log = types.SimpleNamespace(stage_seed=lambda o, i, s: stage_seed(7, o, i, s))
    on = CycleContext(log, CATALOG, ExperimentConfig(grasp=GraspPoseModel(enabled=True)))
    draws = {stage: on.grasp("foam", 3, stage) for stage in ("ground_action", "trial_main", "trial_execution", "trial_baseline")}
    assert on.grasp("foam", 3, "trial_main") == draws["trial_main"]
    assert len(set(draws.values())) == 4
    assert CycleContext(log, CATALOG, ExperimentConfig()).grasp("foam", 3, "trial_main") is None
