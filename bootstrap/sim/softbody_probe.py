"""The softness probe's scene: the object as a PyBullet FEM soft body, touched and squeezed.

A deformable world (``resetSimulation(RESET_USE_DEFORMABLE_WORLD)``) holds the object as
a Neo-Hookean tetrahedral soft body (`bootstrap.sim.tetmesh`, written to a temporary
``.vtk`` file that ``loadSoftBody`` reads) standing on the table, and a hand: a palm on
a vertical prismatic joint above the object and two fingertip pads on horizontal
prismatic joints either side of it.  The skill (`bootstrap.skills.probe`) drives it
through three named methods: `SoftBodyProbeScene.touch_top` (the palm descends until it
touches the object: its height), `SoftBodyProbeScene.grasp` (the pads close on the
object's sides at a given height) and `SoftBodyProbeScene.squeeze` (both pads push with
a grip force until they stop: the distance between them).

Modelling (the reasons and their figures are in docs/decisions.md, "Simulation"):

* **Material**: Lame parameters from the catalog's Young's modulus E and Poisson ratio
  nu, ``mu = E / (2 (1 + nu))`` and ``lambda = E nu / ((1 + nu)(1 - 2 nu))``.
* **Fingertips are no-slip contact patches**: where a pad closes on the object, the
  surface nodes under it (within ``grip_depth_mm`` of the pad's plane: a fingertip
  conforms to a round object) are attached to the pad with ``createSoftBodyAnchor``;
  the mesher puts node rows on the pad's edges, so every object is held by whole rows.
* **Standing on the table**: the nodes within ``support_depth_mm`` of the object's
  bottom are fixed in the world; the table is drawn but has no collision shape.
* **No gravity**: the soft body is lightly damped, so its weight would make it ring.
* **Numerics**: ``NeoHookeanDamping`` (`ProbeSetup.neo_hookean_damping`), the soft body's mass scaled
  by ``inertia_scale`` (quasi-static mass scaling), 1 ms steps.
* **Stiff bodies** (E above `ProbeSetup.reference_modulus_pa`): the soft body's mass, the
  pads' mass and the pads' viscous term are all multiplied by ``E / reference_modulus_pa``
  (`ProbeSetup.stiffness_scale`).  With stiffness, inertia and damping scaled alike the
  squeeze is the same dynamic system as that of a body at the reference modulus (same
  time scales, so the same 1 ms steps and settling), whose displacements are
  ``reference / E`` times as large: the FEM still measures the body, from foam to glass.
* **Force control**: the pads run under ``TORQUE_CONTROL`` with a viscous term,
  ``f = f_grip - c v``, the grip force ramped over ``grip_ramp_s``; the pads count as
  stopped when the mean of their distance over a window moves less than a tolerance,
  and that mean is the reading.  The palm, which only has to touch, runs under
  ``VELOCITY_CONTROL``.
* **Touch**: ``getContactPoints`` reports the palm's contact once a node is within the
  soft body's collision margin plus the rigid shape's margin of the palm,
  `TOUCH_LATENCY_STEPS` steps late; the reported height is corrected for both.
* ``loadSoftBody`` prints the mesh statistics with C ``printf`` on file descriptor 1;
  it is silenced here so that ``--json`` output stays one JSON object.

Frame: the probe scene's own, z up, table top at z = 0, object centred on the z axis,
pads squeezing along x (the object's x axis: a box's ``size_mm[0]``, any diameter of a
round object).  SI units throughout.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Protocol

import numpy as np

from bootstrap.errors import ControlError
from bootstrap.sim.bullet import connect, pybullet
from bootstrap.sim.tetmesh import GripPatch, ShapeSpec, TetMesh, boundary_nodes, mesh_for, tetra_volumes, write_vtk
from bootstrap.surfaces import SURFACES

RIGID_COLLISION_MARGIN_M = 0.001
"""PyBullet's default collision margin of a created rigid shape (m); touch offset."""

PROBE_MODULUS_RANGE_PA = (1.0e4, 1.0e12)
"""About the Young's moduli (Pa) the probe measures at the catalog's sizes (docs/decisions.md,
"Simulation"): much softer, 25 N squeezes a body flat (its mesh inverts)."""

SPHERE_MIN_MODULUS_PA = 5.0e4
"""About the softest sphere, or tube with thin walls, the probe measures (Pa): the pads pinch it through."""


