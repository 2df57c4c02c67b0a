"""Physical scenarios of the haptic paper: chippings, pushes, strokes, determinism and the CLI's bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bootstrap.catalog import load_catalog
from bootstrap.haptic import SampleLabel
from bootstrap.experiments.haptic_plans import PushSettings, build_scenario, lane_positions, plan_pushes, recovery_strokes
from bootstrap.experiments.haptic_scenarios import HapticOptions, disturbance_scores, run_haptic_task
from bootstrap.geometry import footprint_half_extents
from bootstrap.sensors.haptic import tool_footprint
from bootstrap.sim.chippings import BoardSpec, ChippingSpec, draw_chippings
from bootstrap.sim.world import World, WorldConfig
from bootstrap.skills.strokes import Push, Stroke, execute_strokes

ROOT = Path(__file__).resolve().parent.parent
CATALOG = load_catalog()
CONFIG = WorldConfig()
CX, CY = CONFIG.wipe_centre_xy_m


@pytest.fixture
def sponge_world():
    world = World(CATALOG["sponge_s"], CONFIG, np.random.default_rng(0))
    yield world
    world.close()


def test_chippings_are_drawn_inside_the_spawn_region_with_paper_sizes():
    """The seeded layout lies in the spawn region, with diameters in the paper's 2-6 mm."""
    spec = ChippingSpec(count=500, spawn_region=(0.0, 0.3, 0.1, 0.4))
    xy, radii = draw_chippings(np.random.default_rng(4), spec)
    assert xy.shape == (500, 2) and radii.shape == (500,)
    assert np.all((xy[:, 0] >= 0.0) & (xy[:, 0] <= 0.1) & (xy[:, 1] >= 0.3) & (xy[:, 1] <= 0.4))
    assert radii.min() >= 0.001 and radii.max() <= 0.003
    again, _ = draw_chippings(np.random.default_rng(4), spec)
    assert np.array_equal(xy, again)


def test_chippings_spawn_on_the_board_and_are_counted_right(sponge_world):
    """Spawned chippings rest on the board inside the spawn area; the counts follow their positions."""
    world = sponge_world
    board = BoardSpec((CX, CY), (0.15, 0.11))
    spawn = (CX - 0.05, CY - 0.05, CX + 0.05, CY + 0.05)
    bed = world.add_chipping_bed(board, ChippingSpec(count=60, spawn_region=spawn), tool_footprint(world.spec), np.random.default_rng(1))
    world.park_arm()
    world.settle(0.5)
    positions = bed.positions_m()
    assert positions.shape == (60, 3)
    assert np.allclose(positions[:, 2], bed.surface_z_m + bed.radii_m, atol=5e-4)
    assert np.allclose(positions[:, :2], bed.initial_xy_m, atol=1e-3)
    assert bed.fraction_on_board() == 1.0
    assert bed.fraction_outside(spawn) == pytest.approx(0.0)
    half = (CX - 0.05, CY - 0.05, CX, CY + 0.05)
    left = np.mean(positions[:, 0] <= CX)
    assert bed.fraction_outside(half) == pytest.approx(1.0 - left)
    # Oracle on made-up positions: two on the board in the region, one off the board, one on the table.
    made_up = np.array(
        [[CX, CY, bed.surface_z_m + 0.002], [CX + 0.01, CY, bed.surface_z_m + 0.002],
         [CX + 0.3, CY, bed.surface_z_m + 0.002], [CX, CY, CONFIG.table_top_z_m + 0.002]]
    )
    assert bed.on_board(made_up).tolist() == [True, True, False, False]
    assert bed.fraction_outside((CX - 0.02, CY - 0.02, CX + 0.02, CY + 0.02), made_up) == pytest.approx(0.5)


def test_chipping_pushed_off_the_edge_lands_on_the_table_and_counts_as_off(sponge_world):
    """A chipping beyond the board's edge falls onto the table (it collides with it) and is off the board."""
    from bootstrap.sim.bullet import pybullet

    world = sponge_world
    board = BoardSpec((CX, CY), (0.10, 0.10))
    bed = world.add_chipping_bed(board, ChippingSpec(count=3, spawn_region=(CX, CY, CX + 0.01, CY + 0.01)), tool_footprint(world.spec), np.random.default_rng(2))
    world.park_arm()
    chip = int(bed.ids[0])
    pybullet.resetBasePositionAndOrientation(chip, [CX + 0.13, CY, bed.surface_z_m + 0.01], [0, 0, 0, 1], physicsClientId=world._client)
    world.settle(0.6)
    position = bed.positions_m()[0]
    assert position[2] == pytest.approx(CONFIG.table_top_z_m + bed.radii_m[0], abs=5e-4)
    assert not bed.on_board()[0]
    assert bed.fraction_on_board() == pytest.approx(2 / 3)


