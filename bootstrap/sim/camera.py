"""ARMAR's head camera: TinyRenderer images of the scene, with the dirt painted as pixels.

The renderer knows nothing of the dirt field.  Each frame, the dirt mass grid is warped
into the image through the table-plane homography (`cv2.warpPerspective`) and blended
onto the pixels whose segmentation label is the table, so the arm and the held object
occlude it as they would occlude real sand.  (``changeTexture`` has no effect in DIRECT
mode and a ``loadTexture`` per frame leaks memory, so neither is used.)

Frames: pixel (u, v) with u to the right and v down, origin at the top-left corner.
The homography maps table-plane points (x, y, 1) in world metres to (u, v, 1) pixels.

Surfaces (`bootstrap.surfaces`): on the wooden table the sand is opaque (a full cell
paints the pixel in the sand's colour).  On glass it lies as a thin translucent film, as
water streaks or dust do: a full cell tints the pixel only `Surface.dirt_opacity` of the
way to the sand's colour, so the camera sees only the thickest film and loses it as soon
as the tool thins it, long before the ground truth calls the cell clean.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from typing import Callable

import cv2
import numpy as np

from bootstrap.dirt.field import DirtField
from bootstrap.geometry import CELL_M
from bootstrap.records import check_range
from bootstrap.sim.bullet import pybullet
from bootstrap.sim.render_server import MirrorScene, RenderServer, render_server
from bootstrap.surfaces import DIRT_RGB, SURFACES, Surface


MAX_IMAGE_PX = 2048
"""The widest or tallest image the camera renders (pixels): a sanity limit, TinyRenderer's time grows with the pixels."""


@dataclass(frozen=True)
class CameraConfig:
    """Head camera pose and optics (world frame, metres, degrees).

    The pose is ARMAR-III's right eye with the neck upright, from the head chain of
    the Simox model (`ArmarIII.xml`, `ArmarIII-Head.xml`): the head base sits 118 mm
    above the centre of the arms, midway between the shoulders, which are 232 mm to
    either side; the neck rises 120 mm to the head tilt joint, the head centre is
    54.5 mm higher, the cameras 120 mm ahead of it and the eyes 46.5 mm to either side.
    With the right shoulder at (0, 0, 1.20) that puts the right eye at
    (-0.232 + 0.0465, 0.12, 1.20 + 0.118 + 0.120 + 0.0545) = (-0.186, 0.12, 1.49) m.
    It looks at the wiping centre on the table by head tilt and the cameras' common
    tilt (61 degrees below the horizon; the joints reach 45 + 45).

    320 x 240 pixels over 22 degrees vertically (a field between those of ARMAR's wide-
    and narrow-angle eye cameras) give the 19 x 17 cm box ~18,000 pixels, 1.4 mm each
    on the table.  Why this pose and size: docs/decisions.md, "Simulation".
    """

    eye_m: tuple[float, float, float] = (-0.186, 0.12, 1.493)
    target_m: tuple[float, float, float] = (0.10, 0.365, 0.80)
    width_px: int = 320
    height_px: int = 240
    fov_deg: float = 22.0
    near_m: float = 0.1
    far_m: float = 3.0

    def __post_init__(self) -> None:
        check_range("width_px", self.width_px, 1, MAX_IMAGE_PX, integer=True)
        check_range("height_px", self.height_px, 1, MAX_IMAGE_PX, integer=True)
        check_range("fov_deg", self.fov_deg, 0.0, 120.0, low_open=True)
        check_range("near_m", self.near_m, 0.0, low_open=True)
        check_range("far_m", self.far_m, self.near_m, low_open=True)
        if tuple(self.eye_m) == tuple(self.target_m):
            raise ValueError(f"target_m = {self.target_m!r}: must differ from eye_m (the camera looks from eye_m at it)")


@dataclass(frozen=True)
class Frame:
    """One head-camera image: RGB (H, W, 3) uint8 and the table homography (3, 3)."""

    rgb: np.ndarray
    image_from_table: np.ndarray
    table_mask: np.ndarray


