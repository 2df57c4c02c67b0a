"""The ARMAR-like right arm as a URDF, written from the Simox ARMAR-III model.

Kinematics, joint limits and masses come from Simox's ``ArmarIII-RightArm.xml``
(standard DH per joint, mm and degrees; see DESIGN.md).  Each Simox node applies its
DH transforms and then rotates about its local z axis, which is exactly a URDF
revolute joint with ``axis = 0 0 1`` whose origin is the product of the node's DH
transforms.  The generator below does that product, so the URDF's forward kinematics
equal the Simox model's.

The frames follow ARMAR's convention: x to the robot's right, y forward, z up.  In the
zero configuration the upper arm hangs down (tilted 15 degrees outward), the elbow is
bent 90 degrees and the forearm points forward; the end frame ("flange", after
Wrist 2 and the force/torque sensor) then has its z axis forward along the hand and its
x axis pointing down through the palm.  The held object hangs below the palm with its
bottom face horizontal; its height axis is the flange's -x.

This module is pure (numpy, scipy): it writes XML text; `sim.world` loads it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from bootstrap.shapes import Shape

ARM_JOINT_NAMES = (
    "shoulder_1",
    "shoulder_2",
    "upperarm",
    "elbow",
    "underarm",
    "wrist_1",
    "wrist_2",
)

# Limits in degrees, masses in kg (Simox ArmarIII-RightArm.xml).
JOINT_LIMITS_DEG = (
    (-106.94, 80.0),
    (-13.85, 94.62),
    (-108.11, 73.94),
    (-114.58, 55.0),
    (-69.65, 108.25),
    (-29.18, 29.88),
    (-30.9, 50.87),
)
LINK_MASSES_KG = (3.65, 2.5, 1.55685, 1.15744, 2.26566, 1.29945, 0.2)
MAX_JOINT_SPEED_RAD_S = 1.0
JOINT_EFFORT_NM = (150.0, 150.0, 100.0, 80.0, 40.0, 30.0, 30.0)

# (a_mm, d_mm, theta_deg, alpha_deg) per DH transform, per Simox node.  Index 0 is the
# "Right Arm Base" (fixed), 1..7 the revolute joints, 8 "EndArmR" (the flange, fixed).
SIMOX_DH: tuple[tuple[tuple[float, float, float, float], ...], ...] = (
    ((0, 0, -90, 90),),
    ((0, 0, 90, 0),),
    ((0, 0, 0, 90), (0, 0, 105, 0)),
    ((0, 0, 0, 90), (0, 0, -90, 0)),
    ((20, -310, 0, 90), (0, 0, 90, 0)),
    ((0, 7.5, 0, -90), (0, 0, 90, 0)),
    ((0, -240, 0, -90), (0, 0, -90, 0)),
    ((0, 0, 0, -90), (0, 0, -90, 0)),
    ((0, 0, 0, 90),),
)

# Hand geometry in the flange frame (x down through the palm, z forward along the hand).
HAND_LENGTH_M = 0.14
HAND_WIDTH_M = 0.09
PALM_THICKNESS_M = 0.04
HAND_MASS_KG = 0.8
# Where the held object's top face sits in the flange frame: below the palm, at the
# middle of the hand's length.
OBJECT_MOUNT_IN_FLANGE_M = np.array([PALM_THICKNESS_M / 2 + 0.005, 0.0, 0.075])

# Flange orientation that keeps the held object level: x straight down, z forward.
LEVEL_FLANGE_MATRIX = np.array(
    [
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
    ]
)


class ShapeSpec(Protocol):
    """What the URDF writer needs of a catalog object (see `bootstrap.catalog`)."""

    shape: Shape
    size_mm: Sequence[float]
    mass_kg: float
    height_m: float


def dh_matrix(a_m: float, d_m: float, theta_rad: float, alpha_rad: float) -> np.ndarray:
    """Homogeneous transform (4, 4) of one standard DH step: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, a_m * ct],
            [st, ct * ca, -ct * sa, a_m * st],
            [0.0, sa, ca, d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def node_transforms() -> list[np.ndarray]:
    """The fixed transform (4, 4) of each Simox node, in metres, parent to joint frame."""
    out = []
    for steps in SIMOX_DH:
        transform = np.eye(4)
        for a_mm, d_mm, theta_deg, alpha_deg in steps:
            transform = transform @ dh_matrix(
                a_mm / 1000.0, d_mm / 1000.0, np.radians(theta_deg), np.radians(alpha_deg)
            )
        out.append(transform)
    return out


def forward_kinematics(q_rad: Sequence[float]) -> np.ndarray:
    """Flange pose (4, 4) in the arm-base frame for joint angles ``q_rad`` (7,)."""
    transforms = node_transforms()
    pose = transforms[0]
    for joint, transform in enumerate(transforms[1:8]):
        pose = pose @ transform @ dh_matrix(0.0, 0.0, q_rad[joint], 0.0)
    return pose @ transforms[8]


def _origin(transform: np.ndarray) -> str:
    xyz = " ".join(f"{v:.6f}" for v in transform[:3, 3])
    with warnings.catch_warnings():
        # Pitch of +-90 degrees is a valid URDF rpy; scipy only warns that yaw is folded into roll.
        warnings.simplefilter("ignore", UserWarning)
        angles = Rotation.from_matrix(transform[:3, :3]).as_euler("xyz")
    rpy = " ".join(f"{v:.6f}" for v in angles)
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _box_inertia(mass: float, size: Sequence[float]) -> str:
    x, y, z = size
    ixx = mass * (y * y + z * z) / 12
    iyy = mass * (x * x + z * z) / 12
    izz = mass * (x * x + y * y) / 12
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _segment_link(name: str, mass: float, end: np.ndarray | None, radius: float, collide: bool) -> str:
    """A link drawn as a cylinder from its frame origin to ``end`` (3,), in its own frame."""
    if end is None or np.linalg.norm(end) < 1e-6:
        size = (2 * radius, 2 * radius, 2 * radius)
        geometry = f'<sphere radius="{radius:.4f}"/>'
        centre = np.zeros(3)
        rotation = np.eye(3)
        length = 0.0
    else:
        length = float(np.linalg.norm(end))
        size = (2 * radius, 2 * radius, length)
        geometry = f'<cylinder radius="{radius:.4f}" length="{length:.4f}"/>'
        centre = end / 2
        axis = end / length
        rotation = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])[0].as_matrix()
    frame = np.eye(4)
    frame[:3, :3] = rotation
    frame[:3, 3] = centre
    inertial_frame = np.eye(4)
    inertial_frame[:3, 3] = centre
    collision = f"<collision>{_origin(frame)}<geometry>{geometry}</geometry></collision>" if collide else ""
    return (
        f'<link name="{name}">'
        f'<inertial>{_origin(inertial_frame)}<mass value="{mass}"/>{_box_inertia(mass, size)}</inertial>'
        f'<visual>{_origin(frame)}<geometry>{geometry}</geometry><material name="arm"/></visual>'
        f"{collision}</link>"
    )