def test_push_lifts_the_tool_while_the_wrist_force_stays_high(sponge_world):
    """During a push the saturated eq. (2) loop lifts the tool off the table, yet the normal force reads >= f0."""
    world = sponge_world
    surface = CONFIG.table_top_z_m
    stroke = Stroke(((CX - 0.08, CY - 0.03), (CX + 0.08, CY - 0.03)))
    push = Push(stroke=0, start_s=0.5, duration_s=0.7, force_n=(4.0, 0.0, 55.0))
    motion = execute_strokes(world, [stroke], surface, pushes=[push])
    pushed = motion.disturbed
    assert 0.6 * 60 <= pushed.sum() <= 0.75 * 60
    slide = motion.phase == 2
    pressing = slide & ~pushed & (-motion.force_n[:, 2] > 20.0)
    contact_z = np.median(motion.tcp_m[pressing, 2])
    assert -0.04 < contact_z - surface < -0.02  # the soft sponge sinks ~3 cm at 25 N
    last_half = np.flatnonzero(pushed)[len(np.flatnonzero(pushed)) // 2 :]
    assert np.all(motion.tcp_m[last_half, 2] > surface + 0.01)  # off the table
    assert np.all(-motion.force_n[last_half, 2] >= 25.0)  # ... while the sensor reads the push
    end = np.flatnonzero(slide)[-10:]  # back on the table before the stroke's end
    assert np.all(np.abs(motion.tcp_m[end, 2] - contact_z) < 0.01) and np.all(-motion.force_n[end, 2] > 5.0)


def test_stroke_pushes_chippings_ahead_of_the_tool(sponge_world):
    """A stroke over a lane of chippings carries them to its end; none sinks into the board."""
    world = sponge_world
    board = BoardSpec((CX, CY), (0.15, 0.11))
    spawn = (CX - 0.06, CY - 0.02, CX, CY + 0.02)
    tool = tool_footprint(world.spec)
    bed = world.add_chipping_bed(board, ChippingSpec(count=25, spawn_region=spawn), tool, np.random.default_rng(3))
    end_x = CX + 0.08
    stroke = Stroke(((CX - 0.11, CY), (end_x, CY)))
    execute_strokes(world, [stroke], bed.surface_z_m)
    world.settle(0.3)
    positions = bed.positions_m()
    ex, _ = footprint_half_extents(tool)
    assert np.all(positions[:, 2] > bed.surface_z_m)
    assert np.all(positions[:, 0] > end_x - ex - 0.005)  # under or ahead of the tool where it stopped
    assert np.all(positions[:, 0] < end_x + ex + 0.02)


def test_pushes_are_seeded_spread_and_within_their_ranges():
    """Pushes are deterministic per seed, one per stroke while strokes last, inside their ranges and windows."""
    strokes = [Stroke(((0.0, 0.0), (0.24, 0.0))), Stroke(((0.0, 0.1), (0.24, 0.1)))]
    settings = PushSettings()
    slide_s = 0.24 / 0.08
    first = plan_pushes(np.random.default_rng(7), 2, strokes, 0.08, settings)
    assert first == plan_pushes(np.random.default_rng(7), 2, strokes, 0.08, settings)
    assert sorted(p.stroke for p in first) == [0, 1]
    for push in first:
        assert settings.settle_s <= push.start_s
        assert push.start_s + push.duration_s <= slide_s - settings.tail_s + 1e-9
        assert settings.duration_s[0] <= push.duration_s <= settings.duration_s[1]
        assert settings.up_force_n[0] <= push.force_n[2] <= settings.up_force_n[1]
        assert settings.side_force_n[0] <= np.hypot(*push.force_n[:2]) <= settings.side_force_n[1]
    three = plan_pushes(np.random.default_rng(7), 3, strokes, 0.08, settings)
    shared = sorted((p for p in three if p.stroke == three[-1].stroke), key=lambda p: p.start_s)
    assert len(shared) == 2 or len(three) == 3
    assert plan_pushes(np.random.default_rng(7), 0, strokes, 0.08, settings) == ()


def test_lanes_cover_the_interval_with_overlap():
    """Lane centres put the tool's edges on the interval's ends and overlap neighbours."""
    lanes = lane_positions(0.0, 0.14, 0.045)
    assert lanes[0] - 0.045 == pytest.approx(0.0) and lanes[-1] + 0.045 == pytest.approx(0.14)
    assert np.all(np.diff(lanes) <= 2 * 0.045 * 0.8 + 1e-12)
    assert lane_positions(0.0, 0.05, 0.045).tolist() == [pytest.approx(0.025)]


@pytest.mark.parametrize("task", ["absorb", "collect", "skim"])
def test_scenarios_and_recovery_plans_fit_the_task(task):
    """Planned strokes cover the medium; collect's strokes and recovery end with the tool in the goal."""
    world = World(CATALOG["sponge_s"], CONFIG, np.random.default_rng(0))
    try:
        tool = tool_footprint(world.spec)
    finally:
        world.close()
    scenario = build_scenario(task, CONFIG, tool)
    ex, ey = footprint_half_extents(tool)
    path = np.concatenate([np.asarray(s.path_xy_m) for s in scenario.strokes])
    x0, y0, x1, y1 = scenario.medium_region
    assert path[:, 0].min() - ex <= x0 and path[:, 0].max() + ex >= x1
    assert path[:, 1].min() - ey <= y0 + 1e-9 and path[:, 1].max() + ey >= y1 - 1e-9
    if task != "absorb":  # the strokes land before the medium: nothing lies under the landing tool
        assert all(stroke.path_xy_m[0][0] + ex < x0 for stroke in scenario.strokes)
    waypoints = np.array([[x0 + 0.03, y0 + 0.02], [x0 + 0.05, y1 - 0.01]])
    plan = recovery_strokes(scenario, waypoints, tool)
    assert len(plan) == 2
    if task == "collect":
        gx0, gy0, gx1, gy1 = scenario.goal_region
        for stroke in (*scenario.strokes, *plan):
            x, y = stroke.path_xy_m[-1]
            assert gx0 <= x - ex and x + ex <= gx1 and gy0 <= y - ey and y + ey <= gy1
    if task == "skim":
        edge = scenario.board.region[2]
        assert all(stroke.path_xy_m[-1][0] - ex > edge for stroke in (*scenario.strokes, *plan))
    single = recovery_strokes(scenario, waypoints[:1], tool)
    assert len(single) == (1 if task == "absorb" else 2)
    lanes = {round(point[0 if task == "absorb" else 1], 6) for stroke in single for point in stroke.path_xy_m}
    assert len(lanes) >= 2  # two lanes: never one line of samples


def test_disturbance_scores_oracle():
    """Precision and recall of REJECTED against pushed samples, None where undefined."""
    labels = np.array([SampleLabel.REJECTED, SampleLabel.REJECTED, SampleLabel.CONTACT, SampleLabel.NO_CONTACT])
    pushed = np.array([True, False, True, False])
    assert disturbance_scores(labels, pushed) == (0.5, 0.5)
    assert disturbance_scores(labels, np.zeros(4, bool)) == (0.0, None)
    assert disturbance_scores(np.full(4, SampleLabel.CONTACT), np.zeros(4, bool)) == (None, None)


@pytest.mark.slow
def test_collect_scenario_is_deterministic_for_a_seed():
    """The same seed gives the same figures, twice (small scene: 40 chippings, 500 particles)."""
    options = HapticOptions(task="collect", pushes=1, seed=3, chippings=40, particles=500)
    first = run_haptic_task(CATALOG["sponge_s"], options).to_dict()
    second = run_haptic_task(CATALOG["sponge_s"], options).to_dict()
    first.pop("wall_s"), second.pop("wall_s")
    assert first == second
    assert first["disturbed_recall"] is not None and first["disturbed_recall"] > 0.5


# ------------------------------------------------------------------------ CLI
@pytest.mark.parametrize(
    "args, fragment",
    [
        (["haptic", "sweep"], "TASK 'sweep'"),
        (["haptic", "collect", "--push", "7"], "--push = 7"),
        (["haptic", "collect", "--push", "-1"], "--push = -1"),
        (["haptic", "collect", "--push", "two"], "--push"),
        (["haptic", "collect", "--seed", "-2"], "--seed = -2"),
        (["haptic", "collect", "--tool", "broom"], "unknown object 'broom'"),
        (["haptic", "skim", "--plot", "afile.txt"], "--plot afile.txt"),
        (["haptic", "skim", "--plot", "afile.txt/figs"], "afile.txt is not a directory"),
        (["haptic", "absorb", "--catalog", "nowhere"], "--catalog nowhere"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line_and_writes_nothing(run, tmp_path, args, fragment):
    """Bad TASK/--push/--seed/--tool/--plot/--catalog: exit 2, one stderr line naming it, no traceback, nothing written."""
    (tmp_path / "afile.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    result = run(args, tmp_path)
    code, out, err = result.returncode, result.stdout, result.stderr
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err and out == ""
    assert fragment in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.slow
def test_cli_bad_input_in_a_fresh_process_has_no_traceback(tmp_path):
    """As a user sees it: a bad TASK in its own process prints one line and exits 2."""
    result = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "haptic", "mop"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == ["bootstrap: TASK 'mop': must be one of absorb, collect, skim"]


@pytest.mark.parametrize("tool", ["styrofoam_ball", "styrofoam_cube_s"])
def test_a_stiff_tool_stays_on_the_table_while_it_slides(tool):
    """Eq. (2) on the period-mean wrist force must not bounce a stiff tool at half the control rate.

    With the paper's k_f the styrofoam tools' slides alternated +43 / -5 N every control
    step, off the table every other sample (docs/decisions.md, "Haptic estimator").
    """
    world = World(CATALOG[tool], CONFIG, np.random.default_rng(0))
    try:
        stroke = Stroke(((CX - 0.06, CY - 0.03), (CX + 0.06, CY - 0.03)))
        motion = execute_strokes(world, [stroke], CONFIG.table_top_z_m)
    finally:
        world.close()
    slide = np.flatnonzero(motion.phase == 2)[10:]  # after the landing
    normal = -motion.force_n[slide, 2]
    assert np.mean(normal < 5.0) < 0.02
    assert np.all(np.abs(normal - 25.0) < 10.0)
