"""The wiping world: ARMAR-like arm on a torso, kitchen table, held object, dirt field.

The only room that talks to PyBullet.  Everything is explicit about its client id;
DIRECT (headless) is the default and ``gui=True`` opens the viewer.  Skills use the
named methods below (`set_tcp_target`, `step`, `wrist_force`, `tcp_position`, ...),
never PyBullet itself.

Frames: world z up, x to the robot's right, y forward (ARMAR's convention); the table
top is the plane z = `WorldConfig.table_top_z_m`.  The tool centre point (TCP) is the
centre of the held object's bottom face, which is kept level.  With a grasp offset
(`bootstrap.sim.grasp`) the object sits elsewhere in the hand while the TCP, the
controller and the wrist sensor's frame keep the nominal grasp (the robot does not know
the offset); the table contact and the dirt field follow the object where it really is.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from bootstrap.errors import ControlError
from bootstrap.records import check_range
from bootstrap.sim.bullet import connect, pybullet

from bootstrap.sim.arm_model import (
    LEVEL_FLANGE_MATRIX,
    ArmMount,
    arm_urdf,
    contact_points_per_body,
    tool_in_flange,
)
from bootstrap.sim.camera import CameraConfig, HeadCamera
from bootstrap.sim.chippings import BoardSpec, ChippingBed, ChippingSpec
from bootstrap.sim.compliance import ContactCompliance, contact_compliance
from bootstrap.sim.grasp import GraspOffset
from bootstrap.dirt.field import DirtField
from bootstrap.geometry import Footprint
from bootstrap.sim.kinematics import KinematicModel
from bootstrap.sim.render_server import MirrorScene
from bootstrap.surfaces import get_surface

ARM_JOINTS = list(range(7))
FLANGE_LINK = 7  # the hand, child of the wrist force/torque sensor joint
FT_JOINT = 7
OBJECT_LINK = 8
JOINT_FORCE_NM = [150.0, 150.0, 100.0, 80.0, 40.0, 30.0, 30.0]



@dataclass(frozen=True)
class WorldConfig:
    """Physical and control settings of the wiping world (SI units)."""

    physics_hz: int = 240
    control_hz: int = 60
    table_top_z_m: float = 0.80
    shoulder_xyz_m: tuple[float, float, float] = (0.0, 0.0, 1.20)
    wipe_centre_xy_m: tuple[float, float] = (0.10, 0.365)
    patch_radii_m: tuple[float, float] = (0.095, 0.085)
    grip_stiffness_n_m: float = 6.0e3
    contact_damping_ratio: float = 0.7
    effective_tool_mass_kg: float = 3.0
    surface: str = "wood"
    """Name of the table surface (`bootstrap.surfaces.SURFACES`)."""
    force_noise_n: float = 0.3
    solver_iterations: int = 20
    camera: CameraConfig = CameraConfig()
    joint_position_gain: float = 0.3

    def __post_init__(self) -> None:
        # upper bounds: sanity limits at ten times the defaults (a step costs in proportion)
        check_range("physics_hz", self.physics_hz, 1, 2400, integer=True)
        check_range("control_hz", self.control_hz, 1, self.physics_hz, integer=True)
        check_range("solver_iterations", self.solver_iterations, 1, 200, integer=True)
        for name in ("grip_stiffness_n_m", "effective_tool_mass_kg", "joint_position_gain"):
            check_range(name, getattr(self, name), 0.0, low_open=True)
        for name in ("contact_damping_ratio", "force_noise_n"):
            check_range(name, getattr(self, name), 0.0)
        for i, radius in enumerate(self.patch_radii_m):
            check_range(f"patch_radii_m[{i}]", radius, 0.0, low_open=True)

    @property
    def control_substeps(self) -> int:
        """Physics steps per control step."""
        return self.physics_hz // self.control_hz

    @property
    def control_dt_s(self) -> float:
        """Control period (s)."""
        return self.control_substeps / self.physics_hz


class World:
    """One PyBullet scene holding one catalog object in the hand.

    Parameters
    ----------
    spec
        The held object (a `bootstrap.catalog.ObjectSpec`).
    config
        World settings.
    rng
        The generator of the sensor noise.
    dirt_rng
        The generator of the dirt patch (default: ``rng``).  Pass the same seed for
        every object so that objects are compared on the same patch.
    gui
        Open the PyBullet viewer instead of running headless.
    grasp
        Where the object really sits in the hand (None: the nominal grasp).
    """

    _external_force: np.ndarray | None = None
    """A push on the held object (3,), world frame (N), applied every physics step; None: none."""
    _chipping_bed: ChippingBed | None = None
    """Board and chippings on the table (collect and skim scenarios); None in a plain world."""
    _wrist_filter: bool = False
    """Average the wrist sensor over each control period (`enable_wrist_filter`)."""
    _wrist_sum: np.ndarray | None = None

    def __init__(
        self,
        spec,
        config: WorldConfig,
        rng: np.random.Generator,
        gui: bool = False,
        dirt_rng: np.random.Generator | None = None,
        grasp: GraspOffset | None = None,
    ) -> None:
        self.spec = spec
        self.config = config
        self.grasp = grasp
        self._grasp_matrix = None if grasp is None else grasp.matrix(spec.height_m)
        self.surface = get_surface(config.surface, "WorldConfig.surface")
        self.rng = rng
        self.physics_steps = 0
        self._client = connect(gui, (1.1, 200, -35, (0.1, 0.35, 0.85)))
        self._gui = gui
        self._wall_start = time.perf_counter()
        cid = self._client
        pybullet.setTimeStep(1.0 / config.physics_hz, physicsClientId=cid)
        pybullet.setGravity(0, 0, -9.81, physicsClientId=cid)
        # 20 iterations instead of the default 50 halve the cost of a step; forces and
        # tracking are unchanged within 0.1 N and 0.01 mm on the pressing test.
        pybullet.setPhysicsEngineParameter(numSolverIterations=config.solver_iterations, physicsClientId=cid)
        self._build_table()
        mount = ArmMount(config.shoulder_xyz_m)
        with tempfile.TemporaryDirectory(prefix="wipe-bootstrap-") as tmp:
            arm_path = Path(tmp) / "arm_with_object.urdf"
            self._urdf = arm_urdf(spec, mount, self._grasp_matrix)
            arm_path.write_text(self._urdf)
            bare_path = Path(tmp) / "arm.urdf"
            bare_path.write_text(arm_urdf(None, mount))
            self.arm = pybullet.loadURDF(str(arm_path), useFixedBase=True, physicsClientId=cid)
            self.kinematics = KinematicModel(mount, str(bare_path))
        for joint in ARM_JOINTS:
            # No joint friction motors from URDF defaults; position motors set below.
            pybullet.changeDynamics(self.arm, joint, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        pybullet.enableJointForceTorqueSensor(self.arm, FT_JOINT, True, physicsClientId=cid)
        self.compliance: ContactCompliance = contact_compliance(
            spec, config.grip_stiffness_n_m, config.effective_tool_mass_kg, config.contact_damping_ratio
        )
        points = contact_points_per_body(spec)
        pybullet.changeDynamics(
            self.arm,
            OBJECT_LINK,
            contactStiffness=self.compliance.stiffness_n_m / points,
            contactDamping=self.compliance.damping_n_s_m / points,
            lateralFriction=spec.friction,
            physicsClientId=cid,
        )
        self.object_height_m = spec.height_m
        # Bullet's penetration is the whole series compliance; only the object's own share
        # of it, k_total / k_object, deforms the object (the rest is the hand yielding).
        self._object_compression_share = self.compliance.stiffness_n_m / self.compliance.object_stiffness_n_m
        self._object_to_flange_rotation = tool_in_flange(self.object_height_m)[:3, :3].T
        self._object_state: tuple | None = None
        self._object_rotation: np.ndarray | None = None
        self._tcp_offsets: dict[float, np.ndarray] = {}
        self.dirt = DirtField(
            origin_xy=(config.wipe_centre_xy_m[0] - 0.16, config.wipe_centre_xy_m[1] - 0.16),
            size_xy_m=(0.32, 0.32),
            rng=rng if dirt_rng is None else dirt_rng,
            patch_centre_xy=config.wipe_centre_xy_m,
            patch_radii_m=config.patch_radii_m,
        )
        self.camera = HeadCamera(
            cid, self.table, config.table_top_z_m, self.dirt, config.camera, surface=self.surface,
            mirror=(self._mirror_scene(), self.joint_positions),
        )
        self.q_command = np.zeros(7)
        self._tare = np.zeros(3)
        self._last_wrist_force = np.zeros(3)
        self._last_normal_force = 0.0

    # ----------------------------------------------------------------- scene
    def _table_box(self) -> tuple[list[float], list[float]]:
        """Half extents and centre (m) of the table's box."""
        top = self.config.table_top_z_m
        return [0.6, 0.45, top / 2], [0.1, 0.55, top / 2]

    def _mirror_scene(self) -> MirrorScene:
        """The visible scene for the render server (the camera fills in its own matrices)."""
        half, centre = self._table_box()
        return MirrorScene(self._urdf, tuple(ARM_JOINTS), tuple(half), tuple(centre), tuple(self.surface.rgba), (), (), 1.0)

    def _build_table(self) -> None:
        cid = self._client
        half, centre = self._table_box()
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        colour = list(self.surface.rgba)
        visual = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=cid)
        self.table = pybullet.createMultiBody(
            0, shape, visual, basePosition=centre, physicsClientId=cid
        )
        pybullet.changeDynamics(
            self.table, -1, lateralFriction=self.surface.friction, physicsClientId=cid
        )

    def close(self) -> None:
        """Disconnect both PyBullet clients."""
        self.kinematics.close()
        if self._client >= 0:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --------------------------------------------------------------- control
    def flange_target(self, tcp_position: np.ndarray, tool_height_m: float | None = None) -> np.ndarray:
        """Flange position (3,) that puts a level TCP at ``tcp_position`` (3,), world frame.

        ``tool_height_m`` is the height of the tool the controller *believes* it holds
        (default: the held object's).  The learned wiping movement is expressed for the
        reference object, so it passes that object's height: a taller object then presses
        deeper for the same command, as on the robot, where the DMP lives in hand
        coordinates.
        """
        height = self.object_height_m if tool_height_m is None else tool_height_m
        offset = self._tcp_offsets.get(height)
        if offset is None:
            offset = self._tcp_offsets[height] = LEVEL_FLANGE_MATRIX @ tool_in_flange(height)[:3, 3]
        return tcp_position - offset

    def place_tcp(self, tcp_position: np.ndarray, tool_height_m: float | None = None) -> None:
        """Teleport the arm (no physics) so that the TCP is at ``tcp_position``; used for setup."""
        target = self.flange_target(tcp_position, tool_height_m)
        try:
            q = self.kinematics.solve(self.q_command, target, LEVEL_FLANGE_MATRIX)
        except ControlError:
            if not self.q_command.any():
                raise
            # A trial can end in a posture from which the iteration stalls (an object that
            # gives no contact lets the arm sink to a joint limit); a teleport need not
            # start there, so solve again from the initial posture.
            q = self.kinematics.solve(np.zeros(7), target, LEVEL_FLANGE_MATRIX)
        for joint in ARM_JOINTS:
            pybullet.resetJointState(self.arm, joint, float(q[joint]), 0.0, physicsClientId=self._client)
        self._object_state = None
        self._object_rotation = None
        self.q_command = q
        self._command_joints()

    def park_arm(self) -> None:
        """Teleport the arm to a pose right of the dirt patch, out of the head camera's view of it."""
        cx, cy = self.config.wipe_centre_xy_m
        self.place_tcp(np.array([cx + 0.18, cy - 0.165, self.config.table_top_z_m + 0.15]))

    def set_tcp_target(self, tcp_position: np.ndarray, tool_height_m: float | None = None) -> None:
        """Command the TCP toward ``tcp_position`` (3,), world frame, object kept level.

        One differential-IK step per call (see `bootstrap.sim.kinematics`).
        """
        previous = self.q_command
        self.q_command = self.kinematics.ik_step(
            previous, self.flange_target(tcp_position, tool_height_m), LEVEL_FLANGE_MATRIX
        )
        self._command_joints((self.q_command - previous) / self.config.control_dt_s)

    def _command_joints(self, velocity_rad_s: np.ndarray | None = None) -> None:
        velocity = np.zeros(7) if velocity_rad_s is None else velocity_rad_s
        # Joint PD with the commanded joint velocity as feed-forward: without it the arm
        # lags the pattern by up to 9 mm under the friction load (measured here).
        pybullet.setJointMotorControlArray(
            self.arm,
            ARM_JOINTS,
            pybullet.POSITION_CONTROL,
            targetPositions=self.q_command.tolist(),
            targetVelocities=velocity.tolist(),
            forces=JOINT_FORCE_NM,
            positionGains=[self.config.joint_position_gain] * 7,
            velocityGains=[1.0] * 7,
            physicsClientId=self._client,
        )

    def step(self, wipe: bool = True) -> None:
        """Advance one control period (several physics steps) and let the tool act on the dirt."""
        hooks = self._external_force is not None or self._chipping_bed is not None
        if self._wrist_filter:
            self._wrist_sum = np.zeros(3)
        for _ in range(self.config.control_substeps):
            if hooks:
                self._before_physics_step()
            pybullet.stepSimulation(physicsClientId=self._client)
            if self._wrist_filter:
                self._wrist_sum += pybullet.getJointState(self.arm, FT_JOINT, physicsClientId=self._client)[2][:3]
        self.physics_steps += self.config.control_substeps
        self._object_state = None
        self._object_rotation = None
        if self._gui:  # the viewer runs at real time so that a person can follow it
            ahead = self.physics_steps / self.config.physics_hz - (time.perf_counter() - self._wall_start)
            if ahead > 0:
                time.sleep(ahead)
        if wipe:
            self._wipe_dirt()

    def settle(self, seconds: float) -> None:
        """Hold the current command for ``seconds`` of simulated time."""
        for _ in range(max(1, int(round(seconds / self.config.control_dt_s)))):
            self.step(wipe=False)

    # --------------------------------------------------------------- sensing
    def tare_force_sensor(self) -> None:
        """Zero the wrist sensor in free air (removes the hand's and object's weight)."""
        self._tare = self._raw_wrist_force()

    def _held_object_state(self) -> tuple:
        """PyBullet link state of the held object, read once per control step."""
        if self._object_state is None:
            self._object_state = pybullet.getLinkState(
                self.arm, OBJECT_LINK, computeLinkVelocity=1, physicsClientId=self._client
            )
        return self._object_state

    def _raw_wrist_force(self) -> np.ndarray:
        reaction = pybullet.getJointState(self.arm, FT_JOINT, physicsClientId=self._client)[2]
        # The sensor frame is the hand's, rigidly fixed to the held object's frame.
        if self._object_rotation is None:
            object_rotation = np.array(pybullet.getMatrixFromQuaternion(self._held_object_state()[5])).reshape(3, 3)
            self._object_rotation = object_rotation @ self._object_to_flange_rotation
        return self._object_rotation @ np.asarray(reaction[:3])

    def wrist_force(self) -> np.ndarray:
        """Wrist force (3,), world frame (N), tared, with sensor noise.

        PyBullet's joint reaction on the sensor joint: the load the hand and tool put on
        the wrist beyond their tared weight, so pressing down on the table reads f_z < 0.
        """
        noise = self.rng.normal(0.0, self.config.force_noise_n, 3)
        self._last_wrist_force = self._raw_wrist_force() - self._tare + noise
        return self._last_wrist_force

    @property
    def last_wrist_force(self) -> np.ndarray:
        """The last `wrist_force` reading (3,), N: what every observer of a step sees, no new noise."""
        return self._last_wrist_force

    def tcp_state(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and linear velocity (3,), world frame."""
        state = self._held_object_state()
        return np.asarray(state[4]), np.asarray(state[6])

    def tcp_position(self) -> np.ndarray:
        """TCP position (3,), world frame (m)."""
        return self.tcp_state()[0]

    def joint_positions(self) -> np.ndarray:
        """Measured arm joint angles (7,), rad."""
        states = pybullet.getJointStates(self.arm, ARM_JOINTS, physicsClientId=self._client)
        return np.array([s[0] for s in states])

    def table_contact(self) -> tuple[float, float]:
        """Ground truth of the object-table contact: total normal force (N), max penetration (m)."""
        points = pybullet.getContactPoints(
            self.arm, self.table, OBJECT_LINK, -1, physicsClientId=self._client
        )
        if not points:
            return 0.0, 0.0
        force = sum(p[9] for p in points)
        depth = max(-p[8] for p in points)
        return float(force), float(max(depth, 0.0))

    # ------------------------------------------------------------------ dirt
    def footprint(self, tcp: np.ndarray, penetration_m: float) -> Footprint:
        """Contact footprint of the held object with its bottom (a sphere: its centre) above ``tcp[:2]``, (3,) m."""
        spec = self.spec
        centre = (float(tcp[0]), float(tcp[1]))
        if not spec.shape.point_contact:
            return spec.shape.footprint(spec.size_mm, centre)
        radius = spec.radius_m
        depth = min(penetration_m * self._object_compression_share, radius)
        # Spherical cap on the plane, quantised to half a dirt cell (1 mm) for the stencil cache.
        contact_radius = math.sqrt(max(2 * radius * depth - depth * depth, 0.0))
        return spec.shape.footprint(spec.size_mm, centre, round(contact_radius * 1000.0) / 1000.0)

    def _wipe_dirt(self) -> None:
        force, depth = self.table_contact()
        self._last_normal_force = force
        if force <= 0.0:
            return
        tcp, velocity = self.tcp_state()
        if self._grasp_matrix is not None:
            tcp = self._contact_centre()
        speed = float(math.hypot(velocity[0], velocity[1]))
        self.dirt.wipe(self.footprint(tcp, depth), force, speed, self.config.control_dt_s, self.spec.cleaning_efficacy)

    def _contact_centre(self) -> np.ndarray:
        """Where the displaced object meets the table (3,), world frame: below its bottom face's centre
        (a sphere: its centre).

        The footprint stays the whole face: a grasp's tilt raises a face's far corner by
        less than the contact's penetration at the nominal force for every catalog object
        (docs/decisions.md, "Simulation"), so Bullet presses the whole face too.
        """
        state = self._held_object_state()
        rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        point = np.array([0.0, 0.0, self.spec.radius_m if self.spec.shape.point_contact else 0.0, 1.0])
        return np.asarray(state[4]) + rotation @ (self._grasp_matrix @ point)[:3]

    @property
    def last_normal_force(self) -> float:
        """Ground-truth normal force (N) at the last control step."""
        return self._last_normal_force

    # ---------------------------------------------------- disturbances, medium
    def apply_external_force(self, force_n: np.ndarray | None) -> None:
        """Push the held object with ``force_n`` (3,), world frame (N), from now on; None releases it.

        The force acts at the object's centre of mass in every physics step until it is
        changed (PyBullet clears external forces after each step).  The object is distal
        to the wrist force/torque sensor, so the sensor reads the push like a contact
        force: an upward push reads f_z < 0, as pressing on the table does (a person
        pushing the arm away, haptic-effect-inference Sec. V).
        """
        self._external_force = None if force_n is None else np.asarray(force_n, dtype=float).copy()

    def add_chipping_bed(
        self, board: BoardSpec, chippings: ChippingSpec, tool: Footprint, rng: np.random.Generator
    ) -> ChippingBed:
        """Lay a chopping board with glass chippings on the table (see `bootstrap.sim.chippings`).

        ``tool`` is the held tool's footprint (kind and size); the chippings collide with
        the tool's compressed shape, which follows the held object every physics step.
        One bed per world.
        """
        if self._chipping_bed is not None:
            raise ValueError("this world already has a chipping bed")
        self.camera.detach_mirror()  # the render server's mirror has no chippings
        arm_links = [(self.arm, link) for link in range(-1, pybullet.getNumJoints(self.arm, physicsClientId=self._client))]
        self._chipping_bed = ChippingBed(
            self._client, board, chippings, tool, self.spec.friction, self.config.table_top_z_m, rng, arm_links
        )
        return self._chipping_bed

    @property
    def chipping_bed(self) -> ChippingBed | None:
        """The board with chippings, if one was added."""
        return self._chipping_bed

    def enable_wrist_filter(self) -> None:
        """Let `filtered_wrist_force` average the wrist sensor over each control period from now on."""
        self._wrist_filter = True

    def filtered_wrist_force(self) -> np.ndarray:
        """Wrist force (3,), world frame (N), averaged over the last control period's physics steps.

        Tared and with sensor noise, like `wrist_force`, whose end-of-period sample it
        replaces for motions faster than a few cm/s: the joint targets move in steps of
        one control period, the hand accelerates after each step and decelerates onto
        its target, and a sample at the period's end reads that deceleration, a bias
        against the motion of about 50 N s/m (measured here: 3.7 N at 8 cm/s sideways,
        35 N at 0.5 m/s upward, where it reads like pressing).  The period's mean, the
        sensor's anti-aliasing filter, is free of it (< 0.3 N).  Needs
        `enable_wrist_filter` before the period; the reading is also `last_wrist_force`.
        """
        if self._wrist_sum is None:
            raise ValueError("filtered_wrist_force needs enable_wrist_filter() before the control step")
        if self._object_rotation is None:
            object_rotation = np.array(pybullet.getMatrixFromQuaternion(self._held_object_state()[5])).reshape(3, 3)
            self._object_rotation = object_rotation @ self._object_to_flange_rotation
        mean = self._object_rotation @ (self._wrist_sum / self.config.control_substeps)
        noise = self.rng.normal(0.0, self.config.force_noise_n, 3)
        self._last_wrist_force = mean - self._tare + noise
        return self._last_wrist_force

    def _before_physics_step(self) -> None:
        """Apply the push and move the tool's compressed skin, from the held object's current state."""
        state = pybullet.getLinkState(
            self.arm, OBJECT_LINK, computeLinkVelocity=1, physicsClientId=self._client
        )
        if self._external_force is not None:
            pybullet.applyExternalForce(
                self.arm, OBJECT_LINK, self._external_force.tolist(), state[0], pybullet.WORLD_FRAME,
                physicsClientId=self._client,
            )
        if self._chipping_bed is not None:
            rotation = pybullet.getMatrixFromQuaternion(state[5])
            # Footprint x axis = object x axis (`footprint`): its angle to world x.
            yaw = math.atan2(rotation[3], rotation[0])
            self._chipping_bed.follow_tool(state[4], yaw, state[6])
