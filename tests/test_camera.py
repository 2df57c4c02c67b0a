"""The head camera: its table homography agrees with the renderer, and dirt appears only as pixels."""

from __future__ import annotations

import numpy as np
import pytest

from bootstrap.catalog import load_catalog
from bootstrap.sim.bullet import pybullet
from bootstrap.sim.camera import PINK_SAND_RGB, paint_dirt
from bootstrap.sim.world import World, WorldConfig

CATALOG = load_catalog()


@pytest.fixture(scope="module")
def world():
    with World(CATALOG["sponge_s"], WorldConfig(), np.random.default_rng(0)) as w:
        w.place_tcp(np.array([0.02, 0.22, 0.90]))  # hand out of the patch's way
        yield w


def test_homography_matches_rendered_marker(world):
    """A small block on the table renders where the table homography says it should."""
    cid = world._client
    x, y = 0.16, 0.42
    half = 0.006
    visual = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=[half, half, 0.0005], rgbaColor=[0, 0, 1, 1], physicsClientId=cid)
    marker = pybullet.createMultiBody(0, -1, visual, basePosition=[x, y, world.config.table_top_z_m + 0.0005], physicsClientId=cid)
    try:
        cfg = world.camera.config
        _, _, _, _, seg = pybullet.getCameraImage(
            cfg.width_px, cfg.height_px, world.camera._view, world.camera._projection,
            renderer=pybullet.ER_TINY_RENDERER, physicsClientId=cid,
        )
        rows, cols = np.nonzero(np.asarray(seg).reshape(cfg.height_px, cfg.width_px) == marker)
        assert rows.size > 4
        expected = world.camera.image_from_table @ np.array([x, y, 1.0])
        expected = expected[:2] / expected[2]
        # Pixel centres sit at +0.5.
        assert abs(cols.mean() + 0.5 - expected[0]) < 1.0
        assert abs(rows.mean() + 0.5 - expected[1]) < 1.0
    finally:
        pybullet.removeBody(marker, physicsClientId=cid)


def test_frame_shows_dirt_only_on_the_table(world):
    """Pink pixels appear inside the projected patch box and only where the table is visible."""
    frame = world.camera.capture()
    assert frame.rgb.shape == (240, 320, 3) and frame.rgb.dtype == np.uint8
    pink = np.all(np.abs(frame.rgb.astype(int) - PINK_SAND_RGB) < 40, axis=2)
    assert pink.sum() > 500
    assert not np.any(pink & ~frame.table_mask)


def test_paint_dirt_blends_by_mass():
    """A cell of mass m moves its pixel a share m of the way to the dirt colour, off-table pixels untouched."""
    rgb = np.full((4, 4, 3), 100, np.uint8)
    mask = np.ones((4, 4), bool)
    mask[0, 0] = False
    mass = np.full((4, 4), 0.5)
    out = paint_dirt(rgb, mask, mass, np.eye(3))
    expected = np.round(100 + 0.5 * (np.array(PINK_SAND_RGB) - 100))
    assert np.allclose(out[2, 2], expected, atol=1)
    assert np.array_equal(out[0, 0], rgb[0, 0])
