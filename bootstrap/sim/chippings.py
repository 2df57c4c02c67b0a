"""A chopping board with glass chippings on it: the physical medium of collect and skim.

haptic-effect-inference Sec. IV-V: a sponge collects chippings of glass (2-6 mm) on a
chopping board, or skims them off its edge.  Here the chippings are a few hundred
small rigid spheres in the world's PyBullet client, pushed by the simulated contact;
their positions are the ground truth the haptic estimator is judged on (the robot
never reads them).  Everything takes the world's client id explicitly.

Modelling (the reasons and their figures are in docs/decisions.md, "Simulation"):

* **Chippings**: spheres with diameters drawn uniformly in the paper's 2-6 mm, quantised
  to 0.5 mm so that one collision shape serves many bodies, glass density; an angular
  damping of 1 makes them slide rather than roll, as angular chippings do.
* **No chipping-chipping contact**: they lie as a sparse single layer and interact only
  once pushed together at the tool's front, where they overlap instead of piling.
* **The tool's compressed skin**: the chippings collide not with the held object, which
  sinks about 3 cm into the board at 25 N, but with its compressed shape: a frame of
  2.5 mm capsules along the footprint's outline whose bottom follows the tool's bottom
  face but stays on the board while the tool is pressed into it.  It follows the held
  object's pose every physics step and collides with chippings only.
* **Collision filtering**: chippings collide with the board, the table and the skin;
  the skin's pairs with the arm's links are disabled one by one
  (``setCollisionFilterPair``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from bootstrap.sim.bullet import pybullet
from bootstrap.geometry import Footprint, FootprintKind, Region

GLASS_DENSITY_KG_M3 = 2500.0
STATIC_GROUP = 0x02  # PyBullet's default group of static bodies (the table)
BOARD_GROUP = 0x10
CHIPPING_GROUP = 0x20
SKIN_GROUP = 0x40


@dataclass(frozen=True)
class BoardSpec:
    """A chopping board lying on the table (world frame, m).

    The board is thicker than the held tool sinks into it at the nominal force
    (about 3 cm for the reference sponge), so the tool never reaches the table
    through it.
    """

    centre_xy_m: tuple[float, float]
    half_size_xy_m: tuple[float, float]
    thickness_m: float = 0.04
    friction: float = 0.5

    @property
    def region(self) -> Region:
        """The board's top face as (x_min, y_min, x_max, y_max) (m)."""
        (cx, cy), (hx, hy) = self.centre_xy_m, self.half_size_xy_m
        return (cx - hx, cy - hy, cx + hx, cy + hy)


@dataclass(frozen=True)
class ChippingSpec:
    """The chippings: how many, how large, where they are strewn (SI units)."""

    count: int = 300
    diameter_range_m: tuple[float, float] = (0.002, 0.006)
    diameter_step_m: float = 0.0005
    density_kg_m3: float = GLASS_DENSITY_KG_M3
    friction: float = 0.8
    spawn_region: Region = (0.0, 0.3, 0.1, 0.4)


@dataclass(frozen=True)
class SkinSpec:
    """The compressed tool shape the chippings collide with (see the module docstring)."""

    capsule_radius_m: float = 0.0025
    gap_m: float = 0.0005
    mass_kg: float = 1.0
    ring_segments: int = 8


def draw_chippings(rng: np.random.Generator, spec: ChippingSpec) -> tuple[np.ndarray, np.ndarray]:
    """Seeded chipping layout: x-y positions (N, 2) uniform over the spawn region (m) and radii (N,) (m).

    Diameters are uniform over ``diameter_range_m`` and rounded to ``diameter_step_m``.
    """
    x0, y0, x1, y1 = spec.spawn_region
    xy = np.column_stack([rng.uniform(x0, x1, spec.count), rng.uniform(y0, y1, spec.count)])
    low, high = spec.diameter_range_m
    diameters = np.round(rng.uniform(low, high, spec.count) / spec.diameter_step_m) * spec.diameter_step_m
    return xy, np.clip(diameters, low, high) / 2.0


def points_in_region(xy_m: np.ndarray, region: Sequence[float]) -> np.ndarray:
    """(N,) bool: points (N, 2) (m) inside the box ``(x_min, y_min, x_max, y_max)``, boundary included."""
    x0, y0, x1, y1 = region
    x, y = xy_m[:, 0], xy_m[:, 1]
    return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