def _measurable_range() -> str:
    """The moduli the probe measures, as the failures of a squeeze state them."""
    low, high = (_sci(e) for e in PROBE_MODULUS_RANGE_PA)
    return f"the probe measures bodies from about {low} Pa (spheres and thin walls from about {_sci(SPHERE_MIN_MODULUS_PA)} Pa) to {high} Pa"


NEARLY_INCOMPRESSIBLE_POISSON = 0.49
"""Poisson ratios above this make the Neo-Hookean body's lambda so large that the probe's FEM
collapses (an 80 mm cube at 1e5 Pa: measured at 0.49, collapsed at 0.499)."""


def _poisson_note(poisson_ratio: float) -> str:
    """What a failed squeeze says of a Poisson ratio above `NEARLY_INCOMPRESSIBLE_POISSON` (empty below it)."""
    if poisson_ratio <= NEARLY_INCOMPRESSIBLE_POISSON:
        return ""
    return (f" or too nearly incompressible (poisson_ratio = {poisson_ratio:g}; the probe's FEM holds up to about "
            f"{NEARLY_INCOMPRESSIBLE_POISSON:g})")


TOUCH_LATENCY_STEPS = 2
"""Steps between the palm crossing the contact distance and ``getContactPoints``
reporting the contact (measured: the reading is low by exactly two steps of travel at
0.001 to 0.04 mm per step)."""


class MaterialSpec(ShapeSpec, Protocol):
    """What the scene needs of a catalog object (see `bootstrap.catalog.ObjectSpec`)."""

    id: str
    mass_kg: float
    youngs_modulus_pa: float
    poisson_ratio: float


@dataclass(frozen=True)
class ProbeSetup:
    """The probe's hand, controller and numerics (one setup for every object).

    Attributes
    ----------
    pad_size_mm : (float, float)
        Fingertip pad extent across the squeeze direction (y) and vertically (z), mm.
    pad_thickness_mm : float
        Pad thickness along the squeeze direction (visual only; distances are between
        the pads' inner faces).
    pad_mass_kg : float
        Mass of each pad's link.
    pad_damping_n_s_m : float
        Viscous term c of the pads' force control ``f = f_grip - c v`` (N s/m).
    grip_depth_mm : float
        Surface nodes inside a pad's footprint and within this distance of its plane
        are grasped (a fingertip conforms to a round object).
    support_depth_mm : float
        Nodes within this distance of the object's bottom stand fixed on the table.
    palm_size_mm : float
        Side of the square palm plate that touches the object's top.
    palm_start_mm : float
        Height of the palm's surface above the table before it descends (above the
        catalog's safe height range, so it never starts inside an object).
    palm_fast_speed_m_s, palm_slow_speed_m_s : float
        Speeds of the first approach and, after backing off ``palm_backoff_mm``, of the
        final approach whose step sets the touch resolution (speed x time step).
    timestep_s : float
        Physics time step (s).
    max_nodes_per_axis : int
        Mesh resolution (`bootstrap.sim.tetmesh.mesh_for`).
    neo_hookean_damping : float
        ``NeoHookeanDamping`` of ``loadSoftBody`` (module docstring).
    collision_margin_m : float
        The soft body's collision margin (m).
    settle_window_steps : int
        The pads have stopped when the mean of their distance over the last ``window``
        steps differs from the mean over the window before by less than
        ``settle_speed_m_s * window * timestep``.
    settle_speed_m_s : float
        Mean closing speed (m/s) below which the pads count as stopped.
    max_squeeze_steps : int
        Steps after which a squeeze whose pads still move raises `ControlError`.
    grip_ramp_s : float
        Time over which the grip force ramps from its last value to a new one (s).
    inertia_scale : float
        Factor on the soft body's mass (module docstring: mass scaling).
    reference_modulus_pa : float
        The stiffest Young's modulus (Pa) the numerics above are set for (the shipped
        catalog's moduli lie below it); a stiffer body is simulated with
        `stiffness_scale` (module docstring: stiff bodies).
    """

    pad_size_mm: tuple[float, float] = (50.0, 50.0)
    pad_thickness_mm: float = 10.0
    pad_mass_kg: float = 0.05
    pad_damping_n_s_m: float = 20.0
    grip_depth_mm: float = 12.0
    support_depth_mm: float = 8.0
    palm_size_mm: float = 160.0
    palm_start_mm: float = 160.0
    palm_fast_speed_m_s: float = 1.0
    palm_slow_speed_m_s: float = 0.04
    palm_backoff_mm: float = 2.0
    timestep_s: float = 1.0 / 1000.0
    max_nodes_per_axis: int = 5
    neo_hookean_damping: float = 0.001
    collision_margin_m: float = 0.002
    settle_window_steps: int = 50
    settle_speed_m_s: float = 1.0e-4
    max_squeeze_steps: int = 3000
    grip_ramp_s: float = 0.1
    inertia_scale: float = 10.0
    reference_modulus_pa: float = 2.0e5

    def stiffness_scale(self, youngs_modulus_pa: float) -> float:
        """Factor on the body's mass and the pads' mass and damping for a body of this modulus (>= 1)."""
        return max(1.0, youngs_modulus_pa / self.reference_modulus_pa)

    @property
    def patch(self) -> GripPatch:
        """The pads' footprint as the mesher takes it (m)."""
        return GripPatch(self.pad_size_mm[0] / 1000.0, self.pad_size_mm[1] / 1000.0)


