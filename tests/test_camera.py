"""The head camera: its table homography agrees with the renderer, dirt appears only as pixels
(opaque on wood, a faint film on glass), and the dirt level survives the arm held over the patch."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from bootstrap.catalog import load_catalog
from bootstrap.sim.bullet import pybullet
from bootstrap.sim.camera import HeadCamera, paint_dirt
from bootstrap.surfaces import DIRT_RGB, GLASS_FILM_OPACITY, VISIBLE_MASS
from bootstrap.sim.world import World, WorldConfig
from bootstrap.sensors.camera import FAR_AWAY_M, CameraDirtSensor, CameraSensorSettings, pixel_table_points, table_colour
from bootstrap.perception import DirtLevelMonitor, derive_dirt_colour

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
    cfg = world.camera.config
    assert frame.rgb.shape == (cfg.height_px, cfg.width_px, 3) and frame.rgb.dtype == np.uint8
    pink = np.all(np.abs(frame.rgb.astype(int) - DIRT_RGB) < 40, axis=2)
    assert pink.sum() > 1000
    assert not np.any(pink & ~frame.table_mask)


def test_paint_dirt_blends_by_mass():
    """A cell of mass m moves its pixel a share m of the way to the dirt colour, off-table pixels untouched."""
    rgb = np.full((4, 4, 3), 100, np.uint8)
    mask = np.ones((4, 4), bool)
    mask[0, 0] = False
    mass = np.full((4, 4), 0.5)
    out = paint_dirt(rgb, mask, mass, np.eye(3))
    expected = np.round(100 + 0.5 * (np.array(DIRT_RGB) - 100))
    assert np.allclose(out[2, 2], expected, atol=1)
    assert np.array_equal(out[0, 0], rgb[0, 0])


def test_paint_dirt_opacity_scales_the_blend():
    """With opacity k a cell of mass m moves its pixel a share k * m of the way (the film on glass)."""
    rgb = np.full((2, 2, 3), 100, np.uint8)
    out = paint_dirt(rgb, np.ones((2, 2), bool), np.full((2, 2), 1.0), np.eye(3), opacity=GLASS_FILM_OPACITY)
    expected = np.round(100 + GLASS_FILM_OPACITY * (np.array(DIRT_RGB) - 100))
    assert np.allclose(out[1, 1], expected, atol=1)


def test_glass_shows_the_dirt_as_a_faint_film():
    """On glass the same dirt is much less pink than on wood, and the camera sees only the thick film."""
    config = WorldConfig(surface="glass")
    with World(CATALOG["sponge_s"], config, np.random.default_rng(0)) as glass:
        glass.park_arm()
        film = HeadCamera(glass._client, glass.table, config.table_top_z_m, glass.dirt, config.camera, surface="glass")
        opaque = HeadCamera(glass._client, glass.table, config.table_top_z_m, glass.dirt, config.camera, surface="wood")
        thin, thick = film.capture(), opaque.capture()
        table = table_colour(thin.rgb, thin.table_mask & (thin.rgb == thick.rgb).all(axis=2))
        colour = derive_dirt_colour(table, DIRT_RGB, VISIBLE_MASS)
        levels = []
        for frame in (thin, thick):
            monitor = DirtLevelMonitor(colour)
            monitor.localize(thick.rgb, thick.image_from_table)  # the box, as an opaque view shows it
            levels.append(monitor.observe(frame.rgb, frame.image_from_table).dirt_level)
        truth = glass.dirt.dirt_level()
    dirt = (thick.rgb != thin.rgb).any(axis=2)
    shift_thin = np.abs(thin.rgb[dirt].astype(int) - table).sum(axis=1).mean()
    shift_thick = np.abs(thick.rgb[dirt].astype(int) - table).sum(axis=1).mean()
    assert shift_thin < 0.6 * shift_thick
    # Only cells with mass > 0.4 / opacity pass the threshold: the film reads far below the truth.
    assert levels[1] == pytest.approx(truth, abs=0.03)
    assert levels[0] < truth - 0.1


def test_arm_held_over_the_patch_lowers_the_frame_value_not_the_period_value(world):
    """Arm held still over the patch: eq. (20) on the frame drops, the period's d_max,i (eq. 21) does not."""
    camera = CameraDirtSensor(2.0)
    start = camera.localize(world)
    cx, cy = world.config.wipe_centre_xy_m
    world.place_tcp(np.array([cx, cy, world.config.table_top_z_m + 0.005]))
    try:
        frame = camera.capture(world)
        for _ in range(2):
            reading = camera.monitor.observe(frame.rgb, frame.image_from_table, frame.table_mask)
            assert reading.visible_share < 0.8
            assert reading.raw_level < start - 0.1
            assert reading.dirt_level == pytest.approx(start, abs=1e-9)
        assert camera.monitor.end_period() == pytest.approx(start, abs=1e-9)
    finally:
        world.place_tcp(np.array([0.02, 0.22, 0.90]))


