"""The shapes of wiping objects, each member carrying its geometry.

Frames and units: an object's own frame has z up along its height (the axis normal to
the table while wiping), origin at the centre of its bottom face; sizes come in mm as
the catalog writes them (`size_mm`) and every derived length is in metres.

One owner of "what a shape is": the catalog validates sizes with `Shape.size_axes`, the
world builds the held object's collision bodies from `Shape.collision_parts`, the dirt
field and the effect sensors place `Shape.footprint`, the compliance and the probe read
`Shape.point_contact` and the radii.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Sequence

from bootstrap.geometry import Footprint, FootprintKind

CYLINDER_STAR_BOXES = 3
"""Boxes in the star that a cylinder collides as (see `Shape.collision_parts`)."""
TUBE_RING_SEGMENTS = 6
"""Boxes in the ring that a tube collides as (see `Shape.collision_parts`)."""
FOOTPRINT_YAW_RAD = math.pi / 2
"""Yaw of the held object's x axis against the world x axis in the level grasp (object x = flange z = world +y)."""


@dataclass(frozen=True)
class CollisionPart:
    """One primitive of a held object's collision or visual geometry, object frame (m).

    ``primitive`` is "box" (``dims`` = full size x, y, z), "cylinder" (radius, length)
    or "sphere" (radius); ``centre_m`` (3,) and ``yaw_rad`` about z place it;
    ``role`` is "both", "collision" or "visual".
    """

    primitive: str
    dims_m: tuple[float, ...]
    centre_m: tuple[float, float, float]
    yaw_rad: float = 0.0
    role: str = "both"