def object_geometry_xml(spec: ShapeSpec, placement: np.ndarray | None = None) -> list[str]:
    """URDF <visual> and <collision> elements of a held object, from `Shape.collision_parts`.

    The object's frame has z up along its height, origin at its bottom face's centre;
    ``placement`` (4, 4), if given, moves the object within that frame (a grasp offset,
    `bootstrap.sim.grasp.GraspOffset.matrix`).
    """
    xml = []
    for part in spec.shape.collision_parts(spec.size_mm):
        if part.primitive == "box":
            geometry = '<box size="{:.5f} {:.5f} {:.5f}"/>'.format(*part.dims_m)
        elif part.primitive == "cylinder":
            geometry = '<cylinder radius="{:.5f}" length="{:.5f}"/>'.format(*part.dims_m)
        else:
            geometry = '<sphere radius="{:.5f}"/>'.format(*part.dims_m)
        frame = np.eye(4)
        frame[:3, :3] = Rotation.from_euler("z", part.yaw_rad).as_matrix()
        frame[:3, 3] = np.asarray(part.centre_m)
        if placement is not None:
            frame = placement @ frame
        if part.role in ("both", "visual"):
            xml.append(f'<visual>{_origin(frame)}<geometry>{geometry}</geometry><material name="object"/></visual>')
        if part.role in ("both", "collision"):
            xml.append(f"<collision>{_origin(frame)}<geometry>{geometry}</geometry></collision>")
    return xml


def contact_points_per_body(spec: ShapeSpec) -> int:
    """How many contact points Bullet keeps for the object's bottom on a plane.

    Bullet keeps at most 4 points per manifold, one manifold per collision shape: a
    flat box face gives 4, a sphere 1, so the cylinder's star and the tube's ring of
    boxes give 4 per box.  Contact stiffness acts per point, so the total stiffness is
    split by this count.
    """
    parts = [p for p in spec.shape.collision_parts(spec.size_mm) if p.role in ("both", "collision")]
    return sum(1 if part.primitive == "sphere" else 4 for part in parts)


def tool_in_flange(height_m: float) -> np.ndarray:
    """Transform (4, 4) from the flange to the bottom centre of a held object of ``height_m``.

    The object frame has z up (flange -x), x forward (flange z), origin at the bottom face.
    """
    transform = np.eye(4)
    # object z (up) = flange -x; object x = flange z (forward); object y = z cross x.
    transform[:3, :3] = np.column_stack(([0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]))
    transform[:3, 3] = OBJECT_MOUNT_IN_FLANGE_M + np.array([height_m, 0.0, 0.0])
    return transform


def flange_to_object_bottom(spec: ShapeSpec) -> np.ndarray:
    """Transform (4, 4) from the flange frame to the held object's frame (bottom centre, z up)."""
    return tool_in_flange(spec.height_m)


