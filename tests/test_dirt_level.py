"""Oracle and property tests of the dirt-level skill (learn-to-wipe Sec. IV-C, eqs. 1, 20, 21).

Synthetic frames only, no simulator: a wood table of one colour with pink sand
alpha-blended onto it, pixel = (1 - alpha) * table + alpha * pink, as the head camera
paints it.  "Top-down" is a camera looking straight down at 1 px per mm with the table
origin at pixel (160, 120); "oblique" is a pinhole camera tilted 35 degrees.
"""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
import pytest

from bootstrap.perception import (
    SurvivalCurve,
    ALPHA_THRESHOLD,
    GLASS_TABLE_RGB,
    PINK_SAND_RGB,
    WOOD_TABLE_RGB,
    DirtColour,
    DirtLevelMonitor,
    FrameBuffers,
    FrameProblem,
    NoDirtFound,
    PixelBox,
    WorldBox,
    alpha_transition,
    blend_path,
    derive_dirt_colour,
    dirt_level,
    dirt_pixels_in_quad,
    largest_blob_box,
    outline_to_world,
    segment_dirt,
    world_box_to_image,
)

SHAPE = (240, 320)
TOP_DOWN = np.array([[1000.0, 0.0, 160.0], [0.0, 1000.0, 120.0], [0.0, 0.0, 1.0]])


def oblique_homography(tilt_deg: float = 35.0) -> np.ndarray:
    """H_image_from_table of a pinhole camera (f = 300 px) 0.8 m above the table, tilted."""
    k = np.array([[300.0, 0.0, 159.5], [0.0, 300.0, 119.5], [0.0, 0.0, 1.0]])
    t = np.radians(tilt_deg)
    # Camera axes in table coordinates: x right, y down the image, z (view) toward the table.
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, -np.cos(t), -np.sin(t)], [0.0, np.sin(t), -np.cos(t)]])
    centre = np.array([0.0, -0.8 * np.tan(t), 0.8])
    translation = -rotation @ centre
    h = k @ np.column_stack([rotation[:, 0], rotation[:, 1], translation])
    return h / h[2, 2]


def paint(alpha: np.ndarray, table=WOOD_TABLE_RGB, dirt=PINK_SAND_RGB) -> np.ndarray:
    """Frame (H, W, 3) uint8 of dirt mass ``alpha`` (H, W) blended onto a uniform table."""
    a = np.clip(alpha, 0.0, 1.0)[:, :, None]
    rgb = (1.0 - a) * np.asarray(table, float) + a * np.asarray(dirt, float)
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


def ellipse_alpha(centre=(160, 120), axes=(50, 30), angle=0.0) -> np.ndarray:
    """Alpha (H, W) = 1 inside a filled ellipse, 0 elsewhere."""
    alpha = np.zeros(SHAPE, np.uint8)
    cv2.ellipse(alpha, centre, axes, angle, 0, 360, 1, -1)
    return alpha.astype(float)


def localized(image: np.ndarray, h: np.ndarray = TOP_DOWN, **kwargs) -> DirtLevelMonitor:
    monitor = DirtLevelMonitor(**kwargs)
    assert isinstance(monitor.localize(image, h), WorldBox)
    return monitor