def _skin_outline(footprint: Footprint, spec: SkinSpec) -> list[tuple[np.ndarray, float, float]]:
    """Capsules (centre (3,) in the skin frame, yaw of the axis (rad), length (m)) along the footprint's outline.

    The skin frame has its origin on the footprint's centre at the bottom, x along the
    footprint's own x axis (its yaw is applied by the pose).  A box gets one capsule
    per side, a disk or an annulus a regular polygon inscribed in the outer circle.
    """
    r = spec.capsule_radius_m
    if footprint.kind is FootprintKind.BOX:
        hx, hy = footprint.half_x_m - r, footprint.half_y_m - r
        return [
            (np.array([hx, 0.0, r]), math.pi / 2, 2 * hy),
            (np.array([-hx, 0.0, r]), math.pi / 2, 2 * hy),
            (np.array([0.0, hy, r]), 0.0, 2 * hx),
            (np.array([0.0, -hy, r]), 0.0, 2 * hx),
        ]
    n = spec.ring_segments
    apothem = (footprint.radius_m - r) * math.cos(math.pi / n)
    side = 2 * (footprint.radius_m - r) * math.sin(math.pi / n)
    out = []
    for k in range(n):
        angle = 2 * math.pi * (k + 0.5) / n
        out.append((np.array([apothem * math.cos(angle), apothem * math.sin(angle), r]), angle + math.pi / 2, side))
    return out