def test_sensor_takes_its_frames_per_period_and_reads_only_the_last(world):
    """frames_per_period frames fall in every period (the last at its end), steady during the approach."""
    period_s, transient_s, dt = 1.9714, 1.52, world.config.control_dt_s
    camera = CameraDirtSensor(period_s, CameraSensorSettings(frames_per_period=6, reading_frames=1))
    camera.localize(world)
    camera.start(world)
    frames, current = [], -1
    for k in range(1, int((transient_s + 2 * period_s) / dt) + 1):
        t = k * dt
        period = -1 if t < transient_s else min(int((t - transient_s) // period_s), 1)
        if period != current and current >= 0:
            camera.end_period(world, current)
        current = period
        before = world.camera.frames_rendered
        camera.step(world, t, period)
        if world.camera.frames_rendered > before:
            frames.append((period, t))
    camera.end_period(world, current)
    per_period = [sum(1 for p, _ in frames if p == i) for i in (-1, 0, 1)]
    assert per_period == [int(transient_s // (period_s / 6)), 6, 6]
    last_of_first = max(t for p, t in frames if p == 0)
    assert transient_s + period_s - 2 * dt <= last_of_first < transient_s + period_s
    assert len(camera.monitor.period_values) == 2 and None not in camera.monitor.period_values
    assert camera.monitor.frames_observed == 1 + len(frames)  # every frame taken in by the period's end (and the start frame)


def test_pixel_table_points_invert_the_homography_and_park_the_sky(world):
    """Every pixel's table point maps back onto the pixel; pixels that see no table in front of the camera lie far off."""
    frame = world.camera.capture((160, 120))
    points = pixel_table_points(frame.image_from_table, (120, 160))
    seen = np.abs(points).max(axis=1) < FAR_AWAY_M
    assert seen.mean() > 0.9
    back = frame.image_from_table @ np.vstack([points[seen].T, np.ones(seen.sum())])
    v, u = np.divmod(np.flatnonzero(seen), 160)
    np.testing.assert_allclose(back[:2] / back[2], np.vstack([u, v]), atol=1e-6)
    # A camera looking up at the horizon: its top rows meet the plane behind it or never.
    h = np.array([[100.0, 0.0, 80.0], [0.0, 100.0, 60.0], [0.0, 1.0, 1.0]])
    parked = pixel_table_points(h, (120, 160))
    assert np.all(np.abs(parked) <= FAR_AWAY_M)
    assert np.any(parked == FAR_AWAY_M)


def test_sensor_refuses_a_trial_without_localizing_again(world):
    """Each trial starts from its own localisation (surface memory, survival curve): start() twice raises."""
    camera = CameraDirtSensor(2.0)
    camera.localize(world)
    camera.start(world)
    with pytest.raises(RuntimeError, match="localize"):
        camera.start(world)


def test_sensor_settings_reject_more_readings_than_frames():
    """reading_frames must lie in [1, frames_per_period]."""
    with pytest.raises(ValueError, match="reading_frames"):
        CameraSensorSettings(frames_per_period=4, reading_frames=5)
    with pytest.raises(ValueError, match="reading_frames"):
        CameraSensorSettings(reading_frames=0)


def test_capture_at_another_size_keeps_the_view(world):
    """A frame rendered at twice the size shows the table where its own homography says (videos)."""
    cfg = world.camera.config
    small, large = world.camera.capture(), world.camera.capture(size_px=(2 * cfg.width_px, 2 * cfg.height_px))
    assert large.rgb.shape[:2] == (2 * small.rgb.shape[0], 2 * small.rgb.shape[1])
    point = np.array([0.10, 0.365, 1.0])
    u_small, u_large = small.image_from_table @ point, large.image_from_table @ point
    assert np.allclose(2 * u_small[:2] / u_small[2], u_large[:2] / u_large[2], atol=1.0)
    with pytest.raises(ValueError, match="aspect"):
        world.camera.capture(size_px=(100, 100))


def test_render_server_draws_the_pixels_the_world_would(monkeypatch):
    """Frames requested from the render server (a mirror in a second process) equal the world's own, pose for pose."""
    from bootstrap.sim.render_server import DISABLE_ENV, render_server

    if (os.cpu_count() or 1) < 2:
        pytest.skip("no render server on a one-core machine")
    monkeypatch.delenv(DISABLE_ENV, raising=False)  # whatever an earlier test in this process set
    assert render_server() is not None
    with World(CATALOG["metal_can"], WorldConfig(), np.random.default_rng(3)) as world:
        frames = []
        for target in ([0.10, 0.36, 0.86], [0.14, 0.40, 0.81], [0.06, 0.33, 0.83]):
            for _ in range(6):
                world.set_tcp_target(np.array(target))
                world.step()
            world.dirt.mass[60:80, 60:90] *= 0.5  # the dirt changes between frames too
            local = world.camera.capture((160, 120))
            homography = world.camera.request((160, 120))
            frames.append((local, homography))
        assert world.camera.pending == 3
        for local, homography in frames:
            remote = world.camera.collect()
            assert np.array_equal(remote.rgb, local.rgb)
            assert np.array_equal(remote.table_mask, local.table_mask)
            assert np.array_equal(remote.image_from_table, homography)
        assert world.camera.pending == 0


def test_the_render_server_leaves_ctrl_c_to_its_client():
    """The server process has SIGINT blocked from its start, even as a fresh process's first child (a terminal's Ctrl-C reaches the whole group: the client alone handles it, no traceback)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import signal\n"
        "from bootstrap.sim.render_server import RenderServer\n"
        "server = RenderServer()\n"
        "status = open(f'/proc/{server._process.pid}/status').read()\n"
        "print(next(line for line in status.splitlines() if line.startswith('SigBlk:')).split()[1])\n"
        "print(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set()))\n"
        "server.close()\n"
    )
    root = Path(__file__).resolve().parent.parent
    child = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": str(root)},
    )
    assert child.returncode == 0, child.stderr
    blocked, client_blocks = child.stdout.split()
    assert int(blocked, 16) & (1 << (signal.SIGINT - 1))
    assert client_blocks == "False"  # the client's own mask is restored


def test_the_render_server_ends_quietly_when_its_client_is_gone():
    """A client killed while a frame is drawn: the reply meets a broken pipe and the server returns, without a traceback."""
    from bootstrap.sim.render_server import _serve

    class DeadClient:
        def recv(self):
            return ("frame", 1, np.zeros(7), np.zeros((4, 4), np.float32), (8, 6), np.eye(3))  # scene 1 was never loaded

        def send(self, message):
            raise BrokenPipeError(32, "Broken pipe")

    _serve(DeadClient())
