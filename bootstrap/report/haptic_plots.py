"""Figures and the console table of a haptic scenario (`bootstrap haptic`), matplotlib Agg, Rich.

* ``<task>_force_height.png`` -- haptic-effect-inference Figs. 2 and 10: the normal
  force and the TCP height over time, samples the estimator took as contact in green
  and as rejected (a disturbance) in red, the truly pushed intervals shaded; the
  recovery motion follows after a gap.
* ``<task>_particles.png`` -- Figs. 7, 10 and 11: the estimated particles against the
  ground truth (chippings or dirt) before the motion, after the disturbed motion and
  after the recovery, with the TCP path (green contact, red rejected), the goal region
  (collect) or the board (skim), and the KDE recovery waypoints and strokes (purple);
  absorb's dirt map with a colour bar; a recovery column without a stroke says so.

Each figure has one legend below its panels, naming every kind of mark it draws.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from bootstrap.files import make_output_dir
from bootstrap.haptic import SampleLabel
from bootstrap.report.figures import save_figure, short_label

GREEN, RED, GREY = "#2ca02c", "#d62728", "#9a9a9a"
CHIPPING, PARTICLE, BOARD, RECOVERY = "#1f77b4", "#ff7f0e", "#8c564b", "#9467bd"
"""Truth chippings, estimated particles, the board's outline, the planned recovery (waypoints and strokes):
each colour means one thing in both figures (green and red are the samples' labels, contact and rejected)."""

REMAINING_MEANING = {
    "collect": "share of chippings outside the goal region",
    "skim": "share of chippings still on the board",
    "absorb": "dirt level (visibly dirty share of the dirt's box)",
}
"""What a task's remaining share is, in the figures' titles and the console table."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _intervals(mask: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals (start, end) (s) where ``mask`` (T,) is True."""
    out, start = [], None
    for i, on in enumerate(mask):
        if on and start is None:
            start = t[i]
        if not on and start is not None:
            out.append((start, t[i - 1]))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def plot_force_height(result: Any, path: Path) -> Path:
    """Normal force and TCP height over time with contact / rejected samples (Figs. 2, 10)."""
    plt = _pyplot()
    fig, (ax_force, ax_height) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    surface = result.scenario.surface_z_m
    offset = 0.0
    for name, motion, estimate in (
        ("motion", result.motion, result.estimates.get("motion")),
        ("recovery", result.recovery_motion, result.estimates.get("recovery")),
    ):
        if len(motion) == 0:
            continue
        t = motion.t_s + offset
        normal = -motion.force_n[:, 2]
        height_mm = (motion.tcp_m[:, 2] - surface) * 1000.0
        for start, end in _intervals(motion.disturbed, t):
            for ax in (ax_force, ax_height):
                ax.axvspan(start, end, color=RED, alpha=0.12, lw=0, label="pushed (truth)" if ax is ax_force else None)
        for ax, values in ((ax_force, normal), (ax_height, height_mm)):
            ax.plot(t, values, color=GREY, lw=0.8)
        if estimate is not None:
            labels = estimate.labels
            for label, colour, text in ((SampleLabel.CONTACT, GREEN, "contact"), (SampleLabel.REJECTED, RED, "rejected")):
                chosen = labels == label
                first = name == "motion"
                ax_force.scatter(t[chosen], normal[chosen], s=6, color=colour, label=text if first else None)
                ax_height.scatter(t[chosen], height_mm[chosen], s=6, color=colour)
        ax_force.axvline(offset, color="k", lw=0.5, ls=":")
        ax_force.text(offset, 1.0, f" {name}", transform=ax_force.get_xaxis_transform(), va="bottom", fontsize=8)
        offset = float(t[-1]) + 1.0
    ax_force.axhline(result.model.f_norm_n, color="k", lw=0.6, ls="--", label=f"f_norm = {result.model.f_norm_n:g} N, eq. (3)")
    ax_force.set_ylabel("normal force -f_z (N)")
    handles, labels = ax_force.get_legend_handles_labels()
    shown = dict(zip(labels, handles))  # one entry per label (a push shades one span per interval)
    fig.legend(shown.values(), shown.keys(), loc="lower center", ncol=len(shown), fontsize=8, frameon=False)
    ax_height.set_ylabel("TCP height above surface (mm)\n(the undeformed tool face)")
    ax_height.set_xlabel("time (s)")
    ax_force.set_title(
        f"{result.task} with {short_label(result.tool)}, {result.pushes} push(es): disturbed samples found with precision "
        f"{_fmt(result.disturbed_precision)}, recall {_fmt(result.disturbed_recall)}", pad=14
    )
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save_figure(fig, path, dpi=120)


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}"