class Shape(StrEnum):
    """A wiping object's shape; ``str(Shape.BOX) == "box"``, as the catalog files write it."""

    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"
    TUBE = "tube"

    @property
    def size_axes(self) -> tuple[str, ...]:
        """Meaning of each entry of ``size_mm`` (all in mm)."""
        return _SIZE_AXES[self]

    @property
    def height_index(self) -> int:
        """Index of the height in ``size_mm``."""
        return _HEIGHT_INDEX[self]

    @property
    def point_contact(self) -> bool:
        """True for the sphere, which touches a plane in a point (its footprint follows from its indentation)."""
        return self is Shape.SPHERE

    def radius_m(self, size_mm: Sequence[float]) -> float:
        """Outer radius (m) of a cylinder, sphere or tube; ValueError for a box."""
        if self is Shape.BOX:
            raise ValueError("a box has no radius (use half_extents_m)")
        return size_mm[0] / 1000.0 / 2.0

    def inner_radius_m(self, size_mm: Sequence[float]) -> float:
        """Radius (m) of a tube's hole; 0.0 for the solid cylinder and sphere; ValueError for a box."""
        if self is Shape.BOX:
            raise ValueError("a box has no radius (use half_extents_m)")
        return size_mm[1] / 1000.0 / 2.0 if self is Shape.TUBE else 0.0

    def half_extents_m(self, size_mm: Sequence[float]) -> tuple[float, float, float]:
        """Half extents (m) of the object's axis-aligned bounding box in its own frame, shape (3,)."""
        if self is Shape.BOX:
            x, y, height = (value / 1000.0 for value in size_mm)
            return (x / 2.0, y / 2.0, height / 2.0)
        radius = self.radius_m(size_mm)
        return (radius, radius, size_mm[self.height_index] / 1000.0 / 2.0)

    def footprint_area_m2(self, size_mm: Sequence[float]) -> float:
        """Nominal area (m^2) of the bottom face: box x y, cylinder pi d^2 / 4, tube the annulus, sphere 0."""
        size = [value / 1000.0 for value in size_mm]
        if self is Shape.BOX:
            return size[0] * size[1]
        if self is Shape.CYLINDER:
            return math.pi * size[0] ** 2 / 4.0
        if self is Shape.TUBE:
            return math.pi * (size[0] ** 2 - size[1] ** 2) / 4.0
        return 0.0

    def volume_m3(self, size_mm: Sequence[float]) -> float:
        """Volume (m^3) of the nominal solid."""
        if self is Shape.SPHERE:
            return math.pi * (size_mm[0] / 1000.0) ** 3 / 6.0
        return self.footprint_area_m2(size_mm) * (size_mm[self.height_index] / 1000.0)

    def footprint(
        self, size_mm: Sequence[float], centre_xy: tuple[float, float] = (0.0, 0.0), contact_radius_m: float | None = None
    ) -> Footprint:
        """Where the bottom touches the table when held level (world frame, m).

        Box: its bottom face; cylinder: a disk; tube: an annulus; sphere: a disk of
        ``contact_radius_m`` (required), which follows from how far it is pressed in.
        The footprint's yaw is the level grasp's, `FOOTPRINT_YAW_RAD`.
        """
        size = [value / 1000.0 for value in size_mm]
        yaw = FOOTPRINT_YAW_RAD
        if self is Shape.BOX:
            return Footprint(FootprintKind.BOX, centre_xy, yaw, half_x_m=size[0] / 2, half_y_m=size[1] / 2)
        if self is Shape.CYLINDER:
            return Footprint(FootprintKind.DISK, centre_xy, yaw, radius_m=size[0] / 2)
        if self is Shape.TUBE:
            return Footprint(FootprintKind.ANNULUS, centre_xy, yaw, radius_m=size[0] / 2, inner_radius_m=size[1] / 2)
        if contact_radius_m is None:
            raise ValueError("a sphere's footprint needs its contact radius")
        return Footprint(FootprintKind.DISK, centre_xy, yaw, radius_m=contact_radius_m)

    def collision_parts(self, size_mm: Sequence[float]) -> tuple[CollisionPart, ...]:
        """The primitives a held object is built of, object frame (m).

        Box and sphere are themselves.  A cylinder collides as a star of
        `CYLINDER_STAR_BOXES` boxes (drawn as a cylinder): Bullet's cylinder-box contact
        keeps 1-4 points that come and go while sliding, box-box contact keeps 4 per box.
        A tube is a ring of `TUBE_RING_SEGMENTS` boxes (URDF has no hollow primitive; the
        ring keeps the annular footprint).
        """
        size = [value / 1000.0 for value in size_mm]
        if self is Shape.BOX:
            x, y, h = size
            return (CollisionPart("box", (x, y, h), (0.0, 0.0, h / 2)),)
        if self is Shape.SPHERE:
            (d,) = size
            return (CollisionPart("sphere", (d / 2,), (0.0, 0.0, d / 2)),)
        if self is Shape.CYLINDER:
            d, h = size
            n = CYLINDER_STAR_BOXES
            width = d * math.tan(math.pi / (2 * n))
            star = tuple(CollisionPart("box", (d, width, h), (0.0, 0.0, h / 2), math.pi * k / n, "collision") for k in range(n))
            return star + (CollisionPart("cylinder", (d / 2, h), (0.0, 0.0, h / 2), 0.0, "visual"),)
        outer, inner, h = size
        n = TUBE_RING_SEGMENTS
        r_mid = (outer + inner) / 4
        wall = (outer - inner) / 2
        chord = 2 * (outer / 2) * math.sin(math.pi / n)
        return tuple(
            CollisionPart(
                "box", (wall, chord, h),
                (r_mid * math.cos(2 * math.pi * k / n), r_mid * math.sin(2 * math.pi * k / n), h / 2),
                2 * math.pi * k / n,
            )
            for k in range(n)
        )


_SIZE_AXES: dict[Shape, tuple[str, ...]] = {
    Shape.BOX: ("x", "y", "height"),
    Shape.CYLINDER: ("diameter", "height"),
    Shape.SPHERE: ("diameter",),
    Shape.TUBE: ("outer_diameter", "inner_diameter", "height"),
}
_HEIGHT_INDEX: dict[Shape, int] = {Shape.BOX: 2, Shape.CYLINDER: 1, Shape.SPHERE: 0, Shape.TUBE: 2}
