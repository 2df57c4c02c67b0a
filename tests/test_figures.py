"""Figures as a reader sees them: short ids, legends clear of the data and naming every mark, axes with units.

Drawn from small made-up data (no simulation); a figure is read from matplotlib's objects.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from bootstrap.report.figures import LABEL_CHARS, short_label


@pytest.mark.parametrize("text", ["sponge_s", "x" * LABEL_CHARS, ""])
def test_a_label_within_the_limit_is_unchanged(text):
    """An id of at most LABEL_CHARS characters is drawn as it is."""
    assert short_label(text) == text


def test_a_long_id_keeps_its_head_and_tail_within_the_limit():
    """A 100-character id is cut to LABEL_CHARS with an ellipsis in the middle; ids differing at the end stay apart."""
    first, second = "a" * 98 + "_1", "a" * 98 + "_2"
    shown = short_label(first)
    assert len(shown) == LABEL_CHARS and "\u2026" in shown
    assert shown.startswith("aaaa") and shown.endswith("_1")
    assert short_label(first) != short_label(second)


# ---------------------------------------------------------------------------
# The figures as a reader sees them: drawn from small made-up data, no simulation.


def _boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _phase_arrays():
    import numpy as np

    arrays = {}
    for prefix in ("learning", "main", "execution"):
        arrays.update({f"{prefix}_t_s": np.arange(30) * 0.1, f"{prefix}_force_n": np.full((30, 3), 15.0),
                       f"{prefix}_period": np.repeat(np.arange(3), 10)})
    return arrays


def test_the_phases_legend_sits_below_both_panels_and_names_the_band_the_sensors_and_the_truth():
    """phases_<object>.png: one figure legend (phases, f0 +- rho, each sensor drawn, the truth once) clear of both
    panels, no legend inside them, the force band shaded, and one time axis for force and dirt."""
    import matplotlib.pyplot as plt

    from bootstrap.cycle.records import PeriodSummary
    from bootstrap.report.plots import phases_figure

    periods = tuple(PeriodSummary(1.0, 25.0, 1.0, 0.5 - 0.1 * i, dirt_camera=0.45 - 0.1 * i, dirt_haptic=0.4 - 0.1 * i) for i in range(3))
    arrays = _phase_arrays()
    fig = phases_figure("sponge_s", arrays, arrays, periods, periods, 25.0, 2.5)
    ax_force, ax_dirt = fig.axes
    assert ax_force.get_legend() is None and ax_dirt.get_legend() is None
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        "learning", "adaptation", "execution", "f0 \u00b1 \u03c1 = 25 \u00b1 2.5 N", "camera", "haptic", "truth"]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    assert not any(_boxes_overlap(box, ax.get_tightbbox(renderer)) for ax in (ax_force, ax_dirt))
    assert ax_force.get_shared_x_axes().joined(ax_force, ax_dirt)
    assert [(p.get_y(), p.get_y() + p.get_height()) for p in ax_force.patches] == [(22.5, 27.5)]
    plt.close(fig)


def test_the_dirt_field_is_drawn_in_mm_with_a_colour_bar_marking_the_visibility_threshold():
    """dirt_<object>.png: 2 mm cells give axes in mm; a colour bar with its label and a line at VISIBLE_MASS; each title the trial and its dirt level."""
    import matplotlib.pyplot as plt
    import numpy as np

    from bootstrap.report.plots import dirt_figure
    from bootstrap.surfaces import VISIBLE_MASS

    before, after = np.ones((40, 60)), np.zeros((40, 60))
    fig = dirt_figure("foam", before, after, 0.72, 0.03)
    before_ax, after_ax, bar_ax = fig.axes
    assert before_ax.images[0].get_extent() == [0, 120.0, 0, 80.0]
    assert before_ax.get_xlabel() == "x (mm)" and before_ax.get_ylabel() == "y (mm)"
    assert "before the adaptation trial" in before_ax.get_title() and "0.720" in before_ax.get_title()
    assert "after the adaptation trial" in after_ax.get_title() and "0.030" in after_ax.get_title()
    assert "dirt mass per cell" in bar_ax.get_ylabel()
    assert [tuple(line.get_ydata()) for line in bar_ax.lines] == [(VISIBLE_MASS, VISIBLE_MASS)]
    plt.close(fig)


# a_hat, a, d_hat, d of a full seed-0 campaign: labels of neighbouring points used to run into each other.
CAMPAIGN_PREDICTIONS = [
    ("sponge_s", None, 0.9766, None, 0.04898), ("sponge_m", None, 0.8523, None, 0.04869),
    ("sponge_l", 0.9104, 0.7202, 0.04884, 0.03957), ("styrofoam_cube_s", 0.851, 0.6917, 0.04428, 0.2426),
    ("styrofoam_cube_l", 0.7128, 0.6649, 0.1822, 0.2909), ("rolled_towel", 0.7704, 0.9434, 0.001949, 0.1346),
    ("styrofoam_ball", 0.7134, 0.5908, 0.1028, 0.4818), ("cardboard_box", 0.8326, 0.7099, 0.1514, 0.1431),
    ("plastic_bottle", 1.11, 0.9553, 0.04993, 0.2625), ("metal_can", 0.7704, 0.813, 0.1253, 0.3981),
    ("toilet_paper", 0.5122, 0.6583, 0.253, 0.1019), ("foam", 0.8406, 0.8559, 0.06852, 0.02625),
]


def test_prediction_labels_cover_no_other_label_or_point_and_stay_inside_their_panel():
    """predictions.png of a full campaign: every object's label clear of the others and of the other points, inside
    its axes; an object has one colour in both panels."""
    import matplotlib.pyplot as plt

    from bootstrap.report.figures import place_labels
    from bootstrap.report.plots import predictions_figure

    fig = predictions_figure(CAMPAIGN_PREDICTIONS)
    renderer = fig.canvas.get_renderer()
    colours = []
    for ax in fig.axes:
        labels = ax.texts
        assert len(labels) == 10
        boxes = [label.get_window_extent(renderer) for label in labels]
        frame = ax.get_window_extent(renderer)
        for k, box in enumerate(boxes):
            assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1, labels[k].get_text()
            assert not any(_boxes_overlap(box, other) for other in boxes[k + 1:]), labels[k].get_text()
            for j, label in enumerate(labels):
                x, y = ax.transData.transform(label.xy)
                assert j == k or not _boxes_overlap(box, type(box).from_extents(x - 3, y - 3, x + 3, y + 3)), labels[k].get_text()
        colours.append({label.get_text(): tuple(c.get_facecolor()[0]) for label, c in zip(labels, ax.collections)})
    assert colours[0] == colours[1]
    place_labels(fig.axes[0])  # idempotent on a placed panel, and harmless on one with no labels
    plt.close(fig)


def _sweep_frames():
    import pandas as pd

    stats = pd.DataFrame({
        "sensor": ["camera", "camera", "haptic", "haptic"], "object": ["sponge_s", "metal_can"] * 2,
        "a_mean": [0.98, 0.82, 0.98, 0.82], "a_ci_low": [0.97, 0.75, 0.97, 0.75], "a_ci_high": [0.99, 0.9, 0.99, 0.9],
        "a_hat_mean": [float("nan"), 0.93] * 2, "a_hat_ci_low": [float("nan"), 0.92] * 2, "a_hat_ci_high": [float("nan"), 0.94] * 2,
    })
    curve = pd.DataFrame({
        "sensor": ["camera", "camera", "haptic", "haptic"], "iteration": [1, 2, 1, 2], "n": [2] * 4,
        "execution_mean": [80.0, 107.0] * 2, "execution_ci_low": [30.0, 90.0] * 2, "execution_ci_high": [130.0, 124.0] * 2,
        "adaptation_mean": [80.0, 119.0] * 2, "adaptation_ci_low": [30.0, 70.0] * 2, "adaptation_ci_high": [130.0, 160.0] * 2,
    })
    return stats, curve


def test_sweep_figures_give_a_condition_one_colour_keep_legends_off_the_data_and_equal_series_apart():
    """amplitude.png and learning_curve.png with two conditions of equal values: a colour per condition in both
    figures (the prediction hatched), each legend outside its axes, and every series visible at its own x."""
    import matplotlib.pyplot as plt

    from bootstrap.report.sweep_plots import _bars, _draw_learning_curve

    stats, curve = _sweep_frames()
    fig, (bars, steps) = plt.subplots(1, 2, figsize=(14, 4))
    _bars(bars, stats, ["sensor"], ("a", "a_hat"), ["sponge_s", "metal_can"])
    _draw_learning_curve(steps, curve, ["sensor"])
    fig.tight_layout()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in (bars, steps):
        assert not _boxes_overlap(ax.get_legend().get_window_extent(renderer), ax.get_window_extent(renderer))
    edge = {}
    for container in bars.containers:
        if hasattr(container, "patches"):
            metric, condition = container.get_label().split(" ", 1)
            edge.setdefault(condition, set()).add(container.patches[0].get_edgecolor())
            assert bool(container.patches[0].get_hatch()) == (metric == "a_hat")
    assert all(len(c) == 1 for c in edge.values()) and len(set.union(*edge.values())) == 2
    series = steps.containers
    assert len(series) == 4
    xs = [tuple(container.lines[0].get_xdata()) for container in series]
    assert len(set(x[0] for x in xs)) == 4 and all(abs(x[0] - 1) <= 0.15 + 1e-9 for x in xs)
    line_colour = {container.get_label().split(" ", 1)[1]: container.lines[0].get_color() for container in series}
    assert {c: {plt.matplotlib.colors.to_hex(line_colour[c])} for c in line_colour} == {
        c: {plt.matplotlib.colors.to_hex(e) for e in edge[c]} for c in edge}
    plt.close(fig)


def test_sweep_figures_say_how_many_seeds_each_mean_is_over(tmp_path):
    """The titles give the runs behind each interval (a wide one with 2 seeds may run below zero): one count, or a range."""
    import matplotlib.pyplot as plt

    from bootstrap.report.sweep_plots import _draw_learning_curve, _runs_label

    stats, curve = _sweep_frames()
    assert _runs_label(curve) == "2 seeds"
    assert _runs_label(stats.assign(n=[3, 2, 3, 3])) == "2-3 seeds" and _runs_label(stats.assign(n=1)) == "1 seed"
    fig, ax = plt.subplots()
    _draw_learning_curve(ax, curve, ["sensor"])
    assert ax.get_title().endswith("over 2 seeds")
    plt.close(fig)


class _Motion:
    """A stroke record as the haptic figures read it: time (s), wrist force (N), TCP (m), the pushed samples."""

    def __init__(self, n: int, pushed: slice | None = None):
        import numpy as np

        self.t_s = np.arange(n) * 0.01
        self.force_n = np.tile([0.0, 0.0, -25.0], (n, 1))
        self.tcp_m = np.column_stack([np.linspace(0.0, 0.2, n), np.full(n, 0.35), np.full(n, 0.77)])
        self.disturbed = np.zeros(n, dtype=bool)
        if pushed is not None:
            self.disturbed[pushed] = True

    def __len__(self) -> int:
        return len(self.t_s)


def _haptic_result(task: str, recovery: bool):
    """A made-up `HapticResult` with what the figures read: absorb's dirt map or a board of chippings, pushes, and a
    recovery that was run or not."""
    from types import SimpleNamespace

    import numpy as np

    from bootstrap.haptic import SampleLabel
    from bootstrap.haptic.particles import ParticleSet

    rng = np.random.default_rng(0)
    motion = _Motion(200, slice(50, 80))
    recovery_motion = _Motion(100 if recovery else 0)
    labels = np.full(200, int(SampleLabel.CONTACT))
    labels[50:80] = int(SampleLabel.REJECTED)
    particles = ParticleSet(rng.uniform(0.0, 0.2, (500, 2)) + [0, 0.25], np.ones(500, dtype=bool))
    board = None if task == "absorb" else SimpleNamespace(region=(-0.05, 0.25, 0.25, 0.48))
    if board is None:
        maps = {key: rng.uniform(0, 1, (40, 50)).astype(np.float32) for key in ("start", "after", "recovered")}
    else:
        maps = {key: np.column_stack([rng.uniform(0, 0.2, (50, 2)) + [0, 0.3], np.full(50, 0.8)]) for key in ("start", "after", "recovered")}
        maps["after"][0] = (0.1, 0.1, 0.7)  # one chipping off the board
    waypoints = np.array([[0.05, 0.35], [0.1, 0.4]]) if recovery else np.empty((0, 2))
    return SimpleNamespace(
        task=task, tool="sponge_s", pushes=1, disturbed_precision=0.9, disturbed_recall=1.0,
        truth_remaining=0.5, estimated_remaining=0.4, after_recovery_truth=0.1, after_recovery_estimated=0.05,
        scenario=SimpleNamespace(surface_z_m=0.78, board=board, goal_region=(0.15, 0.3, 0.24, 0.43) if task == "collect" else None),
        model=SimpleNamespace(f_norm_n=25.0), motion=motion, recovery_motion=recovery_motion,
        estimates={"start": particles, "after": particles, "recovered": particles, "motion": SimpleNamespace(labels=labels),
                   "recovery": SimpleNamespace(labels=np.full(len(recovery_motion), int(SampleLabel.CONTACT))) if recovery else None},
        truth_maps=maps, truth_extent_m=(0.0, 0.25, 0.2, 0.45), waypoints_m=waypoints,
        recovery=[SimpleNamespace(path_xy_m=[(0.0, 0.35), (0.2, 0.35)])] if recovery else [],
    )


def _drawn(monkeypatch, draw, result):
    """The figure ``draw`` (a haptic plot function) hands to save_figure, left open for the test to read."""
    import bootstrap.report.haptic_plots as haptic_plots

    figures = []
    monkeypatch.setattr(haptic_plots, "save_figure", lambda fig, path, dpi: figures.append(fig) or path)
    draw(result, "unused.png")
    (fig,) = figures
    fig.canvas.draw()
    return fig


@pytest.mark.parametrize("task, recovery", [("absorb", False), ("collect", True), ("skim", False)])
def test_the_particle_maps_name_every_mark_and_say_when_no_recovery_was_run(monkeypatch, task, recovery):
    """<task>_particles.png: one legend below the panels naming each kind of mark drawn, outside every panel; absorb's
    dirt map has a colour bar; without a recovery stroke both recovery panels say so; the waypoints' colour is none
    of the samples' labels."""
    import matplotlib.pyplot as plt

    from bootstrap.report.haptic_plots import GREEN, RECOVERY, RED, plot_particles

    fig = _drawn(monkeypatch, plot_particles, _haptic_result(task, recovery))
    (legend,) = fig.legends
    names = [t.get_text() for t in legend.get_texts()]
    expected = {"estimated particle", "TCP, contact sample", "TCP, rejected sample"}
    expected |= {"dirt (truth)"} if task == "absorb" else {"chipping on the board (truth)", "chipping off the board (truth)", "board"}
    expected |= {"goal region"} if task == "collect" else set()
    expected |= {"KDE waypoint, recovery stroke"} if recovery else set()
    assert set(names) == expected
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == 6
    renderer = fig.canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    assert not any(_boxes_overlap(box, ax.get_window_extent(renderer)) for ax in fig.axes)
    assert (len(fig.axes) == 7) == (task == "absorb")  # the colour bar
    said = [ax for ax in panels if any(t.get_text() == "no recovery stroke was run" for t in ax.texts)]
    assert [ax.get_title().split(":")[0] for ax in said] == ([] if recovery else ["truth, after recovery", "estimate, after recovery"])
    assert RECOVERY not in (GREEN, RED)
    plt.close(fig)


