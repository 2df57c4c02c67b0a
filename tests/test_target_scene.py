"""The 3D-wiping scene: taxels, reach of every target's surface, the teacher's plans and replays."""

from __future__ import annotations

import numpy as np
import pytest

from bootstrap.learned.episode import ReplayCommander, run_episode
from bootstrap.learned.teacher import (
    PAD_HALF_WIDTH_M,
    SWITCHBACK_RADIUS_M,
    TABLE_CLEARANCE_M,
    TeachingStyle,
    home_pose,
    plan_joints,
    solve_seeded,
)
from bootstrap.learned.wipe_rule import side_coverage
from bootstrap.sim.bullet import pybullet
from bootstrap.sim.target_scene import PAD_LINK, TargetScene, TargetSceneConfig, face_rotation, target_mesh
from bootstrap.targets import load_targets

TARGETS = load_targets()


def _scene(target_id: str = "big_cube", **config) -> TargetScene:
    return TargetScene(TARGETS[target_id], TargetSceneConfig(**config), np.random.default_rng(0))


def test_taxels_bin_contacts_by_where_they_fall_and_read_zero_without():
    """A contact at a face point lands in its taxel (module along the hand, 2 x 2 within); no contact reads 0."""
    with _scene(taxel_noise_n=0.0, taxel_noise_share=0.0) as scene:
        assert np.all(scene.taxels(np.zeros((0, 2)), np.zeros(0)) == 0)
        # Along -0.03 m: the second 20 mm bin (module 0, row 1); across +0.02 m: column 1.
        # Along 0.055 m: the last bin (module 2, row 1); across -0.02 m: column 0.
        reading = scene.taxels(np.array([[-0.03, 0.02], [0.055, -0.02]]), np.array([1.5, 0.7]))
    expected = np.zeros(12)
    expected[4 * 0 + 2 * 1 + 1] = 1.5
    expected[4 * 2 + 2 * 1 + 0] = 0.7
    np.testing.assert_allclose(reading, expected)


def test_taxel_noise_keeps_untouched_taxels_at_zero():
    """With noise, only touched taxels vary; no reading is negative."""
    with _scene() as scene:
        readings = np.array([scene.taxels(np.array([[0.0, 0.01]]), np.array([0.05])) for _ in range(200)])
    touched = np.zeros(12, bool)
    touched[4 * 1 + 2 * 1 + 1] = True
    assert np.all(readings[:, ~touched] == 0) and np.all(readings >= 0) and readings[:, touched].std() > 0


@pytest.mark.parametrize("target_id", sorted(TARGETS))
def test_mesh_is_the_prism(target_id):
    """The mesh has the outline at both ends of the depth, and every triangle faces outward."""
    spec = TARGETS[target_id]
    vertices, triangles = target_mesh(spec)
    assert len(vertices) == 2 * len(spec.outline_m)
    centre = vertices.mean(axis=0)
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    outward = np.einsum("ij,ij->i", normals, (a + b + c) / 3 - centre)
    assert np.all(outward > 0)


@pytest.mark.slow
@pytest.mark.parametrize("target_id", sorted(TARGETS))
def test_arm_reaches_every_surface_point_along_the_normal(target_id):
    """Every 10 mm of the profile the pad's face reaches the surface along its normal, pressed 6 mm and 40 mm off.

    Only where the pad's lower edge clears the table (a face tilted toward the table cannot
    reach its very bottom).  Where the arm stands: `TargetSceneConfig.shoulder_xyz_m`.
    """
    spec = TARGETS[target_id]
    with _scene(target_id) as scene:
        path = spec.profile_path
        q = home_pose(scene)
        reached = 0
        for i in range(0, len(path.points_m), 10):
            point, normal = path.points_m[i], path.normals[i]
            if point[1] - PAD_HALF_WIDTH_M * abs(normal[0]) < TABLE_CLEARANCE_M:
                continue
            for offset in (-0.006, SWITCHBACK_RADIUS_M, 0.04):
                tcp = scene.to_world(point + offset * normal)[0]
                q = solve_seeded(scene, q, tcp, face_rotation(normal))
                position, angle = scene.face_error(q, tcp, face_rotation(normal))
                assert position < 2e-4 and angle < 1e-3
                reached += 1
    assert reached > 3 * 20


@pytest.mark.slow
@pytest.mark.parametrize("target_id", sorted(TARGETS))
def test_teacher_replay_wipes_every_side_touching_with_the_pad_only(target_id):
    """The teacher's plan, replayed, wipes every side with a few newtons; no arm link but the pad touches the target."""
    spec = TARGETS[target_id]
    with _scene(target_id) as scene:
        waypoints = plan_joints(scene, TeachingStyle())
        other_links = []

        def watch(t, s):
            other_links.extend(c[3] for c in pybullet.getContactPoints(s.arm, s.target, physicsClientId=s._client) if c[3] != PAD_LINK)

        episode = run_episode(scene, home_pose(scene), ReplayCommander(waypoints), keep_images=False, on_frame=watch)
    coverage = side_coverage(spec.profile_path, episode.sample_force, episode.sample_tcp_xz, episode.sample_normal_xz)
    assert all(share > 0.85 for share in coverage.values()), coverage
    pressed = episode.sample_force[episode.sample_force > 0.1]
    assert 1.0 < np.median(pressed) < 8.0
    assert len(other_links) <= 5, f"links {sorted(set(other_links))} touched the target"
