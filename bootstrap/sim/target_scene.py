"""The 3D-wiping scene (paper 3): a convex target on the table, the arm, a tactile pad, a camera.

The ARMAR-like right arm of `bootstrap.sim.arm_model` holds a flat wiping pad under its
palm (the URDF writer's held object: a 120 x 60 x 10 mm box, its long side along the hand).
The pad's outer face is the hand's wiping face; its centre is the tool centre point (TCP)
and its outward normal is the flange's +x.  The face carries 3 tactile modules of 4
taxels (`TAXEL_GRID`: 3 modules along the hand's length, each 2 x 2), computed from the
contact points between the pad and the target binned by where they fall on the face,
with sensor noise; a taxel without contact reads 0.  The pad's contact is soft
(`TargetSceneConfig.pad_stiffness_n_m`), so a few millimetres of press are a few newtons.

The target (`bootstrap.targets.TargetSpec`) is a convex mesh built at run time from its
profile, fixed on the table with its centre at `TargetSceneConfig.target_xy_m` and its
profile in the world x-z plane, facing a fixed camera in front of the robot (the paper's
USB camera: 128 x 96 RGB, TinyRenderer).  All targets are the same blue.

Frames: world z up, x to the robot's right, y forward.  The target frame is the world
frame moved to the target's bottom centre (a placement jitter shifts it in x and y).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bootstrap.shapes import Shape
from bootstrap.sim.arm_model import ArmMount, arm_urdf, tool_in_flange
from bootstrap.sim.bullet import connect, pybullet
from bootstrap.sim.kinematics import KinematicModel, pose_error
from bootstrap.surfaces import SURFACES

ARM_JOINTS = list(range(7))
PAD_LINK = 8
"""The pad is the URDF's held-object link, child of the mount joint 8 (arm joints 0..6, F/T sensor 7; `arm_urdf`)."""

TARGET_RGBA = (0.15, 0.35, 0.85, 1.0)
"""The one blue of every target, as the paper painted them."""

TAXEL_GRID: tuple[int, int] = (6, 2)
"""Taxels along the hand's length (3 modules x 2) and across it (2): 12 in all.

Taxel k = 4 * module + 2 * row + column, module = along // 2, row = along % 2, column = across.
"""

JOINT_FORCES_NM = (150.0, 150.0, 100.0, 80.0, 40.0, 30.0, 30.0)

WIPE_STRIP_FROM_NEAR_FACE_M: float = 0.035
"""The pad wipes the strip this far behind the target's near face (its centre line, m).

The pad's centre is 77 mm ahead of the wrist and the forearm's end reaches up to 25 mm
beyond the wrist when it is tilted; wiping here keeps the forearm in front of the
target's near face (the pad overhangs that face by 25 mm), so only the pad touches it.
"""

TABLE_EDGE_FROM_NEAR_FACE_M: float = 0.005
"""The table's near edge lies this far in front of the target's near face (m): the
forearm passes beside the edge when the pad wipes low on a side."""


@dataclass(frozen=True)
class PadSpec:
    """The wiping pad as the URDF writer's held object (a box, mm and kg)."""

    shape: Shape = Shape.BOX
    size_mm: tuple[float, float, float] = (120.0, 60.0, 10.0)
    mass_kg: float = 0.05

    @property
    def height_m(self) -> float:
        """Thickness of the pad (m), normal to its face."""
        return self.size_mm[2] / 1000.0


@dataclass(frozen=True)
class SceneCamera:
    """The fixed camera (the paper's USB camera): eye, target, field of view, 128 x 96 pixels."""

    eye_m: tuple[float, float, float] = (0.08, 1.20, 1.10)
    target_m: tuple[float, float, float] = (0.08, 0.47, 0.86)
    width_px: int = 128
    height_px: int = 96
    fov_deg: float = 30.0