@dataclass(frozen=True)
class ArmMount:
    """Where the arm base (the shoulder centre) stands in the world, metres."""

    shoulder_xyz_m: tuple[float, float, float]


def arm_urdf(spec: ShapeSpec | None, mount: ArmMount, grasp: np.ndarray | None = None) -> str:
    """URDF text of torso + 7-DoF arm + F/T sensor joint + hand (+ held object).

    PyBullet's joint indices (the torso is the base link, so it has no joint): 0..6 the
    arm joints of `ARM_JOINT_NAMES`, 7 the wrist force/torque sensor joint (fixed, Wrist 2
    -> hand), 8 the hand->object mount (fixed), when an object is held; joint i moves link i.

    The mount joint always puts the object link's frame at the nominal grasp, where the
    robot believes the object is (its TCP); ``grasp`` (4, 4), a transform in that frame,
    moves the object's geometry and mass within the link to where it really sits.
    """
    transforms = node_transforms()
    shoulder = np.asarray(mount.shoulder_xyz_m)
    links = [
        '<material name="arm"><color rgba="0.75 0.75 0.78 1"/></material>'
        '<material name="torso"><color rgba="0.35 0.35 0.4 1"/></material>'
        '<material name="object"><color rgba="0.95 0.8 0.2 1"/></material>'
        '<material name="hand"><color rgba="0.3 0.3 0.3 1"/></material>'
    ]
    torso_frame = np.eye(4)
    torso_frame[:3, 3] = [-0.23, -0.05, -shoulder[2] / 2 + 0.05]
    links.append(
        '<link name="torso">'
        '<inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
        f'<visual>{_origin(torso_frame)}<geometry><box size="0.40 0.30 {shoulder[2] + 0.1:.3f}"/></geometry><material name="torso"/></visual>'
        "</link>"
    )
    joints = []
    mount_frame = np.eye(4)
    mount_frame[:3, 3] = shoulder
    parent = "torso"
    offset = mount_frame @ transforms[0] @ transforms[1]
    radii = (0.06, 0.055, 0.05, 0.045, 0.045, 0.04, 0.035)
    for index, name in enumerate(ARM_JOINT_NAMES):
        child = f"{name}_link"
        lo, hi = np.radians(JOINT_LIMITS_DEG[index])
        joints.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'{_origin(offset)}<axis xyz="0 0 1"/>'
            f'<limit lower="{lo:.6f}" upper="{hi:.6f}" effort="{JOINT_EFFORT_NM[index]}" velocity="{MAX_JOINT_SPEED_RAD_S}"/>'
            '<dynamics damping="0.5" friction="0"/></joint>'
        )
        nxt = transforms[index + 2]
        # The segment to the next joint's origin, drawn in this link's frame.
        end = nxt[:3, 3] if index < 6 else None
        collide = name in ("elbow", "underarm")
        links.append(_segment_link(child, LINK_MASSES_KG[index], end, radii[index], collide))
        parent = child
        offset = nxt
    hand_box = np.eye(4)
    hand_box[:3, 3] = [0.0, 0.0, HAND_LENGTH_M / 2]
    links.append(
        '<link name="hand">'
        f'<inertial>{_origin(hand_box)}<mass value="{HAND_MASS_KG}"/>'
        f"{_box_inertia(HAND_MASS_KG, (PALM_THICKNESS_M, HAND_WIDTH_M, HAND_LENGTH_M))}</inertial>"
        f'<visual>{_origin(hand_box)}<geometry><box size="{PALM_THICKNESS_M} {HAND_WIDTH_M} {HAND_LENGTH_M}"/></geometry><material name="hand"/></visual>'
        "</link>"
    )
    joints.append(
        '<joint name="wrist_ft_sensor" type="fixed"><parent link="wrist_2_link"/><child link="hand"/>'
        f"{_origin(transforms[8])}</joint>"
    )
    if spec is not None:
        mount_transform = flange_to_object_bottom(spec)
        inertial = np.eye(4)
        inertial[:3, 3] = [0, 0, spec.height_m / 2]
        if grasp is not None:
            inertial = grasp @ inertial
        size = np.asarray(spec.size_mm, float) / 1000.0
        extent = (size[0], size[0] if len(size) < 3 else size[1], spec.height_m)
        links.append(
            '<link name="held_object">'
            f'<inertial>{_origin(inertial)}<mass value="{spec.mass_kg}"/>{_box_inertia(spec.mass_kg, extent)}</inertial>'
            + "\n".join(object_geometry_xml(spec, grasp))
            + "</link>"
        )
        joints.append(
            '<joint name="object_mount" type="fixed"><parent link="hand"/><child link="held_object"/>'
            f"{_origin(mount_transform)}</joint>"
        )
    # One element per line: PyBullet's URDF reader silently corrupts attributes on
    # very long lines (seen here: a one-line file with a 10-box tube parsed wrong joint
    # origins; 7 boxes failed to parse).
    body = "\n".join(links + joints)
    return f'<?xml version="1.0"?>\n<robot name="armar_like_right_arm">\n{body}\n</robot>\n'