def _gl_matrix(values: tuple[float, ...]) -> np.ndarray:
    """PyBullet's column-major 4x4 (OpenGL) as a row-major numpy matrix."""
    return np.asarray(values, dtype=float).reshape(4, 4).T


def image_from_world_matrix(view: tuple[float, ...], projection: tuple[float, ...], width: int, height: int) -> np.ndarray:
    """3x4 matrix mapping homogeneous world points to homogeneous pixels (u right, v down)."""
    clip_from_world = _gl_matrix(projection) @ _gl_matrix(view)
    # NDC x, y in [-1, 1] (y up) -> pixels (v down); w stays the perspective divisor.
    viewport = np.array(
        [
            [width / 2.0, 0.0, 0.0, width / 2.0],
            [0.0, -height / 2.0, 0.0, height / 2.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    return viewport @ clip_from_world


def table_homography(image_from_world: np.ndarray, table_z_m: float) -> np.ndarray:
    """Homography (3, 3) from table-plane points (x, y, 1) at height ``table_z_m`` to pixels."""
    h = image_from_world[:, [0, 1, 3]].copy()
    h[:, 2] += image_from_world[:, 2] * table_z_m
    return h / h[2, 2]


def grid_to_table(field: DirtField) -> np.ndarray:
    """Affine map (3, 3) from dirt-grid (column, row) indices to table (x, y) metres."""
    return np.array(
        [
            [CELL_M, 0.0, field.cell_x[0]],
            [0.0, CELL_M, field.cell_y[0]],
            [0.0, 0.0, 1.0],
        ]
    )


def paint_dirt(
    rgb: np.ndarray,
    table_mask: np.ndarray,
    mass: np.ndarray,
    image_from_grid: np.ndarray,
    colour=DIRT_RGB,
    opacity: float = 1.0,
) -> np.ndarray:
    """Blend the dirt (mass in [0, 1] per cell, (ny, nx)) onto the table pixels of ``rgb``.

    pixel = (1 - a) * pixel + a * colour with a = ``opacity`` * m, where the warped mass
    m > 0 and the pixel shows the table (opacity 1: opaque sand; `Surface.dirt_opacity` for a
    film on glass); returns a new (H, W, 3) uint8 image.
    """
    height, width = table_mask.shape
    alpha = cv2.warpPerspective(
        mass.astype(np.float32), image_from_grid, (width, height), flags=cv2.INTER_LINEAR, borderValue=0.0
    )
    alpha *= table_mask
    if opacity != 1.0:
        alpha *= np.float32(opacity)
    out = rgb.astype(np.float32)
    out += alpha[:, :, None] * (np.asarray(colour, dtype=np.float32) - out)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


class HeadCamera:
    """The head camera of one world (thin holder of its matrices and the dirt overlay).

    ``surface`` is the table's (`bootstrap.surfaces.Surface` or its name): it sets how
    opaque the dirt looks (`Surface.dirt_opacity`).  `capture` renders a frame now;
    `request` and `collect` render frames in order while the caller goes on, in the
    render server (`bootstrap.sim.render_server`) when the world gave a ``mirror`` (its
    scene and a function returning the arm's joint angles), else at once.
    """

    def __init__(
        self,
        client: int,
        table_body: int,
        table_z_m: float,
        dirt: DirtField,
        config: CameraConfig = CameraConfig(),
        surface: Surface | str = "wood",
        mirror: tuple[MirrorScene, Callable[[], np.ndarray]] | None = None,
    ) -> None:
        if isinstance(surface, str):
            if surface not in SURFACES:
                raise ValueError(f"surface = {surface!r}: must be one of {', '.join(SURFACES)}")
            surface = SURFACES[surface]
        self.config = config
        self.surface = surface
        self._opacity = surface.dirt_opacity
        self._client = client
        self._table = table_body
        self._dirt = dirt
        self._table_z_m = table_z_m
        self._view = pybullet.computeViewMatrix(list(config.eye_m), list(config.target_m), [0, 0, 1], physicsClientId=client)
        self._projection = pybullet.computeProjectionMatrixFOV(
            config.fov_deg, config.width_px / config.height_px, config.near_m, config.far_m, physicsClientId=client
        )
        self._matrices: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self.image_from_world = image_from_world_matrix(self._view, self._projection, config.width_px, config.height_px)
        self.image_from_table, self._image_from_grid = self._table_matrices((config.width_px, config.height_px))
        self.frames_rendered = 0
        self._pending: deque[Frame | np.ndarray] = deque()
        self._server: RenderServer | None = None
        self._mirror = mirror
        self._scene_id = 0

    def _attach(self) -> None:
        """Mirror the scene in the render server, on the first requested frame."""
        scene, _ = self._mirror
        self._server = render_server()
        if self._server is None:
            self._mirror = None
            return
        self._scene_id = self._server.load(
            replace(scene, view=tuple(self._view), projection=tuple(self._projection), dirt_opacity=self._opacity)
        )

    def detach_mirror(self) -> None:
        """Render requested frames here from now on (the scene gained bodies the mirror lacks)."""
        self._pending = deque(self._finish(pending) for pending in self._pending)  # what is in flight, in order
        self._server, self._mirror = None, None

    def _table_matrices(self, size_px: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """(image_from_table, image_from_grid), both (3, 3), for images of ``size_px`` (width, height)."""
        matrices = self._matrices.get(size_px)
        if matrices is None:
            image_from_world = image_from_world_matrix(self._view, self._projection, *size_px)
            image_from_table = table_homography(image_from_world, self._table_z_m)
            matrices = self._matrices[size_px] = (image_from_table, image_from_table @ grid_to_table(self._dirt))
        return matrices

    def _size(self, size_px: tuple[int, int] | None) -> tuple[int, int]:
        """(width, height) of a frame: the config's, or ``size_px`` if it keeps the aspect ratio."""
        cfg = self.config
        width, height = (cfg.width_px, cfg.height_px) if size_px is None else (int(size_px[0]), int(size_px[1]))
        if width * cfg.height_px != height * cfg.width_px:
            raise ValueError(f"size_px = {size_px}: must keep the aspect ratio {cfg.width_px}:{cfg.height_px}")
        return width, height

    def capture(self, size_px: tuple[int, int] | None = None) -> Frame:
        """Render the scene and paint the current dirt onto the visible table.

        ``size_px`` (width, height) renders the same view at another resolution (same
        aspect ratio), e.g. larger frames for a video than perception needs; default:
        the config's.
        """
        width, height = self._size(size_px)
        image_from_table, image_from_grid = self._table_matrices((width, height))
        _, _, rgba, _, segmentation = pybullet.getCameraImage(
            width,
            height,
            self._view,
            self._projection,
            renderer=pybullet.ER_TINY_RENDERER,
            physicsClientId=self._client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        labels = np.asarray(segmentation).reshape(height, width)
        table_mask = labels == self._table  # base link: the label is the body id itself
        painted = paint_dirt(rgb, table_mask, self._dirt.mass, image_from_grid, opacity=self._opacity)
        self.frames_rendered += 1
        return Frame(painted, image_from_table, table_mask)

    def request(self, size_px: tuple[int, int]) -> np.ndarray:
        """Start a frame of the scene as it is now (pose and dirt); `collect` returns it.

        Returns the frame's table homography (3, 3), known at once.
        """
        size = self._size(size_px)
        image_from_table, image_from_grid = self._table_matrices(size)
        if self._server is None and self._mirror is not None:
            self._attach()
        if self._server is None:
            self._pending.append(self.capture(size))
        else:
            self._server.submit(self._scene_id, self._mirror[1](), self._dirt.mass, size, image_from_grid)
            self.frames_rendered += 1
            self._pending.append(image_from_table)
        return image_from_table

    @property
    def pending(self) -> int:
        """Frames requested and not yet collected."""
        return len(self._pending)

    def collect(self) -> Frame:
        """The oldest requested frame (waits for the render server if it is still drawing it)."""
        return self._finish(self._pending.popleft())

    def _finish(self, pending: Frame | np.ndarray) -> Frame:
        if isinstance(pending, Frame):
            return pending
        rgb, table_mask = self._server.receive()
        return Frame(rgb, pending, table_mask)