@dataclass(frozen=True)
class TargetSceneConfig:
    """Physical settings of the 3D-wiping scene (SI units).

    ``shoulder_xyz_m`` is where the arm stands (see docs/decisions.md, "Learned 3D
    wiping"): lower than the table-wiping world's, so that the forearm can lie level
    beside a target on a 0.80 m table.
    """

    physics_hz: int = 240
    control_hz: int = 20
    table_top_z_m: float = 0.80
    shoulder_xyz_m: tuple[float, float, float] = (0.0, 0.0, 1.12)
    target_xy_m: tuple[float, float] = (0.08, 0.47)
    table_depth_m: float = 0.8
    pad: PadSpec = PadSpec()
    pad_stiffness_n_m: float = 300.0
    pad_damping_n_s_m: float = 40.0
    taxel_noise_n: float = 0.01
    taxel_noise_share: float = 0.03
    joint_position_gain: float = 0.5
    solver_iterations: int = 20
    camera: SceneCamera = field(default_factory=SceneCamera)

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return self.physics_hz // self.control_hz

    @property
    def control_dt_s(self) -> float:
        """Control period (s): the tactile sampling period, 0.05 s."""
        return self.substeps / self.physics_hz


def target_mesh(spec) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) in m and triangles (T, 3) of the target's prism, target frame.

    The outline (x, z) is extruded over the depth (y from -depth/2 to +depth/2); the
    polygon is closed along the table.  Triangles face outward.
    """
    outline = spec.outline_m
    n = len(outline)
    half = spec.depth_mm / 2000.0
    front = np.column_stack((outline[:, 0], np.full(n, -half), outline[:, 1]))
    back = np.column_stack((outline[:, 0], np.full(n, half), outline[:, 1]))
    vertices = np.vstack((front, back))
    triangles = []
    for i in range(1, n - 1):  # the outline runs clockwise seen from -y
        triangles.append((0, i + 1, i))
        triangles.append((n, n + i, n + i + 1))
    for i in range(n):
        j = (i + 1) % n
        triangles.append((i, j, n + j))
        triangles.append((i, n + j, n + i))
    return vertices, np.array(triangles, dtype=int)


def face_rotation(normal_xz: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) of the pad's frame whose face presses on a surface of outward normal (x, z).

    Pad frame (the URDF's held object): z along the surface's outward normal (the pad's
    face looks along -z), x along the hand (world +y, away from the robot), y = z x x,
    along the profile.
    """
    nx, nz = float(normal_xz[0]), float(normal_xz[1])
    z = np.array([nx, 0.0, nz]) / np.hypot(nx, nz)
    x = np.array([0.0, 1.0, 0.0])
    return np.column_stack((x, np.cross(z, x), z))


