"""Figures of a paper-3 run, from its log (matplotlib, Agg): `bootstrap mtrnn plot --run DIR`.

* ``cs_pca.png``: PCA of the image + tactile + joint model's slow context (Cs) at step 20,
  the training sequences as circles and the untrained objects' trials (experiment 1) as
  stars, coloured by object (the paper's Fig. 8);
* ``joints_<object>.png``: the joint angles (scaled to [-0.9, 0.9]) of experiment 1's first
  trial on the run's first and last untrained targets (untrained 1 and 4 of the shipped ones; solid) against the nearest training demonstration
  (dotted; nearest by the mean squared distance of the joint trajectories), Fig. 10;
* ``tactile_<object>.png``: the same trials' tactile modules (sum of each module's 4 taxels, N), Fig. 11;
* ``loss.png``: the CAE's and the three MTRNNs' training loss per iteration, each MTRNN's
  kept checkpoint marked;
* ``trial_<object>.mp4`` (``--video``): experiment 1's first learned trial on the first
  untrained target as the camera saw it;
* ``cae.png`` and ``cae.csv`` (``--cae``, needs PyTorch): what the CAE makes of each target's
  frames, the first demonstration of every training target and experiment 1's first learned
  trial of every untrained one, with the reconstruction error over each sequence.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from sklearn.decomposition import PCA  # noqa: E402

from bootstrap.errors import BadInput, BootstrapError  # noqa: E402
from bootstrap.files import atomic_path, make_output_dir, write_atomically  # noqa: E402
from bootstrap.learned.keys import CAE_FIGURE_STEPS, CS_STEP, EXP1_LEARNED, FORCE_THRESHOLD_N, FULL_MODEL, MODELS  # noqa: E402
from bootstrap.learned.normalise import Ranges  # noqa: E402
from bootstrap.report.figures import save_figure, short_label  # noqa: E402
from bootstrap.runlog import RunLog  # noqa: E402

VIDEO_SCALE = 4
VIDEO_FPS = 5.0


def plot_mtrnn_run(log: RunLog, out_dir: Path, video: bool = False, cae: bool = False) -> list[Path]:
    """Write the figures into ``out_dir`` (created), each atomically; returns their paths.

    Everything is read from the log first, so a run that is not trained yet or whose
    telemetry is damaged is refused before the folder or any figure is written.  ``cae``
    adds ``cae.png`` and needs PyTorch (the CAE is run on the logged frames).
    """
    mtrnn = log.get_stage(MODELS, 1, "mtrnn")
    if mtrnn is None:
        raise BadInput(f"--run {log.run_dir}: the MTRNNs are not trained yet; run `bootstrap mtrnn run` first")
    figure_objects = _figure_objects(log)
    frames = _video_frames(log, figure_objects) if video else None
    training = log.load_telemetry(MODELS, 1, "mtrnn")
    losses, cs = (log.load_telemetry(MODELS, 1, "cae")["loss"], training["loss"]), training["cs"][0, :, CS_STEP]
    trials = [(r.object, r.payload["cs_step20"]) for r in log.stages(stage=EXP1_LEARNED)]
    joints = Ranges.from_dict(mtrnn["scalers"]["joint"])
    demos = [
        (f"{r.object}_{r.iteration}", joints.scale(log.load_telemetry(r.object, r.iteration, "demonstration")["demo_joints"]))
        for r in log.stages(stage="demonstration")
    ]
    generated = {target: log.load_telemetry(target, 1, EXP1_LEARNED) for target in figure_objects}
    if cae:
        from bootstrap.learned.run import cae_reconstructions  # torch: only when asked

        reconstructions = cae_reconstructions(log)
    out_dir = make_output_dir("--out", out_dir)
    paths = [_loss(out_dir, mtrnn, *losses), _pca(out_dir, mtrnn, cs, trials)]
    if cae:
        paths += _cae(out_dir, reconstructions, log.get_stage(MODELS, 1, "cae"))
    for target, arrays in generated.items():
        if arrays:
            paths += _trajectories(out_dir, target, arrays, joints, demos)
    if frames is not None:
        paths.append(_video(frames, out_dir / f"trial_{figure_objects[0]}.mp4"))
    return paths


def _cae(out_dir: Path, reconstructions: list[dict], payload: dict) -> list[Path]:
    """``cae.png``: per target, its frames (top) and the CAE's reconstruction (below), with the error over the
    sequence; ``cae.csv``: target, sequence, error, one row per target."""
    lines = ["target,sequence,reconstruction_error"] + [f"{i['target']},{i['sequence']},{i['error']:.6f}" for i in reconstructions]
    table = out_dir / "cae.csv"
    write_atomically(table, ("\n".join(lines) + "\n").encode("utf-8"))
    fig, axes = plt.subplots(2 * len(reconstructions), 1, figsize=(8, 4.0 * len(reconstructions)), squeeze=False)
    for k, item in enumerate(reconstructions):
        for row, (images, what) in enumerate(((item["frames"], "frames"), (item["reconstructions"], "CAE"))):
            ax = axes[2 * k + row, 0]
            ax.imshow(np.concatenate(list(images), axis=1))
            ax.set_axis_off()
            title = f"{short_label(item['target'])} ({_sequence_name(item['sequence'])}): {what}"
            if row == 1:
                title += f", error {item['error']:.4f} over the sequence"
            ax.set_title(title, fontsize=8)
    fig.suptitle(
        f"CAE reconstructions at steps {', '.join(map(str, CAE_FIGURE_STEPS))}; training frames' error "
        f"{payload['reconstruction_error']:.4f}, the mean image's {payload['mean_image_error']:.4f}",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.4 / fig.get_figheight()))  # room for the title line
    return [save_figure(fig, out_dir / "cae.png", dpi=110), table]


def _sequence_name(sequence: str) -> str:
    """A CAE sequence ("<stage> <iteration>") as a reader names it: experiment 1's learned trial by its number."""
    stage, _, iteration = sequence.rpartition(" ")
    return f"experiment 1, trial {iteration}" if stage == EXP1_LEARNED else sequence


