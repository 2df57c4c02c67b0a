"""ARMAR's head camera: TinyRenderer images of the scene, with the dirt painted as pixels.

The renderer knows nothing of the dirt field.  Each frame, the dirt mass grid is warped
into the image through the table-plane homography (`cv2.warpPerspective`) and blended
onto the pixels whose segmentation label is the table, so the arm and the held object
occlude it as they would occlude real sand.  (``changeTexture`` has no effect in DIRECT
mode and a ``loadTexture`` per frame leaks memory, so neither is used.)

Frames: pixel (u, v) with u to the right and v down, origin at the top-left corner.
The homography maps table-plane points (x, y, 1) in world metres to (u, v, 1) pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from bootstrap.sim.bullet import pybullet
from bootstrap.sim.dirt import CELL_M, DirtField

PINK_SAND_RGB = (232, 116, 170)


@dataclass(frozen=True)
class CameraConfig:
    """Head camera pose and optics (world frame, metres, degrees)."""

    eye_m: tuple[float, float, float] = (-0.18, 0.02, 1.70)
    target_m: tuple[float, float, float] = (0.10, 0.38, 0.80)
    width_px: int = 320
    height_px: int = 240
    fov_deg: float = 26.0
    near_m: float = 0.1
    far_m: float = 3.0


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
    rgb: np.ndarray, table_mask: np.ndarray, mass: np.ndarray, image_from_grid: np.ndarray, colour=PINK_SAND_RGB
) -> np.ndarray:
    """Blend the dirt (mass in [0, 1] per cell, (ny, nx)) onto the table pixels of ``rgb``.

    pixel = (1 - m) * pixel + m * colour where the warped mass m > 0 and the pixel shows
    the table; returns a new (H, W, 3) uint8 image.
    """
    height, width = table_mask.shape
    alpha = cv2.warpPerspective(
        mass.astype(np.float32), image_from_grid, (width, height), flags=cv2.INTER_LINEAR, borderValue=0.0
    )
    alpha *= table_mask
    out = rgb.astype(np.float32)
    out += alpha[:, :, None] * (np.asarray(colour, dtype=np.float32) - out)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


class HeadCamera:
    """The head camera of one world (thin holder of its matrices and the dirt overlay)."""

    def __init__(self, client: int, table_body: int, table_z_m: float, dirt: DirtField, config: CameraConfig = CameraConfig()) -> None:
        self.config = config
        self._client = client
        self._table = table_body
        self._dirt = dirt
        self._view = pybullet.computeViewMatrix(list(config.eye_m), list(config.target_m), [0, 0, 1], physicsClientId=client)
        self._projection = pybullet.computeProjectionMatrixFOV(
            config.fov_deg, config.width_px / config.height_px, config.near_m, config.far_m, physicsClientId=client
        )
        self.image_from_world = image_from_world_matrix(self._view, self._projection, config.width_px, config.height_px)
        self.image_from_table = table_homography(self.image_from_world, table_z_m)
        self._image_from_grid = self.image_from_table @ grid_to_table(dirt)
        self.frames_rendered = 0

    def capture(self) -> Frame:
        """Render the scene and paint the current dirt onto the visible table."""
        cfg = self.config
        _, _, rgba, _, segmentation = pybullet.getCameraImage(
            cfg.width_px,
            cfg.height_px,
            self._view,
            self._projection,
            renderer=pybullet.ER_TINY_RENDERER,
            physicsClientId=self._client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(cfg.height_px, cfg.width_px, 4)[:, :, :3]
        labels = np.asarray(segmentation).reshape(cfg.height_px, cfg.width_px)
        table_mask = labels == self._table  # base link: the label is the body id itself
        painted = paint_dirt(rgb, table_mask, self._dirt.mass, self._image_from_grid)
        self.frames_rendered += 1
        return Frame(painted, self.image_from_table, table_mask)