class TargetScene:
    """One PyBullet scene: table, one fixed target, the arm with its pad, the camera.

    Parameters
    ----------
    spec
        The target (`bootstrap.targets.TargetSpec`).
    config
        Scene settings.
    rng
        Generator of the taxel noise.
    offset_xy_m
        Placement jitter of the target (m), added to ``config.target_xy_m``.
    """

    def __init__(self, spec, config: TargetSceneConfig, rng: np.random.Generator, offset_xy_m=(0.0, 0.0), gui: bool = False) -> None:
        self.spec = spec
        self.config = config
        self.rng = rng
        self.physics_steps = 0
        cid = self._client = connect(gui, (0.9, 180, -20, (0.08, 0.47, 0.9)))
        pybullet.setTimeStep(1.0 / config.physics_hz, physicsClientId=cid)
        pybullet.setGravity(0, 0, -9.81, physicsClientId=cid)
        pybullet.setPhysicsEngineParameter(numSolverIterations=config.solver_iterations, physicsClientId=cid)
        x, y = config.target_xy_m
        self.origin_m = np.array([x + offset_xy_m[0], y + offset_xy_m[1], config.table_top_z_m])
        self._build_table()
        self._build_target()
        mount = ArmMount(config.shoulder_xyz_m)
        with tempfile.TemporaryDirectory(prefix="wipe-bootstrap-") as tmp:
            arm_path = Path(tmp) / "arm_with_pad.urdf"
            arm_path.write_text(arm_urdf(config.pad, mount))
            self.arm = pybullet.loadURDF(str(arm_path), useFixedBase=True, physicsClientId=cid)
            self.kinematics = KinematicModel(mount, str(arm_path))
        for joint in ARM_JOINTS:
            pybullet.changeDynamics(self.arm, joint, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        pybullet.changeDynamics(
            self.arm, PAD_LINK, contactStiffness=config.pad_stiffness_n_m, contactDamping=config.pad_damping_n_s_m,
            lateralFriction=spec.friction, physicsClientId=cid,
        )
        self._tcp_in_flange = tool_in_flange(config.pad.height_m)
        self._pad_half_m = np.asarray(config.pad.size_mm[:2]) / 2000.0
        cam = config.camera
        self._view = pybullet.computeViewMatrix(list(cam.eye_m), list(cam.target_m), [0, 0, 1], physicsClientId=cid)
        self._projection = pybullet.computeProjectionMatrixFOV(
            cam.fov_deg, cam.width_px / cam.height_px, 0.05, 3.0, physicsClientId=cid
        )
        self.q_command = np.zeros(7)

    # ----------------------------------------------------------------- scene
    def _build_table(self) -> None:
        cid = self._client
        top = self.config.table_top_z_m
        near = self.origin_m[1] - self.spec.depth_mm / 2000.0 - TABLE_EDGE_FROM_NEAR_FACE_M
        far = near + self.config.table_depth_m
        half = [0.6, (far - near) / 2, top / 2]
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        visual = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=list(SURFACES["wood"].rgba), physicsClientId=cid)
        centre = [self.config.target_xy_m[0], (near + far) / 2, top / 2]
        self.table = pybullet.createMultiBody(0, shape, visual, basePosition=centre, physicsClientId=cid)

    def _build_target(self) -> None:
        cid = self._client
        vertices, triangles = target_mesh(self.spec)
        # No indices: PyBullet takes the convex hull of the vertices, which is the prism.
        shape = pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=vertices.tolist(), physicsClientId=cid)
        visual = pybullet.createVisualShape(
            pybullet.GEOM_MESH, vertices=vertices.tolist(), indices=triangles.ravel().tolist(),
            rgbaColor=list(TARGET_RGBA), physicsClientId=cid,
        )
        self.target = pybullet.createMultiBody(0, shape, visual, basePosition=self.origin_m.tolist(), physicsClientId=cid)
        pybullet.changeDynamics(self.target, -1, lateralFriction=self.spec.friction, physicsClientId=cid)

    def close(self) -> None:
        """Disconnect both PyBullet clients."""
        self.kinematics.close()
        if self._client >= 0:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = -1

    def __enter__(self) -> "TargetScene":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ kinematics
    @property
    def strip_y_m(self) -> float:
        """World y (m) of the plane the pad wipes in (`WIPE_STRIP_FROM_NEAR_FACE_M`)."""
        return float(self.origin_m[1] - self.spec.depth_mm / 2000.0 + WIPE_STRIP_FROM_NEAR_FACE_M)

    def to_world(self, points_xz_m: np.ndarray) -> np.ndarray:
        """Target-frame profile points (N, 2) (x, z) as world points (N, 3), in the wiping plane `strip_y_m`."""
        points = np.asarray(points_xz_m, dtype=float).reshape(-1, 2)
        y = np.full(len(points), self.strip_y_m - self.origin_m[1])
        return self.origin_m + np.column_stack((points[:, 0], y, points[:, 1]))

    def flange_pose_for_face(self, tcp_world_m: np.ndarray, pad_rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flange position (3,) and rotation (3, 3) that put the pad's TCP and frame where asked."""
        rotation = pad_rotation @ self._tcp_in_flange[:3, :3].T
        return tcp_world_m - rotation @ self._tcp_in_flange[:3, 3], rotation

    def solve_face(self, q_seed: np.ndarray, tcp_world_m: np.ndarray, pad_rotation: np.ndarray) -> np.ndarray:
        """Joint angles (7,) that put the pad at the pose (raises ControlError out of reach)."""
        position, rotation = self.flange_pose_for_face(tcp_world_m, pad_rotation)
        return self.kinematics.solve(q_seed, position, rotation, tolerance_m=1e-4, max_iterations=60)

    def face_error(self, q: np.ndarray, tcp_world_m: np.ndarray, pad_rotation: np.ndarray) -> tuple[float, float]:
        """Position (m) and orientation (rad) error of the pad at joints ``q`` against a pose."""
        position, rotation = self.kinematics.flange(q)
        want_p, want_r = self.flange_pose_for_face(tcp_world_m, pad_rotation)
        return pose_error(position, rotation, want_p, want_r)

    # --------------------------------------------------------------- control
    def reset_joints(self, q: np.ndarray) -> None:
        """Teleport the arm to ``q`` (7,) at rest and hold it there."""
        for joint in ARM_JOINTS:
            pybullet.resetJointState(self.arm, joint, float(q[joint]), 0.0, physicsClientId=self._client)
        self.q_command = np.asarray(q, dtype=float).copy()
        self.command(self.q_command, np.zeros(7))

    def command(self, q: np.ndarray, velocity_rad_s: np.ndarray) -> None:
        """Joint position targets (7,) with the commanded velocity as feed-forward."""
        self.q_command = np.asarray(q, dtype=float).copy()
        pybullet.setJointMotorControlArray(
            self.arm, ARM_JOINTS, pybullet.POSITION_CONTROL,
            targetPositions=self.q_command.tolist(), targetVelocities=np.asarray(velocity_rad_s, float).tolist(),
            forces=list(JOINT_FORCES_NM), positionGains=[self.config.joint_position_gain] * 7,
            velocityGains=[1.0] * 7, physicsClientId=self._client,
        )

    def step(self) -> None:
        """Advance one control period (0.05 s)."""
        for _ in range(self.config.substeps):
            pybullet.stepSimulation(physicsClientId=self._client)
        self.physics_steps += self.config.substeps

    # --------------------------------------------------------------- sensing
    def joint_positions(self) -> np.ndarray:
        """Measured arm joint angles (7,), rad."""
        states = pybullet.getJointStates(self.arm, ARM_JOINTS, physicsClientId=self._client)
        return np.array([s[0] for s in states])

    def _pad_state(self) -> tuple[np.ndarray, np.ndarray]:
        state = pybullet.getLinkState(self.arm, PAD_LINK, physicsClientId=self._client)
        return np.asarray(state[4]), np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)

    def pad_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Contacts of the pad with the target: face points (M, 2) and normal forces (M,).

        Face points are (along the hand, across it) in metres from the face centre.
        """
        points = pybullet.getContactPoints(self.arm, self.target, PAD_LINK, -1, physicsClientId=self._client)
        if not points:
            return np.zeros((0, 2)), np.zeros(0)
        world = np.array([p[5] for p in points])
        force = np.array([max(p[9], 0.0) for p in points])
        position, rotation = self._pad_state()
        return ((world - position) @ rotation)[:, :2], force

    def pad_pose_xz(self) -> tuple[np.ndarray, np.ndarray]:
        """The pad's face centre (x, z) in the target frame (m) and its back normal (x, z), now."""
        position, rotation = self._pad_state()
        normal = rotation[[0, 2], 2]
        return (position - self.origin_m)[[0, 2]], normal / max(np.linalg.norm(normal), 1e-12)

    def taxels(self, face_points_m: np.ndarray, forces_n: np.ndarray) -> np.ndarray:
        """The 12 taxel readings (N) from contact points on the face (see `TAXEL_GRID`), with noise."""
        along_n, across_n = TAXEL_GRID
        half = self._pad_half_m
        reading = np.zeros(along_n * across_n)
        if len(forces_n):
            along = np.clip(((face_points_m[:, 0] + half[0]) / (2 * half[0]) * along_n).astype(int), 0, along_n - 1)
            across = np.clip(((face_points_m[:, 1] + half[1]) / (2 * half[1]) * across_n).astype(int), 0, across_n - 1)
            index = 4 * (along // 2) + 2 * (along % 2) + across
            np.add.at(reading, index, forces_n)
        touched = reading > 0
        noise = self.rng.normal(0.0, 1.0, reading.shape) * (self.config.taxel_noise_n + self.config.taxel_noise_share * reading)
        return np.where(touched, np.maximum(reading + noise, 0.0), 0.0)

    def capture(self, size_px: tuple[int, int] | None = None) -> np.ndarray:
        """The camera's RGB image (H, W, 3) uint8, TinyRenderer; ``size_px`` (w, h) for a video frame."""
        cam = self.config.camera
        width, height = (cam.width_px, cam.height_px) if size_px is None else size_px
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, self._view, self._projection, renderer=pybullet.ER_TINY_RENDERER,
            flags=pybullet.ER_NO_SEGMENTATION_MASK, physicsClientId=self._client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