class ChippingBed:
    """Board, chippings and the tool's compressed skin in one PyBullet client.

    Parameters
    ----------
    client : the PyBullet client id of the world.
    board, chippings, skin : what to build.
    tool : the held tool's footprint (kind and size; centre and yaw are set each step).
    tool_friction : the held tool's friction coefficient (the skin's).
    table_top_z_m : height of the table top the board lies on (m).
    rng : generator of the chipping layout.
    exclude : (body, link) pairs that neither chippings nor skin may collide with (the
        arm and its held object).
    """

    def __init__(
        self,
        client: int,
        board: BoardSpec,
        chippings: ChippingSpec,
        tool: Footprint,
        tool_friction: float,
        table_top_z_m: float,
        rng: np.random.Generator,
        exclude: Sequence[tuple[int, int]] = (),
        skin: SkinSpec = SkinSpec(),
    ) -> None:
        self._client = client
        self.board_spec = board
        self.chipping_spec = chippings
        self.skin_spec = skin
        self.surface_z_m = table_top_z_m + board.thickness_m
        self.board = self._build_board(table_top_z_m)
        xy, self.radii_m = draw_chippings(rng, chippings)
        self.initial_xy_m = xy
        self.ids = self._build_chippings(xy, self.radii_m)
        self.skin = self._build_skin(tool, tool_friction)
        for body, link in exclude:
            for own in [*self.ids.tolist(), self.skin]:
                pybullet.setCollisionFilterPair(own, body, -1, link, 0, physicsClientId=client)
        self._skin_yaw: float | None = None
        self._skin_orientation: list[float] = [0.0, 0.0, 0.0, 1.0]

    # ------------------------------------------------------------------ build
    def _build_board(self, table_top_z_m: float) -> int:
        cid = self._client
        (cx, cy), (hx, hy) = self.board_spec.centre_xy_m, self.board_spec.half_size_xy_m
        half = [hx, hy, self.board_spec.thickness_m / 2]
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        visual = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=half, rgbaColor=[0.8, 0.65, 0.45, 1], physicsClientId=cid
        )
        body = pybullet.createMultiBody(
            0, shape, visual, basePosition=[cx, cy, table_top_z_m + half[2]], physicsClientId=cid
        )
        pybullet.changeDynamics(body, -1, lateralFriction=self.board_spec.friction, physicsClientId=cid)
        pybullet.setCollisionFilterGroupMask(body, -1, BOARD_GROUP, ~SKIN_GROUP, physicsClientId=cid)
        return body

    def _build_chippings(self, xy: np.ndarray, radii: np.ndarray) -> np.ndarray:
        cid = self._client
        spec = self.chipping_spec
        ids = np.zeros(len(radii), dtype=int)
        for radius in np.unique(radii):
            chosen = np.flatnonzero(radii == radius)
            shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=float(radius), physicsClientId=cid)
            visual = pybullet.createVisualShape(
                pybullet.GEOM_SPHERE, radius=float(radius), rgbaColor=[0.75, 0.9, 0.95, 1], physicsClientId=cid
            )
            mass = spec.density_kg_m3 * 4.0 / 3.0 * math.pi * float(radius) ** 3
            # Dropped from 0.1 mm above the board: at rest within a few steps.
            positions = [[float(x), float(y), self.surface_z_m + float(radius) + 1e-4] for x, y in xy[chosen]]
            created = pybullet.createMultiBody(
                mass, shape, visual, batchPositions=positions, useMaximalCoordinates=True, physicsClientId=cid
            )
            ids[chosen] = [created] if isinstance(created, int) else list(created)
        for body in ids.tolist():
            pybullet.changeDynamics(
                body,
                -1,
                lateralFriction=spec.friction,
                rollingFriction=0.0,
                spinningFriction=0.0,
                angularDamping=1.0,
                activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING,
                physicsClientId=cid,
            )
            pybullet.setCollisionFilterGroupMask(
                body, -1, CHIPPING_GROUP, BOARD_GROUP | STATIC_GROUP | SKIN_GROUP, physicsClientId=cid
            )
        return ids

    def _build_skin(self, tool: Footprint, friction: float) -> int:
        cid = self._client
        spec = self.skin_spec
        capsules = _skin_outline(tool, spec)
        # A capsule's axis is its local z: turn it into the x-y plane, then about z.
        frames = [pybullet.getQuaternionFromEuler([0.0, math.pi / 2, yaw]) for _, yaw, _ in capsules]
        shape = pybullet.createCollisionShapeArray(
            [pybullet.GEOM_CAPSULE] * len(capsules),
            radii=[spec.capsule_radius_m] * len(capsules),
            lengths=[length for _, _, length in capsules],
            collisionFramePositions=[centre.tolist() for centre, _, _ in capsules],
            collisionFrameOrientations=frames,
            physicsClientId=cid,
        )
        body = pybullet.createMultiBody(
            spec.mass_kg, shape, -1, basePosition=[0.0, 0.0, self.surface_z_m + 1.0], useMaximalCoordinates=True, physicsClientId=cid
        )
        pybullet.changeDynamics(
            body,
            -1,
            lateralFriction=friction,
            activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=cid,
        )
        pybullet.setCollisionFilterGroupMask(body, -1, SKIN_GROUP, CHIPPING_GROUP, physicsClientId=cid)
        return body

    # ---------------------------------------------------------------- physics
    def follow_tool(self, bottom_m: Sequence[float], yaw_rad: float, velocity_m_s: Sequence[float]) -> None:
        """Place the skin under the tool for the next physics step.

        ``bottom_m`` (3,) is the tool's bottom-face centre (the TCP), ``yaw_rad`` the
        angle of its footprint's x axis to world x, ``velocity_m_s`` (3,) its velocity;
        all world frame.  The skin's bottom is the tool's, but never below the board
        top (plus a gap): a tool pressed into the board is a sponge squashed on it.
        """
        x, y, z = (float(v) for v in bottom_m)
        on_board = z <= self.surface_z_m
        z_skin = max(z, self.surface_z_m) + self.skin_spec.gap_m
        if yaw_rad != self._skin_yaw:
            self._skin_yaw = yaw_rad
            self._skin_orientation = list(pybullet.getQuaternionFromEuler([0.0, 0.0, yaw_rad]))
        cid = self._client
        pybullet.resetBasePositionAndOrientation(self.skin, [x, y, z_skin], self._skin_orientation, physicsClientId=cid)
        vz = 0.0 if on_board else float(velocity_m_s[2])
        pybullet.resetBaseVelocity(
            self.skin, [float(velocity_m_s[0]), float(velocity_m_s[1]), vz], [0.0, 0.0, 0.0], physicsClientId=cid
        )

    # ------------------------------------------------------------------ truth
    def positions_m(self) -> np.ndarray:
        """Chipping centres (N, 3), world frame (m)."""
        cid = self._client
        return np.array([pybullet.getBasePositionAndOrientation(int(b), physicsClientId=cid)[0] for b in self.ids])

    def on_board(self, positions_m: np.ndarray | None = None) -> np.ndarray:
        """(N,) bool: chipping lying on the board's top (centre over the board, above its top face)."""
        positions = self.positions_m() if positions_m is None else positions_m
        return points_in_region(positions[:, :2], self.board_spec.region) & (positions[:, 2] >= self.surface_z_m)

    def fraction_on_board(self, positions_m: np.ndarray | None = None) -> float:
        """Share of all chippings still on the board (skim's 'remaining')."""
        return float(np.mean(self.on_board(positions_m)))

    def fraction_outside(self, region: Region, positions_m: np.ndarray | None = None) -> float:
        """Share of all chippings not lying on the board inside ``region`` (collect's 'remaining')."""
        positions = self.positions_m() if positions_m is None else positions_m
        inside = self.on_board(positions) & points_in_region(positions[:, :2], region)
        return float(1.0 - np.mean(inside))