# ---------------------------------------------------------------------------- eq. (20)


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0])
def test_known_blob_gives_known_ratio(angle):
    """A drawn blob of known area in its known box gives d = area / box area within 1%."""
    alpha = ellipse_alpha(angle=angle)
    ys, xs = np.nonzero(alpha)
    box_area = (xs.max() - xs.min() + 1) * (ys.max() - ys.min() + 1)
    expected = alpha.sum() / box_area
    image = paint(alpha)
    monitor = localized(image)
    assert monitor.pixel_box == PixelBox(xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
    reading = monitor.observe(image, TOP_DOWN)
    assert reading.dirt_level == pytest.approx(expected, rel=0.01)
    assert reading.box_px == box_area


def test_rectangle_with_hole_gives_exact_ratio():
    """A 60 x 40 px dirt rectangle with a 20 x 10 px clean hole reads d = 2200 / 2400 exactly."""
    alpha = np.zeros(SHAPE)
    alpha[100:140, 130:190] = 1.0
    alpha[110:120, 150:170] = 0.0
    image = paint(alpha)
    box = largest_blob_box(segment_dirt(image))
    assert box == PixelBox(130, 100, 190, 140)
    quad = world_box_to_image(outline_to_world(box.outline(), TOP_DOWN), TOP_DOWN)
    assert dirt_level(segment_dirt(image), quad) == pytest.approx(2200 / 2400, abs=1e-12)


def test_two_blobs_give_the_larger_ones_box():
    """With two blobs, B_i is the bounding box of the larger one."""
    alpha = np.zeros(SHAPE)
    alpha[20:50, 30:70] = 1.0  # 1200 px
    alpha[150:200, 200:280] = 1.0  # 4000 px
    assert largest_blob_box(segment_dirt(paint(alpha))) == PixelBox(200, 150, 280, 200)


def test_specks_below_min_area_are_ignored():
    """Blobs below the minimum area are never the dirt patch; a mask of specks has none."""
    alpha = np.zeros(SHAPE)
    alpha[10:13, 10:13] = 1.0  # 9 px
    alpha[100:104, 200:204] = 1.0  # 16 px
    mask = segment_dirt(paint(alpha))
    assert largest_blob_box(mask, min_area_px=20) is None
    assert largest_blob_box(mask, min_area_px=10) == PixelBox(200, 100, 204, 104)


def test_empty_image_reports_no_dirt_found():
    """A clean table gives no box and a clear NoDirtFound result, not a crash."""
    image = paint(np.zeros(SHAPE))
    assert largest_blob_box(segment_dirt(image)) is None
    result = DirtLevelMonitor().localize(image, TOP_DOWN)
    assert isinstance(result, NoDirtFound)
    assert str(result).startswith("no dirt found: every pixel is (158, 115, 77)")
    image[0, 0] = (90, 90, 90)  # a grey speck: no longer one colour, still no dirt
    result = DirtLevelMonitor().localize(image, TOP_DOWN)
    assert str(result) == "no dirt found: no pixel has the dirt colour"
    specks = np.zeros(SHAPE)
    specks[5:8, 5:8] = 1.0
    result = DirtLevelMonitor().localize(paint(specks), TOP_DOWN)
    assert isinstance(result, NoDirtFound) and "9 dirt-coloured pixels" in result.reason


def test_quad_partly_outside_counts_visible_pixels_only():
    """Eq. (20) over a quad that leaves the image counts the box's pixels inside the image."""
    mask = np.zeros((50, 50), bool)
    mask[:, :10] = True
    quad = np.array([[-20.5, -0.5], [19.5, -0.5], [19.5, 9.5], [-20.5, 9.5]])
    assert dirt_level(mask, quad) == pytest.approx(100 / 200)
    with pytest.raises(ValueError, match="covers no pixel"):
        dirt_level(mask, quad - (100.0, 0.0))


@pytest.mark.parametrize("angle_deg", [0.0, 10.0, 25.0, 45.0, 70.0])
def test_rotated_quad_area_matches_geometry(angle_deg):
    """A rotated 40 x 30 px rectangle rasterises to its geometric area: unbiased, each within 0.3 px of its outline."""
    rng = np.random.default_rng(3)
    angle = np.radians(angle_deg)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    full = np.ones((100, 120), bool)
    errors = []
    for _ in range(50):
        quad = np.array([[-20, -15], [20, -15], [20, 15], [-20, 15]], float) @ rot.T + rng.uniform(59.0, 61.0, 2)
        assert dirt_level(full, quad) == 1.0
        errors.append((dirt_pixels_in_quad(full, quad)[1] - 1200) / 140)  # pixels per pixel of perimeter
    assert abs(np.mean(errors)) <= 0.05
    assert np.max(np.abs(errors)) <= 0.3


def test_buffers_are_reused():
    """Segmentation with a FrameBuffers writes into the same memory every frame."""
    buffers = FrameBuffers()
    image = paint(ellipse_alpha())
    first = segment_dirt(image, DirtColour(), buffers)
    second = segment_dirt(image, DirtColour(), buffers)
    assert np.shares_memory(first, second)
    assert np.array_equal(second, segment_dirt(image))


# ---------------------------------------------------------------------------- colours


def test_default_thresholds_switch_at_alpha_0_4():
    """With the defaults, wood-table pixels are dirt iff alpha > 0.4 (+-0.03)."""
    transition = alpha_transition(WOOD_TABLE_RGB, DirtColour())
    assert transition.lowest_dirt >= ALPHA_THRESHOLD - 0.03
    assert transition.highest_clean <= ALPHA_THRESHOLD + 0.03
    alphas, path = blend_path(WOOD_TABLE_RGB, PINK_SAND_RGB)
    dirt = segment_dirt(path)[0]
    assert not dirt[alphas <= 0.37].any() and dirt[alphas >= 0.43].all()


def test_default_thresholds_on_an_image_patchwork():
    """A frame of 0.36 / 0.44 / 0.2 / 1.0 alpha squares segments as clean / dirt / clean / dirt."""
    alpha = np.zeros(SHAPE)
    values = [0.36, 0.44, 0.2, 1.0]
    for i, value in enumerate(values):
        alpha[50:100, 20 + 70 * i : 70 + 70 * i] = value
    mask = segment_dirt(paint(alpha))
    for i, value in enumerate(values):
        assert mask[50:100, 20 + 70 * i : 70 + 70 * i].all() == (value > 0.4)
        assert mask[50:100, 20 + 70 * i : 70 + 70 * i].any() == (value > 0.4)


def test_defaults_are_the_wood_derivation():
    """DirtColour() equals derive_dirt_colour(wood, pink, 0.4), and its threshold is the truth's."""
    from bootstrap.surfaces import VISIBLE_MASS

    assert DirtColour() == derive_dirt_colour(WOOD_TABLE_RGB, PINK_SAND_RGB, ALPHA_THRESHOLD)
    assert ALPHA_THRESHOLD == VISIBLE_MASS
    assert json.loads(json.dumps(dataclasses.asdict(DirtColour())))["hue_from"] == DirtColour().hue_from


@pytest.mark.parametrize("table", [GLASS_TABLE_RGB, (148, 107, 71), (120, 90, 60)])
@pytest.mark.parametrize("threshold", [0.3, 0.4, 0.5])
def test_derivation_places_the_boundary_for_other_surfaces(table, threshold):
    """Derived thresholds for glass and darker wood switch at the requested alpha (+-0.03)."""
    colour = derive_dirt_colour(table, PINK_SAND_RGB, threshold)
    assert alpha_transition(table, colour).error(threshold) <= 0.03


@pytest.mark.parametrize("shade", [1.0, 0.8, 0.6, 0.45])
def test_shading_table_and_sand_alike_keeps_the_boundary(shade):
    """Darkening the whole blend (shadow, shading) keeps the boundary at 0.4 (+-0.03)."""
    assert alpha_transition(WOOD_TABLE_RGB, DirtColour(), shade=shade).error(0.4) <= 0.03


def test_grey_and_black_are_never_dirt():
    """Grey occluders (hue 0 in OpenCV) and black pixels are not dirt under the wood thresholds."""
    greys = np.array([[[v, v, v] for v in range(0, 256, 5)]], np.uint8)
    assert not segment_dirt(greys).any()
    arm = np.array([[[191, 191, 199], [89, 89, 102], [77, 77, 77], [242, 204, 51]]], np.uint8)
    assert not segment_dirt(arm).any()


def test_derivation_rejects_inseparable_colours():
    """A table of the dirt's own hue cannot be segmented by hue: ValueError says why."""
    with pytest.raises(ValueError, match="hue segmentation cannot separate"):
        derive_dirt_colour((115, 60, 85), PINK_SAND_RGB, 0.4)
    with pytest.raises(ValueError, match="alpha_threshold"):
        derive_dirt_colour(WOOD_TABLE_RGB, PINK_SAND_RGB, 1.2)


def test_dirt_colour_validates_its_bounds():
    """DirtColour rejects bounds outside [0, 255] and malformed colours at construction."""
    with pytest.raises(ValueError, match="saturation_min"):
        DirtColour(saturation_min=300)
    with pytest.raises(TypeError, match="hue_from"):
        DirtColour(hue_from=225.0)
    with pytest.raises(ValueError, match="dirt_rgb"):
        DirtColour(dirt_rgb=(230, 120))


# ---------------------------------------------------------------------------- geometry


def test_world_image_round_trip_recovers_corners():
    """World box -> image (oblique camera) -> inverse homography gives back its corners."""
    h = oblique_homography()
    world = WorldBox(-0.06, 0.05, 0.04, 0.12)
    quad = world_box_to_image(world, h)
    back = cv2.perspectiveTransform(quad.reshape(-1, 1, 2), np.linalg.inv(h)).reshape(-1, 2)
    np.testing.assert_allclose(back, world.corners(), atol=1e-9)
    # Seen obliquely the box is a trapezoid: its near edge (y_min) is longer than its far edge (y_max).
    near, far = np.linalg.norm(quad[1] - quad[0]), np.linalg.norm(quad[2] - quad[3])
    assert quad.shape == (4, 2) and near > far + 0.5


def test_box_world_image_round_trip_top_down():
    """Pixel box -> world -> image returns the box outline when the camera looks straight down."""
    box = PixelBox(110, 90, 211, 151)
    world = outline_to_world(box.outline(), TOP_DOWN)
    assert (world.x_min, world.x_max) == pytest.approx((-0.0505, 0.0505))
    np.testing.assert_allclose(world_box_to_image(world, TOP_DOWN), box.outline(), atol=1e-9)


def test_oblique_world_box_contains_the_pixel_box():
    """Through an oblique camera, B_w projected back contains B_i's outline (axis-aligned bounds)."""
    h = oblique_homography()
    box = PixelBox(120, 80, 200, 150)
    quad = world_box_to_image(outline_to_world(box.outline(), h), h)
    contour = quad.astype(np.float32).reshape(-1, 1, 2)
    for corner in box.outline():
        assert cv2.pointPolygonTest(contour, tuple(map(float, corner)), True) >= -1e-6


def rotated_camera(angle_deg: float = 40.0) -> np.ndarray:
    """H_image_from_table of a top-down camera (1 px per mm) whose image axes are rotated against the table's."""
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    return np.array([[1000.0 * c, -1000.0 * s, 160.0], [1000.0 * s, 1000.0 * c, 120.0], [0.0, 0.0, 1.0]])


def test_blob_outline_gives_the_patch_world_box_under_a_rotated_camera():
    """Image axes at 40 deg to the table: B_w from the blob outline is the patch box; the 4-corner box is far larger."""
    grid = np.zeros(SHAPE, np.float32)
    grid[95:145, 120:200] = 1.0  # an 80 x 50 mm patch on the table's 1 mm grid (TOP_DOWN frame)
    h = rotated_camera()
    image = paint(cv2.warpPerspective(grid, h @ np.linalg.inv(TOP_DOWN), SHAPE[::-1], flags=cv2.INTER_NEAREST))
    truth = (-0.0405, -0.0255, 0.0395, 0.0245)
    monitor = localized(image, h)
    world = monitor.world_box
    assert (world.x_min, world.y_min, world.x_max, world.y_max) == pytest.approx(truth, abs=0.0015)
    assert monitor.observe(image, h).dirt_level == pytest.approx(1.0, abs=0.05)
    literal = outline_to_world(monitor.pixel_box.outline(), h)  # the paper's four corners of B_i
    assert literal.size_m[0] * literal.size_m[1] > 1.5 * world.size_m[0] * world.size_m[1]


@pytest.mark.parametrize(
    ("h", "error"),
    [(np.zeros((3, 3)), ValueError), (np.eye(2), ValueError), (np.full((3, 3), np.nan), ValueError), (None, TypeError)],
    ids=["singular", "shape", "nan", "none"],
)
def test_malformed_homography_is_a_contract_violation(h, error):
    """A malformed H_image_from_table is a wiring error: ValueError (TypeError for None) naming it."""
    with pytest.raises(error, match="H_image_from_table"):
        outline_to_world(PixelBox(0, 0, 10, 10).outline(), h)


# ---------------------------------------------------------------------------- monitor


def test_monitor_window_equals_full_frame_computation():
    """The monitor's windowed segmentation gives the same d as the full-frame pure functions."""
    h = oblique_homography()
    top = ellipse_alpha(axes=(40, 25), angle=20)
    # Paint through the oblique camera: table mm grid (top-down frame) warped into the view.
    alpha = cv2.warpPerspective(top.astype(np.float32), h @ np.linalg.inv(TOP_DOWN), SHAPE[::-1])
    image = paint(alpha)
    monitor = localized(image, h)
    reading = monitor.observe(image, h)
    quad = world_box_to_image(monitor.world_box, h)
    assert reading.dirt_level == dirt_level(segment_dirt(image), quad)
    assert 0.5 < reading.dirt_level < 1.0


def test_camera_measures_the_truth_quantity():
    """Camera d equals the ground truth's share of cells with mass > 0.4 in the patch box (1 px per cell)."""
    from bootstrap.dirt.field import initial_patch

    rng = np.random.default_rng(7)
    mass = initial_patch(rng, SHAPE, (160.0, 120.0), (60.0, 35.0))
    h = np.array([[500.0, 0.0, 0.0], [0.0, 500.0, 0.0], [0.0, 0.0, 1.0]])  # 2 mm cells -> pixels
    monitor = localized(paint(mass), h)
    rows, cols = np.nonzero(mass > 0.4)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    wiped = mass.copy()
    wiped[:, 150:190] *= rng.uniform(0.0, 0.5, size=(SHAPE[0], 40))  # partly wiped stripe
    truth = np.count_nonzero(wiped[r0:r1, c0:c1] > 0.4) / ((r1 - r0) * (c1 - c0))
    reading = monitor.observe(paint(wiped), h)
    assert reading.dirt_level == pytest.approx(truth, abs=0.01)


def test_occlusion_lowers_the_frame_value_but_not_the_period_value():
    """A grey hand over part of the box lowers that frame's d; the period's max (eq. 21) keeps the clear value."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    occluded = image.copy()
    occluded[80:160, 100:170] = (128, 128, 128)
    first = monitor.observe(occluded, TOP_DOWN).dirt_level
    clear = monitor.observe(image, TOP_DOWN).dirt_level
    again = monitor.observe(occluded, TOP_DOWN).dirt_level
    assert first == again < clear - 0.2
    assert monitor.current_level == clear
    assert monitor.end_period() == clear
    assert monitor.period_values == (clear,)


def test_pixels_hidden_by_the_robot_keep_their_last_seen_state():
    """With a visibility mask, occluded box pixels keep their last seen state; raw_level counts them clean."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    clear = monitor.observe(image, TOP_DOWN).dirt_level
    occluded = image.copy()
    occluded[80:160, 100:170] = (128, 128, 128)
    visible = np.ones(SHAPE, bool)
    visible[80:160, 100:170] = False
    reading = monitor.observe(occluded, TOP_DOWN, visible)
    assert reading.dirt_level == pytest.approx(clear)
    assert reading.raw_level < clear - 0.2
    # Wiped while hidden: the next view of those pixels updates the memory.
    wiped = paint(ellipse_alpha() * (1 - (np.indices(SHAPE)[1] < 160)))
    assert monitor.observe(wiped, TOP_DOWN, np.ones(SHAPE, bool)).dirt_level < clear - 0.2


def test_survival_curve_is_the_non_increasing_share_still_dirty():
    """SurvivalCurve fits the share still dirty per work bin, never rising with work, and is 1 without work or events."""
    curve = SurvivalCurve(bin_m=0.01)
    assert np.all(curve(np.array([0.0, 0.05, 1.0])) == 1.0)  # no event yet
    rng = np.random.default_rng(0)
    work = rng.uniform(0.0, 0.2, 20000)
    step = rng.random(work.size) < np.where(work < 0.08, 0.95, 0.05)  # a threshold, not a constant hazard
    curve.add(work, step)
    assert curve.events == np.count_nonzero(work > 0)
    probe = np.linspace(0.0, 0.3, 301)
    survival = curve(probe)
    assert survival[0] == 1.0 and np.all(np.diff(survival[1:]) <= 1e-12)
    assert curve(np.array([0.03]))[0] == pytest.approx(0.95, abs=0.02)
    assert curve(np.array([0.15, 0.5]))[0] == pytest.approx(0.05, abs=0.02)  # held beyond the events
    assert curve(np.zeros(0)).shape == (0,)  # no hidden pixel to count
    with pytest.raises(ValueError, match="bin_m"):
        SurvivalCurve(bin_m=0.0)


@pytest.mark.parametrize("events", [1, 2, 30, 400, 20000])
def test_survival_curve_equals_isotonic_predict_bit_for_bit(events):
    """SurvivalCurve fits and evaluates exactly as IsotonicRegression.fit and predict do (the oracle), inside and beyond the events."""
    from sklearn.isotonic import IsotonicRegression

    rng = np.random.default_rng(events)
    curve = SurvivalCurve(bin_m=0.001)
    work = rng.uniform(1e-6, 0.05, events)
    dirty = rng.random(events) < np.exp(-40.0 * work)
    curve.add(work, dirty)
    bins = np.floor(work / 0.001).astype(int)
    total, still = np.bincount(bins), np.bincount(bins, weights=dirty.astype(float))
    occupied = np.flatnonzero(total)
    centres = (occupied + 0.5) * 0.001
    oracle = IsotonicRegression(increasing=False, y_min=0.0, y_max=1.0, out_of_bounds="clip").fit(
        centres, still[occupied] / total[occupied], sample_weight=total[occupied]
    )
    probe = np.concatenate([rng.uniform(1e-6, 0.08, 5000), centres])  # and every bin centre
    assert np.array_equal(curve(probe).view(np.int64), oracle.predict(probe).view(np.int64))


def test_with_the_tools_work_only_worked_hidden_pixels_fade():
    """work_m: a pixel hidden without work (the forearm) keeps its state; hidden worked ones fade as the uncovered did."""
    alpha = np.zeros(SHAPE)
    alpha[80:160, 100:220] = 1.0
    image = paint(alpha)
    monitor = localized(image)
    grey = (128, 128, 128)
    hand, tool, forearm = (slice(80, 160), slice(100, 130)), (slice(80, 160), slice(130, 160)), (slice(80, 160), slice(190, 220))
    work = np.zeros(SHAPE)

    def observe(hidden, wiped):
        a = alpha.copy()
        for region in wiped:
            a[region] = 0.0
        rgb = paint(a)
        visible = np.ones(SHAPE, bool)
        for region in hidden:
            rgb[region] = grey
            visible[region] = False
        return monitor.observe(rgb, TOP_DOWN, visible, work_m=work.copy())

    observe([forearm], [])
    # The tool slides 0.05 m over columns 130-160 while the forearm hides its own strip:
    # when the hand moves on, a third of those columns is clean.
    work[80:160, 130:160] += 0.05
    observe([tool, forearm], [])
    observe([forearm], [(slice(80, 160), slice(130, 140))])
    # Now the hand hides columns 100-130 while the tool does the same work there.
    work[80:160, 100:130] += 0.05
    third = observe([hand, forearm], [(slice(80, 160), slice(130, 140))])
    seen_dirty = 80 * (190 - 140)  # in view and dirty
    forearm_px = 80 * 30  # hidden since the start, never worked: still dirty
    hand_px = 80 * 30 * (2.0 / 3.0)  # worked 0.05 m while hidden: the survival of the uncovered
    assert third.dirt_px == pytest.approx(seen_dirty + forearm_px + hand_px, rel=1e-6)
    with pytest.raises(ValueError, match="work_m"):
        monitor.observe(image, TOP_DOWN, np.ones(SHAPE, bool), work_m=np.zeros((3, 3)))


def test_frames_that_are_not_readings_do_not_enter_the_period_value():
    """observe(reading=False) refreshes the memory but leaves d_max,i (eq. 21) to the readings."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    visible = np.ones(SHAPE, bool)
    monitor.observe(image, TOP_DOWN, visible, reading=False)
    assert monitor.current_level is None
    wiped = paint(ellipse_alpha() * (np.indices(SHAPE)[1] < 160))
    later = monitor.observe(wiped, TOP_DOWN, visible).dirt_level
    assert monitor.end_period() == later < 0.6


def test_visibility_mask_must_match_the_frame():
    """A visibility mask of another shape is a wiring error (ValueError), not a silent miscount."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    with pytest.raises(ValueError, match="visible mask"):
        monitor.observe(image, TOP_DOWN, np.ones((10, 10), bool))


def test_rgba_and_float_frames_read_like_rgb():
    """An RGBA frame (as getCameraImage gives) and a float [0, 1] frame read like the uint8 RGB one."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    expected = monitor.observe(image, TOP_DOWN).dirt_level
    rgba = np.dstack([image, np.full(SHAPE, 255, np.uint8)])
    assert monitor.observe(rgba, TOP_DOWN).dirt_level == expected
    assert monitor.observe(image / 255.0, TOP_DOWN).dirt_level == expected


def _nan_frame() -> np.ndarray:
    frame = paint(ellipse_alpha()) / 255.0
    frame[10, 10, 1] = np.nan
    return frame


@pytest.mark.parametrize(
    ("frame", "problem"),
    [
        (None, FrameProblem.NO_IMAGE),
        ([[1, 2, 3]], FrameProblem.NO_IMAGE),
        (np.zeros(SHAPE, np.uint8), FrameProblem.WRONG_SHAPE),
        (np.zeros((*SHAPE, 2), np.uint8), FrameProblem.WRONG_SHAPE),
        (np.zeros((0, 0, 3), np.uint8), FrameProblem.WRONG_SHAPE),
        (np.zeros((*SHAPE, 3), np.uint8), FrameProblem.UNIFORM),
        (np.full((*SHAPE, 3), 255, np.uint8), FrameProblem.UNIFORM),
        (_nan_frame(), FrameProblem.NOT_FINITE),
        (np.zeros((*SHAPE, 3), np.int16), FrameProblem.WRONG_DTYPE),
        (paint(ellipse_alpha()).astype(float), FrameProblem.WRONG_DTYPE),
    ],
    ids=["none", "list", "grey", "two-channel", "empty", "black", "white", "nan", "int16", "float-0-255"],
)
def test_corrupt_frames_are_skipped_and_counted(frame, problem):
    """Empty or corrupt frames give a skipped reading with its reason, are counted, never raise."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    good = monitor.observe(image, TOP_DOWN).dirt_level
    reading = monitor.observe(frame, TOP_DOWN)
    assert reading.skipped and reading.dirt_level is None and reading.problem is problem and reading.detail
    assert monitor.frames_skipped == 1 and monitor.skips == {problem: 1}
    assert monitor.frames_observed == 2
    assert monitor.end_period() == good


def test_box_out_of_view_is_skipped():
    """A box outside the image, mostly outside or across the horizon is skipped as BOX_NOT_IN_VIEW; partly outside reads its visible part."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    moved = TOP_DOWN.copy()
    moved[0, 2] += 1000.0
    reading = monitor.observe(image, moved)
    assert reading.problem is FrameProblem.BOX_NOT_IN_VIEW
    mostly_out = TOP_DOWN.copy()
    mostly_out[0, 2] += 180.0  # the box's 101 columns start at u = 290: 30 of them in view
    assert monitor.observe(image, mostly_out).problem is FrameProblem.BOX_NOT_IN_VIEW
    partly_out = TOP_DOWN.copy()
    partly_out[0, 2] += 150.0  # 60 of 101 columns in view (u = 260 .. 319): read over the visible part
    reading = monitor.observe(image, partly_out)
    rows = monitor.pixel_box.height_px
    assert not reading.skipped and reading.box_px == 60 * rows
    assert reading.dirt_level == 0.0  # the sand stays at u = 110 .. 210 of the frame
    beyond = TOP_DOWN.copy()
    beyond[2, 1] = 40.0  # w = 40 y + 1 changes sign inside the box (y from -0.03 to 0.03 m)
    reading = monitor.observe(image, beyond)
    assert reading.problem is FrameProblem.BOX_NOT_IN_VIEW and "horizon" in reading.detail


def test_period_of_only_skipped_frames_has_no_value():
    """A period whose frames were all skipped ends with None, kept in period_values, and blocks eq. (1)."""
    image = paint(ellipse_alpha())
    monitor = localized(image)
    monitor.observe(image, TOP_DOWN)
    first = monitor.end_period()
    monitor.observe(None, TOP_DOWN)
    monitor.observe(np.zeros((*SHAPE, 3), np.uint8), TOP_DOWN)
    assert monitor.end_period() is None
    assert monitor.period_values == (first, None)
    assert not monitor.converged(1.0)


def test_observe_before_localize_raises():
    """observe() without a localized box is a usage error (RuntimeError), not a skipped frame."""
    with pytest.raises(RuntimeError, match="localize"):
        DirtLevelMonitor().observe(paint(ellipse_alpha()), TOP_DOWN)


def test_localize_rejects_an_unusable_frame():
    """localize() needs one good frame: None, a wrong shape or NaN raises ValueError with the reason."""
    with pytest.raises(ValueError, match="no image"):
        DirtLevelMonitor().localize(None, TOP_DOWN)
    with pytest.raises(ValueError, match="shape"):
        DirtLevelMonitor().localize(np.zeros(SHAPE, np.uint8), TOP_DOWN)
    with pytest.raises(ValueError, match="NaN"):
        DirtLevelMonitor().localize(_nan_frame(), TOP_DOWN)


# ---------------------------------------------------------------------------- eq. (1)


def _monitor_with_periods(values: list[float | None]) -> DirtLevelMonitor:
    """A monitor whose closed periods have the given d_max,i (frames of a box with that fill)."""
    monitor = localized(paint(ellipse_alpha()))
    box = monitor.pixel_box
    for value in values:
        if value is not None:
            alpha = np.zeros(SHAPE)
            rows = round(value * box.height_px)
            alpha[box.y_min : box.y_min + rows, box.x_min : box.x_max] = 1.0
            # A speck outside the box keeps a clean frame from being uniform.
            alpha[0, 0] = 1.0
            monitor.observe(paint(alpha), TOP_DOWN)
        monitor.end_period()
    return monitor


@pytest.mark.parametrize(
    ("values", "d_eps", "expected"),
    [
        ([], 0.05, False),
        ([0.5], 0.05, False),
        ([0.5, 0.3], 0.05, False),
        ([0.5, 0.3, 0.28], 0.05, True),
        ([0.3, 0.28, 0.5], 0.05, False),
        ([0.3, 0.3], 0.0, True),
        ([0.3, None], 0.05, False),
    ],
)
def test_convergence_rule_eq1(values, d_eps, expected):
    """Eq. (1): converged iff |d_i - d_(i-1)| <= d_eps over the last two closed periods."""
    assert _monitor_with_periods(values).converged(d_eps) is expected


def test_convergence_rejects_negative_epsilon():
    """A negative or NaN d_eps is a contract violation (ValueError)."""
    with pytest.raises(ValueError, match="d_eps"):
        DirtLevelMonitor().converged(-0.1)
    with pytest.raises(ValueError, match="d_eps"):
        DirtLevelMonitor().converged(float("nan"))