@pytest.mark.parametrize("pushes", [0, 1])
def test_the_force_trace_names_the_normal_force_line_and_the_pushed_shading_in_its_legend(monkeypatch, pushes):
    """<task>_force_height.png: the legend (below the panels) has contact, rejected, f_norm and, when pushed, the
    shading, each once; the time axis says only time."""
    import matplotlib.pyplot as plt

    from bootstrap.report.haptic_plots import plot_force_height

    result = _haptic_result("collect", True)
    if not pushes:
        result.motion.disturbed[:] = False
    fig = _drawn(monkeypatch, plot_force_height, result)
    (legend,) = fig.legends
    names = [t.get_text() for t in legend.get_texts()]
    assert names == (["pushed (truth)"] if pushes else []) + ["contact", "rejected", "f_norm = 25 N, eq. (3)"]
    assert fig.axes[1].get_xlabel() == "time (s)"
    plt.close(fig)


def _mtrnn_figures(monkeypatch):
    """Figs. 8, 10 and 11 of a made-up paper-3 run, as `mtrnn plot` draws them, left open for the test to read."""
    import numpy as np

    import bootstrap.report.mtrnn_plots as mtrnn_plots
    from bootstrap.learned.normalise import Ranges

    figures = []
    monkeypatch.setattr(mtrnn_plots, "save_figure", lambda fig, path, dpi: figures.append(fig) or path)
    rng = np.random.default_rng(0)
    joints = Ranges(np.full(7, -1.0), np.full(7, 1.0))
    demos = [(f"cube_{k}", joints.scale(rng.uniform(-1, 1, (108, 7)))) for k in (1, 2)]
    arrays = {"trial_joints": rng.uniform(-1, 1, (108, 7)), "trial_tactile": rng.uniform(0, 2, (108, 12))}
    mtrnn_plots._trajectories(Path("."), "untrained_1", arrays, joints, demos)
    mtrnn = {"demonstration_targets": ["cube", "cube", "bowl", "bowl"]}
    trials = [("untrained_1", rng.normal(size=13).tolist()) for _ in range(3)]
    mtrnn_plots._pca(Path("."), mtrnn, rng.normal(size=(4, 13)), trials)
    for fig in figures:
        fig.canvas.draw()
    return figures


