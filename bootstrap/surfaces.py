"""Table surfaces and the dirt on them: one frozen record per surface, the one owner of their facts.

The world builds the table from `Surface.friction` and `Surface.rgba`; the head camera
paints the dirt with `DIRT_RGB` at `Surface.dirt_opacity`; `wipe` measures with the
camera by default where `Surface.camera_sees_dirt`; the CLI validates ``--surface``
with `get_surface`.
"""

from __future__ import annotations

from dataclasses import dataclass

from bootstrap.errors import BadInput, shown

DIRT_RGB: tuple[int, int, int] = (232, 116, 170)
"""8-bit RGB of the pink sand at full mass, as the head camera paints it (the robot knows its colour)."""

VISIBLE_MASS = 0.4
"""A spot of dirt counts as visibly dirty while its mass (share of a full cell) exceeds this.

The one visibility threshold: the ground-truth dirt level counts cells above it, and the
camera's segmentation is derived so that a painted pixel counts as dirt exactly above it,
so camera and truth measure the same quantity."""


@dataclass(frozen=True)
class Surface:
    """A table surface.

    Attributes
    ----------
    name : ``"wood"`` or ``"glass"``.
    friction : PyBullet lateral friction of the table top (Bullet multiplies it with the object's).
    rgba : the table top's colour, each channel in [0, 1].
    dirt_opacity : share of the way a full dirt cell tints a table pixel toward `DIRT_RGB`
        (1: opaque sand; on glass a translucent film).
    camera_sees_dirt : whether the head camera measures the dirt level by default on this
        surface (on glass the film reaches the segmentation threshold only where it is
        thickest, so the camera would read "clean" and stop a trial early).
    """

    name: str
    friction: float
    rgba: tuple[float, float, float, float]
    dirt_opacity: float
    camera_sees_dirt: bool

    @property
    def rgb8(self) -> tuple[int, int, int]:
        """The table's unlit colour in 8 bits (channel * 255, rounded half up)."""
        return tuple(int(channel * 255.0 + 0.5) for channel in self.rgba[:3])  # type: ignore[return-value]


GLASS_FILM_OPACITY = 0.45
"""`Surface.dirt_opacity` of glass: a dirt cell of mass m paints pixel + 0.45 m (sand - pixel).

The film reaches the segmentation's threshold (a blend of 0.4, the ground truth's
visibility threshold) only where m > 0.89, while the truth counts m > 0.4 as dirty: a
fresh heap (mass 0.75-1) shows about half of itself, and a cell the tool has touched at
all vanishes (the haptic paper's case)."""

SURFACES: dict[str, Surface] = {
    "wood": Surface("wood", friction=0.5, rgba=(0.62, 0.45, 0.3, 1.0), dirt_opacity=1.0, camera_sees_dirt=True),
    "glass": Surface(
        "glass", friction=0.25, rgba=(0.75, 0.85, 0.9, 1.0), dirt_opacity=GLASS_FILM_OPACITY, camera_sees_dirt=False
    ),
}
"""The surfaces by name: the wooden kitchen table (default) and a glass pane."""

SURFACE_NAMES: tuple[str, ...] = tuple(SURFACES)


def get_surface(name: str, option: str = "--surface") -> Surface:
    """The surface called ``name``; `BadInput` naming ``option`` and the allowed names otherwise."""
    surface = SURFACES.get(name)
    if surface is None:
        raise BadInput(f"{option} {shown(name)}: must be one of {', '.join(SURFACE_NAMES)}")
    return surface