def _figure_objects(log: RunLog) -> list[str]:
    """The untrained targets of Figs. 10 and 11: the first and the last whose first learned trial is logged."""
    logged = list(dict.fromkeys(r.object for r in log.stages(stage=EXP1_LEARNED) if r.iteration == 1))
    return logged[:1] + logged[1:][-1:]


def _loss(out_dir: Path, mtrnn: dict, cae: np.ndarray, losses: np.ndarray) -> Path:
    selected = mtrnn.get("selected_iteration", {})
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6))
    left.semilogy(np.arange(1, len(cae) + 1), cae)
    left.set(title="CAE", xlabel="iteration", ylabel="mean squared pixel error")
    for m, name in enumerate(mtrnn["input_sets"]):
        right.semilogy(np.arange(1, len(losses) + 1), losses[:, m], color=f"C{m}", label=name.replace("_", " + "))
        if name in selected:  # the checkpoint kept on validation (`bootstrap.learned.training.CheckpointSelection`)
            it = int(selected[name])
            right.plot(it, losses[it - 1, m], "o", color=f"C{m}", markeredgecolor="k")
    right.set(title="MTRNN, eq. (4); o: the checkpoint kept", xlabel="iteration", ylabel="loss per sequence and step")
    right.legend()
    fig.tight_layout()
    return save_figure(fig, out_dir / "loss.png", dpi=110)