def test_paper3_legends_sit_outside_the_traces_and_the_pca_names_its_model_and_counts(monkeypatch):
    """joints_<target>.png's and cs_pca.png's legends are outside their axes; the PCA's title names the model and its
    legend how many points each target has; the tactile axis says what its force is."""
    import matplotlib.pyplot as plt

    from bootstrap.learned.keys import FULL_MODEL

    joints, tactile, pca = _mtrnn_figures(monkeypatch)
    for fig in (joints, pca):
        ax = fig.axes[0]
        renderer = fig.canvas.get_renderer()
        assert not _boxes_overlap(ax.get_legend().get_window_extent(renderer), ax.get_window_extent(renderer))
    assert "scaled to [-0.9, 0.9]" in joints.axes[0].get_ylabel()
    assert tactile.axes[0].get_ylabel() == "module force, sum of 4 taxels (N)"
    assert FULL_MODEL.replace("_", " + ") in pca.axes[0].get_title()
    assert [t.get_text() for t in pca.axes[0].get_legend().get_texts()] == ["cube (2)", "bowl (2)", "untrained_1 (3)"]
    for fig in (joints, tactile, pca):
        plt.close(fig)


def test_a_cae_sequence_is_named_as_a_reader_names_it():
    """cae.png's titles: experiment 1's learned trial as 'experiment 1, trial N', a demonstration as logged."""
    from bootstrap.learned.keys import EXP1_LEARNED
    from bootstrap.report.mtrnn_plots import _sequence_name

    assert _sequence_name(f"{EXP1_LEARNED} 1") == "experiment 1, trial 1"
    assert _sequence_name("demonstration 2") == "demonstration 2"