def lame_parameters(youngs_modulus_pa: float, poisson_ratio: float) -> tuple[float, float]:
    """Lame parameters (mu, lambda) in Pa from Young's modulus and Poisson ratio.

    ``mu = E / (2 (1 + nu))``, ``lambda = E nu / ((1 + nu)(1 - 2 nu))``.

    Raises
    ------
    ValueError
        E not > 0 or nu outside [0, 0.5).
    """
    if not youngs_modulus_pa > 0:
        raise ValueError(f"youngs_modulus_pa = {youngs_modulus_pa}: must be > 0")
    if not 0.0 <= poisson_ratio < 0.5:
        raise ValueError(f"poisson_ratio = {poisson_ratio}: must be in [0, 0.5)")
    mu = youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio))
    lam = youngs_modulus_pa * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio))
    return mu, lam


def _sci(value: float) -> str:
    """A modulus for a message: ``1e4``, ``5e4``, ``1e12``."""
    mantissa, exponent = f"{value:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence C-level writes to file descriptor 1 (``loadSoftBody`` printf's statistics).

    Works on the descriptor, not on ``sys.stdout``: the C library writes to fd 1 whatever
    Python's ``sys.stdout`` is, and its buffer is flushed before fd 1 is restored.
    """
    fd = 1
    try:
        saved = os.dup(fd)
    except OSError:  # no fd 1 at all: nothing to protect
        yield
        return
    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


class SoftBodyProbeScene:
    """Deformable world with the object standing on the table and the probing hand.

    Parameters
    ----------
    spec : MaterialSpec
        Catalog object (shape, size, mass, Young's modulus, Poisson ratio).
    setup : ProbeSetup
    gui : bool
        Open the PyBullet viewer instead of running headless (DIRECT).

    Notes
    -----
    Use as a context manager, or call `close`.  `steps` counts physics steps.
    """

    def __init__(
        self,
        spec: MaterialSpec,
        setup: ProbeSetup = ProbeSetup(),
        gui: bool = False,
    ) -> None:
        self.spec = spec
        self.setup = setup
        self.steps = 0
        self.mu_pa, self.lambda_pa = lame_parameters(spec.youngs_modulus_pa, spec.poisson_ratio)
        self.scale = setup.stiffness_scale(spec.youngs_modulus_pa)
        self.mesh: TetMesh = mesh_for(spec, setup.max_nodes_per_axis, setup.patch)
        if not np.all(np.abs(tetra_volumes(self.mesh.nodes, self.mesh.tetras)) > 0.0):
            # Sizes of 1e-300 mm underflow to tetrahedra of no volume, on which loadSoftBody segfaults.
            raise ControlError(
                f"probe of {spec.id}: the object is too small to mesh (size_mm = {list(spec.size_mm)}): "
                "its tetrahedra have no volume"
            )
        self._client = connect(gui, (0.35, 30, -25, (0.0, 0.0, 0.05)))
        self._pads: int | None = None
        self._grip_force_n = 0.0
        self.grasped_nodes: tuple[np.ndarray, ...] = ()
        try:
            self._build()
        except Exception:
            self.close()
            raise

    # ----------------------------------------------------------------- scene
    def _build(self) -> None:
        cid, setup, spec = self._client, self.setup, self.spec
        pybullet.resetSimulation(pybullet.RESET_USE_DEFORMABLE_WORLD, physicsClientId=cid)
        pybullet.setTimeStep(setup.timestep_s, physicsClientId=cid)
        # No gravity: see the module docstring (the object's weight would ring for seconds).
        pybullet.setGravity(0, 0, 0, physicsClientId=cid)
        table_half = [0.25, 0.25, 0.02]
        table_visual = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=table_half, rgbaColor=list(SURFACES["wood"].rgba), physicsClientId=cid
        )
        self.table = pybullet.createMultiBody(0, -1, table_visual, basePosition=[0, 0, -0.02], physicsClientId=cid)
        with tempfile.TemporaryDirectory(prefix="wipe-bootstrap-probe-") as tmp:
            path = write_vtk(self.mesh, Path(tmp) / f"{spec.id}.vtk", title=f"{spec.id} probe mesh")
            with _quiet_stdout():
                self.body = pybullet.loadSoftBody(
                    str(path),
                    basePosition=[0, 0, 0],
                    scale=1.0,
                    mass=spec.mass_kg * setup.inertia_scale * self.scale,
                    useNeoHookean=1,
                    NeoHookeanMu=self.mu_pa,
                    NeoHookeanLambda=self.lambda_pa,
                    NeoHookeanDamping=setup.neo_hookean_damping,
                    collisionMargin=setup.collision_margin_m,
                    useSelfCollision=0,
                    frictionCoeff=0.5,
                    physicsClientId=cid,
                )
        depth = setup.support_depth_mm / 1000.0
        nodes = self.mesh.nodes
        self.support_nodes = np.flatnonzero(nodes[:, 2] <= nodes[:, 2].min() + depth)
        for node in self.support_nodes:
            pybullet.createSoftBodyAnchor(self.body, int(node), -1, -1, physicsClientId=cid)
        # The palm: a plate on a vertical prismatic joint (positive = downwards).
        half = setup.palm_size_mm / 2000.0
        thickness = 0.005
        palm_shape = pybullet.createCollisionShape(
            pybullet.GEOM_BOX, halfExtents=[half, half, thickness], physicsClientId=cid
        )
        palm_visual = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=[half, half, thickness], rgbaColor=[0.3, 0.3, 0.35, 0.6], physicsClientId=cid
        )
        self._palm_base_z = setup.palm_start_mm / 1000.0 + thickness
        self.palm = pybullet.createMultiBody(
            0,
            -1,
            -1,
            basePosition=[0, 0, self._palm_base_z],
            linkMasses=[0.1],
            linkCollisionShapeIndices=[palm_shape],
            linkVisualShapeIndices=[palm_visual],
            linkPositions=[[0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]],
            linkParentIndices=[0],
            linkJointTypes=[pybullet.JOINT_PRISMATIC],
            linkJointAxis=[[0, 0, -1]],
            physicsClientId=cid,
        )
        self._palm_thickness = thickness

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if self._client >= 0:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = -1

    def __enter__(self) -> "SoftBodyProbeScene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def step(self) -> None:
        """One physics step."""
        pybullet.stepSimulation(physicsClientId=self._client)
        self.steps += 1

    def node_positions(self) -> np.ndarray:
        """Current node positions (m), shape (n, 3), scene frame (for tests and views)."""
        data = pybullet.getMeshData(
            self.body, -1, flags=pybullet.MESH_DATA_SIMULATION_MESH, physicsClientId=self._client
        )
        return np.asarray(data[1], dtype=float)

    # ----------------------------------------------------------------- palm
    def _palm_surface_z(self) -> float:
        travel = pybullet.getJointState(self.palm, 0, physicsClientId=self._client)[0]
        return self._palm_base_z - travel - self._palm_thickness

    def _palm_touching(self) -> bool:
        return bool(pybullet.getContactPoints(self.palm, self.body, physicsClientId=self._client))

    def _move_palm(self, speed_m_s: float, until_touch: bool, max_steps: int) -> bool:
        for _ in range(max_steps):
            pybullet.setJointMotorControl2(
                self.palm, 0, pybullet.VELOCITY_CONTROL, targetVelocity=speed_m_s, force=100.0,
                physicsClientId=self._client,
            )
            self.step()
            if self._palm_touching() == until_touch:
                return True
        return False

    def touch_top(self) -> float:
        """Lower the palm until it touches the object; its surface height (m above the table).

        A fast approach finds the object, the palm backs off and approaches again
        slowly; the first step with a palm contact ends it.  The palm then returns to
        its start height.

        Raises
        ------
        ControlError
            The palm reaches the table without touching anything, or cannot back off.
        """
        setup = self.setup
        dt = setup.timestep_s
        start = setup.palm_start_mm / 1000.0
        fast_steps = int(math.ceil(start / (setup.palm_fast_speed_m_s * dt))) + 1
        if not self._move_palm(setup.palm_fast_speed_m_s, until_touch=True, max_steps=fast_steps):
            raise ControlError(f"probe of {self.spec.id}: the palm reached the table without touching the object")
        backoff_steps = int(math.ceil(setup.palm_backoff_mm / 1000.0 / (setup.palm_fast_speed_m_s * dt)))
        for _ in range(backoff_steps):
            pybullet.setJointMotorControl2(
                self.palm, 0, pybullet.VELOCITY_CONTROL, targetVelocity=-setup.palm_fast_speed_m_s, force=100.0,
                physicsClientId=self._client,
            )
            self.step()
        if not self._move_palm(0.0, until_touch=False, max_steps=50):
            raise ControlError(f"probe of {self.spec.id}: the palm cannot back off the object's top")
        slow_steps = int(math.ceil(3 * setup.palm_backoff_mm / 1000.0 / (setup.palm_slow_speed_m_s * dt)))
        if not self._move_palm(setup.palm_slow_speed_m_s, until_touch=True, max_steps=slow_steps):
            raise ControlError(f"probe of {self.spec.id}: the palm lost the object's top on its slow approach")
        overshoot = TOUCH_LATENCY_STEPS * setup.palm_slow_speed_m_s * dt
        height = self._palm_surface_z() + overshoot - setup.collision_margin_m - RIGID_COLLISION_MARGIN_M
        pybullet.resetJointState(self.palm, 0, 0.0, 0.0, physicsClientId=self._client)
        pybullet.setJointMotorControl2(
            self.palm, 0, pybullet.VELOCITY_CONTROL, targetVelocity=0.0, force=100.0, physicsClientId=self._client
        )
        return height

    # ----------------------------------------------------------------- pads
    def grasp(self, height_m: float) -> float:
        """Close the fingertip pads on the object's sides, centred at ``height_m``.

        The pads' inner faces are placed on the object's outermost nodes along x and
        the surface nodes under each pad are attached to it (module docstring).

        Returns
        -------
        float
            The distance between the pads' inner faces (m), the object's width there.

        Raises
        ------
        ControlError
            A pad finds no node to grasp.
        """
        if self._pads is not None:
            raise ControlError(f"probe of {self.spec.id}: the pads already hold the object")
        cid, setup = self._client, self.setup
        nodes = self.node_positions()
        half_across = setup.pad_size_mm[0] / 2000.0
        half_vertical = setup.pad_size_mm[1] / 2000.0
        depth = setup.grip_depth_mm / 1000.0
        # A pad centred on the measured height must still take the rows the mesher put on
        # its nominal edges: allow a millimetre of slack.
        slack = 0.001
        on_surface = np.zeros(len(nodes), dtype=bool)
        on_surface[boundary_nodes(self.mesh.tetras)] = True
        in_footprint = (
            on_surface
            & (np.abs(nodes[:, 1]) <= half_across + slack)
            & (np.abs(nodes[:, 2] - height_m) <= half_vertical + slack)
        )
        thickness = setup.pad_thickness_mm / 1000.0
        shape_half = [thickness / 2, half_across, half_vertical]
        visual = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=shape_half, rgbaColor=[0.2, 0.4, 0.8, 1], physicsClientId=cid
        )
        faces, grasped = [], []
        for side in (-1.0, 1.0):
            face = float(side * np.max(side * nodes[:, 0]))
            faces.append(face)
            grasped.append(np.flatnonzero(in_footprint & (side * (nodes[:, 0] - face) >= -depth)))
        if any(len(group) == 0 for group in grasped):
            raise ControlError(f"probe of {self.spec.id}: a pad found no surface node to grasp")
        self._pad_face_x = tuple(faces)
        self._pads = pybullet.createMultiBody(
            0,
            -1,
            -1,
            basePosition=[0, 0, height_m],
            linkMasses=[setup.pad_mass_kg * self.scale] * 2,
            linkCollisionShapeIndices=[-1, -1],
            linkVisualShapeIndices=[visual, visual],
            linkPositions=[[faces[0] - thickness / 2, 0, 0], [faces[1] + thickness / 2, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0],
            linkJointTypes=[pybullet.JOINT_PRISMATIC] * 2,
            # Positive joint travel closes each pad (towards the object's centre).
            linkJointAxis=[[1, 0, 0], [-1, 0, 0]],
            physicsClientId=cid,
        )
        for joint in (0, 1):
            pybullet.setJointMotorControl2(self._pads, joint, pybullet.VELOCITY_CONTROL, force=0.0, physicsClientId=cid)
            pybullet.changeDynamics(
                self._pads, joint, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=cid
            )
        for joint, group in enumerate(grasped):
            for node in group:
                pybullet.createSoftBodyAnchor(self.body, int(node), self._pads, joint, physicsClientId=cid)
        self.grasped_nodes = tuple(grasped)
        return self.pad_distance()

    def pad_distance(self) -> float:
        """Distance between the pads' inner faces (m), from the joint positions."""
        if self._pads is None:
            raise ControlError(f"probe of {self.spec.id}: the pads do not hold the object")
        states = pybullet.getJointStates(self._pads, [0, 1], physicsClientId=self._client)
        width = self._pad_face_x[1] - self._pad_face_x[0]
        return width - states[0][0] - states[1][0]

    def squeeze(self, grip_force_n: float) -> float:
        """Push both pads with ``grip_force_n`` until they stop; their distance (m).

        Raises
        ------
        ControlError
            The pads still move after ``max_squeeze_steps`` steps, or the soft body
            collapsed (distance not finite or below zero).
        """
        if self._pads is None:
            raise ControlError(f"probe of {self.spec.id}: grasp before squeezing")
        cid, setup = self._client, self.setup
        window = setup.settle_window_steps
        tolerance = setup.settle_speed_m_s * window * setup.timestep_s
        damping = setup.pad_damping_n_s_m * self.scale
        ramp_steps = max(1, int(round(setup.grip_ramp_s / setup.timestep_s)))
        start_force = self._grip_force_n
        history: list[float] = []
        for step in range(setup.max_squeeze_steps):
            # The grip force ramps from the last one to the new one: a step change rings.
            force = start_force + (grip_force_n - start_force) * min(1.0, (step + 1) / ramp_steps)
            self._grip_force_n = force
            states = pybullet.getJointStates(self._pads, [0, 1], physicsClientId=cid)
            forces = [force - damping * state[1] for state in states]
            pybullet.setJointMotorControlArray(
                self._pads, [0, 1], pybullet.TORQUE_CONTROL, forces=forces, physicsClientId=cid
            )
            self.step()
            distance = self.pad_distance()
            if not math.isfinite(distance) or distance <= 0.0:
                raise ControlError(
                    f"probe of {self.spec.id}: the soft body (E = {self.spec.youngs_modulus_pa:.3g} Pa) collapsed "
                    f"under {grip_force_n:g} N (pad distance {distance:.3g} m), too soft for its size"
                    f"{_poisson_note(self.spec.poisson_ratio)}: {_measurable_range()}"
                )
            history.append(distance)
            # Stopped: the mean distance over the last window moved less than the
            # tolerance from the window before; the reading is that mean, which also
            # averages out the soft body's lightly damped ringing (+-0.05 mm).
            if step + 1 >= ramp_steps + 2 * window:
                latest = sum(history[-window:]) / window
                before = sum(history[-2 * window : -window]) / window
                if abs(latest - before) < tolerance:
                    return latest
        raise ControlError(
            f"probe of {self.spec.id}: the pads still move after {setup.max_squeeze_steps} steps at {grip_force_n:g} N "
            f"(E = {self.spec.youngs_modulus_pa:.3g} Pa): the body keeps yielding, too soft or too thin to hold"
            f"{_poisson_note(self.spec.poisson_ratio)}; "
            f"{_measurable_range()}"
        )