def _pca(out_dir: Path, mtrnn: dict, cs: np.ndarray, trials: list[tuple[str, list[float]]]) -> Path:
    """Fig. 8 from ``cs`` (demonstrations, 13), the training sequences' Cs at step 20, and the trials' (target, Cs)."""
    names = mtrnn["demonstration_targets"]
    pca = PCA(n_components=2).fit(cs)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    colours = {}
    for target in dict.fromkeys(names + [t for t, _ in trials]):
        colours[target] = f"C{len(colours)}"
    train = pca.transform(cs)
    for target in dict.fromkeys(names):
        mine = np.array([n == target for n in names])
        ax.scatter(*train[mine].T, marker="o", color=colours[target], label=f"{short_label(target)} ({int(mine.sum())})")
    if trials:
        points = pca.transform(np.array([c for _, c in trials]))
        for target in dict.fromkeys(t for t, _ in trials):
            mine = np.array([t == target for t, _ in trials])
            ax.scatter(*points[mine].T, marker="*", s=160, color=colours[target], edgecolor="k",
                       label=f"{short_label(target)} ({int(mine.sum())})")
    ax.set(title=f"Cs of the {FULL_MODEL.replace('_', ' + ')} MTRNN at step {CS_STEP}\ntraining (o), untrained (*); (n) points per target",
           xlabel="PC 1", ylabel="PC 2")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return save_figure(fig, out_dir / "cs_pca.png", dpi=110)


def _trajectories(out_dir: Path, target: str, arrays: dict, joints: Ranges, demos: list[tuple[str, np.ndarray]]) -> list[Path]:
    """Figs. 10 and 11 for one trial; ``demos`` are (name, scaled joints (STEPS, 7)) of every demonstration."""
    mine = joints.scale(arrays["trial_joints"])
    best_name, best = min(demos, key=lambda demo: float(((demo[1] - mine) ** 2).mean()))
    steps = np.arange(len(mine))
    fig, ax = plt.subplots(figsize=(8, 4.4))
    for j in range(mine.shape[1]):
        ax.plot(steps, mine[:, j], color=f"C{j}", label=f"joint {j + 1}")
        ax.plot(steps, best[:, j], ":", color=f"C{j}")
    ax.set(title=f"{short_label(target)}: generated (solid) and nearest training data {short_label(best_name)} (dotted)",
           xlabel="step (0.2 s)", ylabel="joint angle, scaled to [-0.9, 0.9]")
    ax.legend(fontsize=7, ncol=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    fig.tight_layout()
    joint_path = save_figure(fig, out_dir / f"joints_{target}.png", dpi=110)
    tactile = arrays["trial_tactile"]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for module in range(3):
        ax.plot(steps, tactile[:, 4 * module:4 * module + 4].sum(axis=1), label=f"module {module + 1}")
    ax.axhline(FORCE_THRESHOLD_N, color="k", lw=0.7, ls="--", label=f"{FORCE_THRESHOLD_N:g} N (wipe rule)")
    ax.set(title=f"{short_label(target)}: tactile modules", xlabel="step (0.2 s)", ylabel="module force, sum of 4 taxels (N)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    tactile_path = save_figure(fig, out_dir / f"tactile_{target}.png", dpi=110)
    return [joint_path, tactile_path]


def _video_frames(log: RunLog, figure_objects: list[str]) -> np.ndarray:
    """Experiment 1's first learned trial on the first figure object, as the camera saw it (N, H, W, 3) uint8."""
    arrays = log.load_telemetry(figure_objects[0], 1, EXP1_LEARNED) if figure_objects else {}
    if not arrays or "trial_images" not in arrays:
        if not figure_objects and log.stages(stage=f"exp2_{FULL_MODEL}"):
            # experiment 2 runs after experiment 1: its trials without any of experiment 1's mean no untrained target
            raise BadInput(f"--video: run {log.run_dir} has no untrained target; the video is experiment 1's first learned trial")
        raise BadInput(f"--video: run {log.run_dir} has no frames of experiment 1's first learned trial yet")
    return arrays["trial_images"]


def _video(frames: np.ndarray, path: Path) -> Path:
    height, width = frames.shape[1:3]
    size = (width * VIDEO_SCALE, height * VIDEO_SCALE)
    with atomic_path(path) as temporary:
        writer = cv2.VideoWriter(str(temporary), cv2.VideoWriter_fourcc(*"mp4v"), VIDEO_FPS, size)
        if not writer.isOpened():
            raise BootstrapError(f"--video {path}: OpenCV cannot open an MP4 writer here")
        try:
            for frame in frames:
                big = cv2.resize(frame, size, interpolation=cv2.INTER_NEAREST)
                writer.write(cv2.cvtColor(big, cv2.COLOR_RGB2BGR))
        finally:
            writer.release()
    return path
