"""The simulated world: URDF kinematics, IK, the wrist sensor and soft contact."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from bootstrap.catalog import TABLE_I_ORDER, load_catalog
from bootstrap.errors import ControlError
from bootstrap.sim.arm_model import JOINT_LIMITS_DEG, LEVEL_FLANGE_MATRIX, forward_kinematics
from bootstrap.sim.world import ARM_JOINTS, FLANGE_LINK, World, WorldConfig
from conftest import press_tcp

CATALOG = load_catalog()


@pytest.fixture(scope="module")
def sponge_world():
    world = World(CATALOG["sponge_s"], WorldConfig(), np.random.default_rng(0))
    yield world
    world.close()


def test_urdf_kinematics_equal_the_simox_dh_chain(sponge_world):
    """PyBullet's flange pose equals the product of the Simox DH transforms."""
    world = sponge_world
    rng = np.random.default_rng(3)
    lo, hi = np.radians(np.array(JOINT_LIMITS_DEG)).T
    for _ in range(5):
        q = rng.uniform(lo, hi)
        for joint in ARM_JOINTS:
            pybullet.resetJointState(world.arm, joint, q[joint], physicsClientId=world._client)
        state = pybullet.getLinkState(world.arm, FLANGE_LINK, computeForwardKinematics=1, physicsClientId=world._client)
        expected = forward_kinematics(q)
        expected[:3, 3] += np.asarray(world.config.shoulder_xyz_m)
        rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        assert np.allclose(state[4], expected[:3, 3], atol=1e-6)
        assert np.allclose(rotation, expected[:3, :3], atol=1e-6)


def test_joint_limits_are_simox_limits(sponge_world):
    """The URDF carries the Simox joint limits and 1 rad/s speed limit."""
    for joint, (lo, hi) in zip(ARM_JOINTS, JOINT_LIMITS_DEG):
        info = pybullet.getJointInfo(sponge_world.arm, joint, physicsClientId=sponge_world._client)
        assert np.degrees([info[8], info[9]]) == pytest.approx([lo, hi], abs=1e-3)
        assert info[11] == pytest.approx(1.0)


def test_ik_reaches_the_wiping_area_level(sponge_world):
    """IK places the TCP within 0.1 mm over the whole wiping area, object level."""
    world = sponge_world
    cx, cy = world.config.wipe_centre_xy_m
    for dx in (-0.08, 0.0, 0.08):
        for dy in (-0.06, 0.0, 0.06):
            target = np.array([cx + dx, cy + dy, world.config.table_top_z_m + 0.05])
            world.place_tcp(target)
            assert np.linalg.norm(world.tcp_position() - target) < 1e-4
            state = pybullet.getLinkState(world.arm, FLANGE_LINK, physicsClientId=world._client)
            rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            assert np.allclose(rotation, LEVEL_FLANGE_MATRIX, atol=1e-4)


def test_teleport_from_a_stalling_posture_solves_from_the_initial_one(sponge_world):
    """place_tcp reaches the park pose from a posture the iteration stalls in (a needle's trial ended there)."""
    world = sponge_world
    world.q_command = np.array([-0.561, 0.007, -0.917, -1.7, 0.968, -0.115, -0.539])
    world.park_arm()
    cx, cy = world.config.wipe_centre_xy_m
    target = np.array([cx + 0.18, cy - 0.165, world.config.table_top_z_m + 0.15])
    assert np.linalg.norm(world.tcp_position() - target) < 1e-4


def test_ik_out_of_reach_raises_typed_error(sponge_world):
    """A target far outside the workspace ends in ControlError, not an endless loop."""
    with pytest.raises(ControlError, match="outside the arm's reach"):
        sponge_world.place_tcp(np.array([1.5, 1.5, 0.2]))


def test_ik_out_of_reach_names_the_orientation_it_was_asked(sponge_world):
    """An unreachable pose says "held level" only when the level orientation was asked (the 3D targets' pad turns)."""
    turned = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    with pytest.raises(ControlError, match="at the orientation asked$"):
        sponge_world.kinematics.solve(np.zeros(7), np.array([1.5, 1.5, 0.2]), turned, max_iterations=3)
    with pytest.raises(ControlError, match="with the object held level$"):
        sponge_world.kinematics.solve(np.zeros(7), np.array([1.5, 1.5, 0.2]), LEVEL_FLANGE_MATRIX, max_iterations=3)


def test_wrist_sensor_reads_zero_in_free_air_after_tare(sponge_world):
    """After taring, the wrist sensor reads only noise while the arm holds still in the air."""
    world = sponge_world
    world.place_tcp(np.array([*world.config.wipe_centre_xy_m, world.config.table_top_z_m + 0.05]))
    world.settle(0.5)
    world.tare_force_sensor()
    world.settle(0.2)
    readings = np.array([world.wrist_force() for _ in range(20)])
    assert np.all(np.isfinite(readings))
    assert np.abs(readings.mean(axis=0)).max() < 0.5


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_soft_contact_force_matches_stiffness(object_id):
    """Pressing the TCP a known depth into the table gives about k * depth, for every object."""
    config = WorldConfig(force_noise_n=0.0)
    with World(CATALOG[object_id], config, np.random.default_rng(0)) as world:
        press_tcp(world, 25.0 / world.compliance.stiffness_n_m, tare=True)
        normal, _ = world.table_contact()
        wrist = world.wrist_force()
        assert normal == pytest.approx(25.0, rel=0.15)
        # Pressing down reads f_z < 0 at the wrist; residual friction only adds sideways.
        assert -wrist[2] == pytest.approx(normal, rel=0.05)