def _rect(ax, region, **style) -> None:
    import matplotlib.patches as patches

    x0, y0, x1, y1 = region
    ax.add_patch(patches.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, **style))


def plot_particles(result: Any, path: Path) -> Path:
    """Estimated particles against the ground truth at start, after the motion and after recovery (Figs. 7, 10, 11).

    One legend below the panels names every mark; absorb's dirt map has a colour bar with the
    visibility threshold; the recovery column says so when no recovery stroke was run.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from bootstrap.surfaces import VISIBLE_MASS

    plt = _pyplot()
    scenario = result.scenario
    stages = (
        ("start", "before", None, None),
        ("after", "after the disturbed motion", result.motion, result.estimates.get("motion")),
        ("recovered", "after recovery", result.recovery_motion, result.estimates.get("recovery")),
    )
    fig, axes = plt.subplots(2, 3, figsize=(13, 9.2), sharex=True, sharey=True, layout="constrained")
    figures = {
        "start": (None, None),
        "after": (result.truth_remaining, result.estimated_remaining),
        "recovered": (result.after_recovery_truth, result.after_recovery_estimated),
    }
    image = None
    off_board = False
    for column, (key, title, motion, estimate) in enumerate(stages):
        truth_ax, estimate_ax = axes[0, column], axes[1, column]
        truth = result.truth_maps[key]
        if scenario.board is None:
            extent = result.truth_extent_m
            image = truth_ax.imshow(
                truth, origin="lower", extent=(extent[0], extent[2], extent[1], extent[3]), cmap="RdPu", vmin=0.0, vmax=1.0
            )
        else:
            board = scenario.board.region
            on = (truth[:, 0] >= board[0]) & (truth[:, 0] <= board[2]) & (truth[:, 1] >= board[1]) & (truth[:, 1] <= board[3])
            on &= truth[:, 2] >= scenario.surface_z_m
            off_board |= bool((~on).any())
            truth_ax.scatter(truth[on, 0], truth[on, 1], s=4, color=CHIPPING)
            truth_ax.scatter(truth[~on, 0], truth[~on, 1], s=4, color=GREY, marker="x")
        particles = result.estimates[key]
        estimate_ax.scatter(particles.positions[particles.active, 0], particles.positions[particles.active, 1], s=1, color=PARTICLE)
        for ax in (truth_ax, estimate_ax):
            if scenario.board is not None:
                _rect(ax, scenario.board.region, color=BOARD, lw=1.2)
            if scenario.goal_region is not None:
                _rect(ax, scenario.goal_region, color=GREEN, lw=1.2, ls="--")
            if motion is not None and estimate is not None and len(motion):
                labels = estimate.labels
                for label, colour in ((SampleLabel.CONTACT, GREEN), (SampleLabel.REJECTED, RED)):
                    chosen = labels == label
                    ax.scatter(motion.tcp_m[chosen, 0], motion.tcp_m[chosen, 1], s=2, color=colour)
            if key == "recovered" and not len(result.recovery_motion):
                ax.text(0.5, 0.03, "no recovery stroke was run", transform=ax.transAxes, ha="center", va="bottom",
                        fontsize=8, color="k", bbox={"facecolor": "white", "edgecolor": GREY, "alpha": 0.8})
            ax.set_aspect("equal")
        if key == "after" and len(result.waypoints_m):
            for stroke in result.recovery:
                xy = np.asarray(stroke.path_xy_m)
                estimate_ax.plot(xy[:, 0], xy[:, 1], color=RECOVERY, lw=1.5)
            estimate_ax.scatter(result.waypoints_m[:, 0], result.waypoints_m[:, 1], s=70, color=RECOVERY, marker="*", edgecolor="k", zorder=3)
        truth_value, estimate_value = figures[key]
        suffix = "" if truth_value is None else f": {truth_value:.2f}"
        truth_ax.set_title(f"truth, {title}{suffix}", fontsize=9)
        suffix = "" if estimate_value is None else f": {estimate_value:.2f}"
        estimate_ax.set_title(f"estimate, {title}{suffix}", fontsize=9)
    for ax in axes[1]:
        ax.set_xlabel("x (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y (m)")
    handles = []
    if scenario.board is None:
        handles.append(Patch(color=plt.get_cmap("RdPu")(0.9), label="dirt (truth)"))
    else:
        handles.append(Line2D([], [], ls="", marker="o", ms=3, color=CHIPPING, label="chipping on the board (truth)"))
        if off_board:
            handles.append(Line2D([], [], ls="", marker="x", ms=4, color=GREY, label="chipping off the board (truth)"))
    handles.append(Line2D([], [], ls="", marker="o", ms=3, color=PARTICLE, label="estimated particle"))
    handles.append(Line2D([], [], ls="", marker="o", ms=3, color=GREEN, label="TCP, contact sample"))
    handles.append(Line2D([], [], ls="", marker="o", ms=3, color=RED, label="TCP, rejected sample"))
    if len(result.waypoints_m):
        handles.append(Line2D([], [], color=RECOVERY, lw=1.5, marker="*", ms=9, markeredgecolor="k", label="KDE waypoint, recovery stroke"))
    if scenario.board is not None:
        handles.append(Patch(fill=False, edgecolor=BOARD, lw=1.2, label="board"))
    if scenario.goal_region is not None:
        handles.append(Patch(fill=False, edgecolor=GREEN, lw=1.2, ls="--", label="goal region"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5), fontsize=8, frameon=False)
    fig.suptitle(
        f"{result.task} with {short_label(result.tool)}, {result.pushes} push(es): truth (top) and estimate (bottom); "
        f"the numbers: {REMAINING_MEANING[result.task]}", fontsize=11,
    )
    if image is not None:
        bar = fig.colorbar(image, ax=axes, shrink=0.6)
        bar.set_label(f"dirt mass per cell (1 = full); dirty above the line ({VISIBLE_MASS:g})", fontsize=8)
        bar.ax.axhline(VISIBLE_MASS, color="k", lw=1.2)
    return save_figure(fig, path, dpi=110)


def plot_haptic(result: Any, directory: Path) -> list[Path]:
    """Write both figures of ``result`` (a `bootstrap.experiments.haptic_scenarios.HapticResult`) into ``directory``."""
    directory = make_output_dir("--plot", directory)
    return [
        plot_force_height(result, directory / f"{result.task}_force_height.png"),
        plot_particles(result, directory / f"{result.task}_particles.png"),
    ]


def print_haptic(result: Any, plots: Sequence[Path] = ()) -> None:
    """Print a haptic scenario's figures as a Rich table (the CLI's non-JSON output)."""
    from rich.console import Console
    from rich.table import Table

    data = result.to_dict()
    meaning = REMAINING_MEANING[data["task"]]
    table = Table(title=f"haptic {data['task']} with {data['tool']}, {data['pushes']} push(es)")
    table.add_column("remaining", justify="left")
    table.add_column("truth", justify="right")
    table.add_column("estimate", justify="right")
    table.add_row("after the motion", f"{data['truth_remaining']:.3f}", f"{data['estimated_remaining']:.3f}")
    table.add_row(
        f"after recovery ({len(result.recovery)} stroke(s))",
        f"{data['after_recovery_truth']:.3f}",
        f"{data['after_recovery_estimated']:.3f}",
    )
    console = Console()
    console.print(table)
    console.print(
        f"remaining = {meaning}; disturbed samples found: precision {_fmt(data['disturbed_precision'])}, "
        f"recall {_fmt(data['disturbed_recall'])} ({int(result.motion.disturbed.sum())} pushed samples); "
        f"contact model mu = {result.model.mu:g}, sigma = {result.model.sigma:g}; {data['wall_s']:.1f} s"
    )
    for path in plots:
        console.print(str(path))
