"""The resumable run of paper 3 on the project's run log: collect, train, experiment 1 and 2.

``run_mtrnn(run_dir, targets, seed, preset)`` runs the stages that are not logged yet, in
order, each one transaction of `bootstrap.runlog.RunLog` seeded from its key
(`bootstrap.seeding.stage_seed`), so a killed run resumes where it stopped and ends with
the same tables as an uninterrupted one (a stage in flight, e.g. the MTRNN training, is
redone from its start with the same seed).

Stages and keys (object, iteration, stage):

* ``(<training target>, k, "demonstration")``, k = 1..n: the teacher plans the task with a
  seeded style, the replay records it (joints, tactile, frames; telemetry);
* ``("models", 1, "cae")``: the CAE trained on every replay frame (weights file + sha256);
* ``("models", 1, "mtrnn")``: the three input sets' MTRNNs trained side by side;
* ``(<untrained target>, k, "exp1_<method>")``: experiment 1, k = 1..3, methods the learned
  policy (image + tactile + joint), the teacher and the nearest-demonstration replay;
* ``(<training target>, k, "exp2_<method>")``: experiment 2, k = 1..6, methods the three
  input sets, the teacher and the replay.

Every trial of one (target, k) shares its placement jitter, drawn from the key
(target, k, "<experiment>_placement"), so the methods meet the same placements.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import torch

from bootstrap import __version__
from bootstrap.errors import BadInput, ControlError, shown
from bootstrap.learned.cae import CAE, encode, reconstruct, reconstruction_error
from bootstrap.learned.episode import Episode, ReplayCommander, run_episode
from bootstrap.learned.keys import (
    CAE_FIGURE_STEPS, CS_STEP, EXP1_LEARNED, EXP1_METHODS, EXP2_METHODS, FORCE_THRESHOLD_N, INPUT_SETS, JITTER_ALLOWED,
    MAX_EVALUATION_JITTER_M, MAX_EVALUATION_TRIALS, MODELS, RUN_KIND, TARGET_SETS, TRIALS_ALLOWED, check_run_kind,
)
from bootstrap.learned.mtrnn import MODALITY_SLICES, MTRNN, generation_alpha, io_mask
from bootstrap.learned.normalise import feature_ranges, joint_ranges, tactile_ranges
from bootstrap.learned.policy import MTRNNPolicy, NearestReplay, Scalers
from bootstrap.learned.teacher import (
    STEPS,
    TeachingStyle,
    check_reachable,
    home_pose,
    nominal_plan_error,
    placement_jitter,
    plan_joints,
    sample_style,
)
from bootstrap.learned.training import (
    CheckpointSelection, deterministic, load_weights, pick_restarts, save_weights, train_cae_drawn, train_mtrnn,
)
from bootstrap.learned.results import side_rates
from bootstrap.learned.wipe_rule import side_coverage, side_success
from bootstrap.runlog import RunConfig, RunLog
from bootstrap.seeding import check_seed
from bootstrap.sim.target_scene import TargetScene, TargetSceneConfig
from bootstrap.targets import TargetSpec, targets_hash

WEIGHTS_DIR = "weights"
TORCH_THREADS = 1
"""Torch threads of every stage: one (see docs/decisions.md, "One thread for torch")."""


@dataclass(frozen=True)
class Preset:
    """How much of everything a run does (written into the run's config)."""

    name: str
    demos_per_target: int
    cae_iterations: int
    mtrnn_iterations: int
    exp1_trials: int
    exp2_trials: int
    jitter_m: float = 0.005
    settle_steps: int = 0
    final_lr_share: float = 1.0
    select_every: int = 0
    validation_trials: int = 0
    restarts: int = 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


PRESETS: dict[str, Preset] = {
    "paper": Preset(
        "paper", demos_per_target=8, cae_iterations=1000, mtrnn_iterations=2000, exp1_trials=3, exp2_trials=6,
        settle_steps=10, final_lr_share=0.05, select_every=500, validation_trials=3, restarts=3,
    ),
    "quick": Preset(
        "quick", demos_per_target=2, cae_iterations=120, mtrnn_iterations=250, exp1_trials=1, exp2_trials=1,
        settle_steps=10, final_lr_share=0.05, select_every=250, validation_trials=1,
    ),
}
"""``paper``: the paper's 8 demonstrations per object, 3 and 6 trials; 3 restarts of each
input set (9 MTRNNs side by side), 2,000 iterations with the learning rate decaying to 5 %;
per input set the restart and checkpoint (every 500) that wipes most sides of 3 validation
placements per training target is kept (docs/decisions.md); ``quick``: a small run for the
test suite (one restart; its one checkpoint is the last)."""


DEMONSTRATION_DRAWS = 20
"""Styles a demonstration may draw before one the arm can follow (a person would not teach an unreachable pose)."""


def preset(name: str) -> Preset:
    """The preset named ``name`` (BadInput for another)."""
    if name not in PRESETS:
        raise BadInput(f"--preset {shown(name)}: must be one of {', '.join(PRESETS)}")
    return PRESETS[name]


def run_config(targets: Mapping[str, Any], seed: int, chosen: Preset) -> RunConfig:
    """The settings a run is started with and must be resumed with."""
    scene = TargetSceneConfig()
    parameters = {
        "preset": chosen.to_dict(),
        "scene": {"shoulder_xyz_m": list(scene.shoulder_xyz_m), "target_xy_m": list(scene.target_xy_m)},
    }
    return RunConfig(seed, targets_hash(targets), RUN_KIND, parameters, __version__)


def training_ids(targets: Mapping[str, Any]) -> list[str]:
    """Ids of the targets with ``role = "training"`` (the demonstrations' targets), in the mapping's order."""
    return [t for t, spec in targets.items() if spec.role == "training"]


def untrained_ids(targets: Mapping[str, Any]) -> list[str]:
    """Ids of the targets with ``role = "untrained"`` (experiment 1's), in the mapping's order."""
    return [t for t, spec in targets.items() if spec.role == "untrained"]


def target_sets(targets: Mapping[str, Any]) -> dict[str, list[str]]:
    """The ids of each of `TARGET_SETS`: ``{"training": training_ids, "untrained": untrained_ids}``."""
    return {"training": training_ids(targets), "untrained": untrained_ids(targets)}


@dataclass
class MtrnnRun:
    """Runs the stages of one open run log."""

    log: RunLog
    targets: Mapping[str, Any]
    preset: Preset
    progress: Callable[..., None] | None = None
    scene: TargetSceneConfig = TargetSceneConfig()

    def __post_init__(self) -> None:
        self._models: tuple[CAE, MTRNN, Scalers] | None = None
        self._demos: dict[str, Any] | None = None
        self._first: np.ndarray | None = None

    # ---------------------------------------------------------------- driver
    def plan(self) -> list[tuple[str, int, str]]:
        """Every stage key of the run, in the order it runs them."""
        keys = [(t, k, "demonstration") for t in training_ids(self.targets) for k in range(1, self.preset.demos_per_target + 1)]
        keys += [(MODELS, 1, "cae"), (MODELS, 1, "mtrnn")]
        keys += [(t, k, f"exp1_{m}") for t in untrained_ids(self.targets) for k in range(1, self.preset.exp1_trials + 1) for m in EXP1_METHODS]
        keys += [(t, k, f"exp2_{m}") for t in training_ids(self.targets) for k in range(1, self.preset.exp2_trials + 1) for m in EXP2_METHODS]
        return keys

    def run(self) -> None:
        """Run every missing stage, in order (`plan`); each is logged with its ``wall_s``."""
        keys = self.plan()
        for index, (obj, k, stage) in enumerate(keys):
            if self.log.has_stage(obj, k, stage):
                continue
            self._report(stage=stage, object=obj, trial=k, done=index, total=len(keys))
            started = time.perf_counter()
            payload, telemetry = self._stage(obj, k, stage)
            payload["wall_s"] = time.perf_counter() - started
            self.log.record_stage(obj, k, stage, payload, telemetry)
        self._report(stage="done", object="", trial=0, done=len(keys), total=len(keys))

    def _report(self, **fields: Any) -> None:
        if self.progress is not None:
            self.progress(**fields)

    def _rng(self, obj: str, k: int, stage: str) -> np.random.Generator:
        return np.random.default_rng(self.log.stage_seed(obj, k, stage))

    def _stage(self, obj: str, k: int, stage: str) -> tuple[dict[str, Any], dict[str, np.ndarray] | None]:
        if stage == "demonstration":
            return self._demonstration(obj, k)
        if stage == "cae":
            return self._train_cae()
        if stage == "mtrnn":
            return self._train_mtrnn()
        experiment, method = stage.split("_", 1)
        return self._trial(obj, k, experiment, method)

    # ---------------------------------------------------------------- stages
    def _demonstration(self, target: str, k: int):
        rng = self._rng(target, k, "demonstration")
        for _ in range(DEMONSTRATION_DRAWS):
            style = sample_style(rng, self.preset.jitter_m)
            with TargetScene(self.targets[target], self.scene, rng, style.offset_xy_m) as scene:
                try:
                    waypoints = plan_joints(scene, style)
                except ControlError:
                    continue  # a pose the arm cannot take (a deep press at a far placement): draw again
                episode = run_episode(scene, home_pose(scene), ReplayCommander(waypoints))
            return {"style": style.to_dict(), **self._scores(target, episode)}, episode.arrays("demo")
        raise ControlError(f"{target}: no demonstration the arm can follow in {DEMONSTRATION_DRAWS} draws")

    def _demo_arrays(self) -> dict[str, Any]:
        """Every demonstration's arrays, stacked in plan order (read from the log once)."""
        if self._demos is None:
            keys = [key for key in self.plan() if key[2] == "demonstration"]
            episodes = [Episode.from_arrays(self.log.load_telemetry(*key), "demo") for key in keys]
            self._demos = {
                "names": [f"{key[0]}_{key[1]}" for key in keys],
                "targets": [key[0] for key in keys],
                "joints": np.array([e.joints for e in episodes]),
                "tactile": np.array([e.tactile for e in episodes]),
                "commands": np.array([e.commands for e in episodes]),
                "images": np.array([e.images for e in episodes]),
            }
        return self._demos

    def _first_features(self) -> np.ndarray:
        """The CAE features of every demonstration's first frame (demonstrations, 15), read from the log once."""
        if self._first is None:
            self._first = self.log.load_telemetry(MODELS, 1, "cae")["features"][:, 0]
        return self._first

    def _train_cae(self):
        deterministic(TORCH_THREADS)
        images = self._demo_arrays()["images"]
        frames = images.reshape(-1, *images.shape[2:])
        seed = self.log.stage_seed(MODELS, 1, "cae")
        total = self.preset.cae_iterations
        model, losses, quality = train_cae_drawn(frames, total, seed, lambda **f: self._report(object=MODELS, trial=0, **f))
        path = self._weights_path("cae.npz", create=True)
        sha = save_weights(path, model)
        features = encode(model, frames).reshape(*images.shape[:2], -1)
        payload = {
            "weights": path.name, "sha256": sha, "iterations": total, "final_loss": float(losses[-1]),
            **quality, "threads": TORCH_THREADS,
        }
        return payload, {"loss": losses, "features": features}

    def training_data(self) -> tuple[np.ndarray, Scalers]:
        """The MTRNNs' training sequences (demonstrations, STEPS, 34), scaled, and the scalers fitted to them.

        Joints and taxels from the logged demonstrations, image features from the CAE stage's
        telemetry; each modality's ranges are those of the demonstrations (`bootstrap.learned.normalise`).
        """
        demos = self._demo_arrays()
        features = self.log.load_telemetry(MODELS, 1, "cae")["features"]
        scalers = Scalers(joint_ranges(demos["joints"]), tactile_ranges(demos["tactile"]), feature_ranges(features))
        return scalers.scale(demos["joints"], demos["tactile"], features), scalers

    def _train_mtrnn(self):
        deterministic(TORCH_THREADS)
        demos = self._demo_arrays()
        data, scalers = self.training_data()
        names = list(INPUT_SETS)
        # model r * len(names) + s is restart r of input set s (restart 0 draws the weights one run alone would)
        masks = np.tile([io_mask(INPUT_SETS[name]) for name in names], (self.preset.restarts, 1))
        seed = self.log.stage_seed(MODELS, 1, "mtrnn")
        cae = self._cae()
        chosen = self.preset
        selection = CheckpointSelection(chosen.select_every, lambda m: self._validation_success(cae, m, scalers))
        trained, losses = train_mtrnn(
            data, masks, chosen.mtrnn_iterations, seed, lambda **f: self._report(object=MODELS, trial=0, **f),
            settle_steps=chosen.settle_steps,
            final_lr_share=chosen.final_lr_share, on_iteration=selection,
        )
        selection.restore_best(trained)
        kept = pick_restarts(selection.best_scores(len(masks)), losses[-1], len(names))
        model = trained.subset(kept)
        path = self._weights_path("mtrnn.npz", create=True)
        sha = save_weights(path, model)
        with torch.no_grad():
            batch = torch.from_numpy(data.astype(np.float32)).unsqueeze(0).expand(len(names), -1, -1, -1).contiguous()
            _, slow = model.teacher_forced(batch, settle_steps=chosen.settle_steps)
        errors = generation_errors(model, data, chosen.settle_steps)
        payload = {
            "weights": path.name, "sha256": sha, "iterations": chosen.mtrnn_iterations,
            "input_sets": names, "scalers": scalers.to_dict(),
            "final_loss": {name: float(losses[-1, m]) for name, m in zip(names, kept)},
            "selected_loss": {name: float(losses[selection.iteration_of(m) - 1, m]) for name, m in zip(names, kept)},
            "generation_joint_rmse": {name: float(errors[s]) for s, name in enumerate(names)},
            "demonstrations": demos["names"], "demonstration_targets": demos["targets"],
            "restarts": chosen.restarts,
            "selected_restart": {name: m // len(names) for name, m in zip(names, kept)},
            **selection.summary(names, kept),
        }
        telemetry = {"loss": losses[:, kept], "cs": slow.numpy()}
        if chosen.restarts > 1:
            telemetry["restart_loss"] = losses
        if selection.scores:
            telemetry["validation_iterations"] = np.array(selection.iterations)
            telemetry["validation_success"] = np.array(selection.scores)
        return payload, telemetry

    def _cae(self) -> CAE:
        """The trained CAE from its hash-checked weight file."""
        return load_cae(self.log)

    def _validation_success(self, cae: CAE, models: MTRNN, scalers: Scalers) -> np.ndarray:
        """Each model's mean side success (M,) in the loop on the training targets' validation placements.

        Placement k of a target is drawn from the key (target, k, "validation_placement"),
        its scene from (target, k, "validation_trial"): disjoint from every experiment's
        keys, so the selection never sees an experiment's trials.
        """
        return self.success_in_loop(cae, models, scalers, training_ids(self.targets), self.preset.validation_trials, "validation")

    def success_in_loop(
        self, cae: CAE, models: MTRNN, scalers: Scalers, target_ids: Sequence[str], trials: int, key: str,
        ensemble: bool = False,
    ) -> np.ndarray:
        """Each model's share of sides wiped (M,), in the loop on ``trials`` placements of each of ``target_ids``.

        Placement k of a target is drawn (within the preset's jitter) from the stage key
        (target, k, ``key + "_placement"``) and its scene from (target, k, ``key + "_trial"``),
        so a ``key`` no experiment uses ("validation", or a bench's "holdout1") never meets
        an experiment's trials.  With ``ensemble`` the M models drive the arm together
        (`MTRNNPolicy`'s ensemble) and the share is theirs (1,).
        """
        policies = [models] if ensemble else [models.subset([m]) for m in range(models.n_models)]
        rates = np.zeros(len(policies))
        total = len(policies) * len(target_ids) * trials
        done = 0
        for m, one in enumerate(policies):
            wiped = []
            for target in target_ids:
                for k in range(1, trials + 1):
                    self._report(stage="mtrnn", object=MODELS, validated=done, total=total)
                    done += 1
                    offset = placement_jitter(self._rng(target, k, f"{key}_placement"), self.preset.jitter_m)
                    with TargetScene(self.targets[target], self.scene, self._rng(target, k, f"{key}_trial"), offset) as scene:
                        commander = MTRNNPolicy(cae, one, scalers, self.preset.settle_steps, ensemble)
                        episode = run_episode(scene, home_pose(scene), commander, keep_images=False)
                    wiped += [v for v in self._scores(target, episode)["success"].values() if v is not None]
            rates[m] = float(np.mean(wiped))
        return rates

    def models(self) -> tuple[CAE, MTRNN, Scalers]:
        """The trained CAE, MTRNNs and scalers, loaded from their hash-checked weight files."""
        if self._models is None:
            mtrnn_payload = self.log.get_stage(MODELS, 1, "mtrnn")
            cae = self._cae()
            masks = np.array([io_mask(INPUT_SETS[name]) for name in mtrnn_payload["input_sets"]])
            mtrnn = load_weights(
                self._weights_path(mtrnn_payload["weights"]), mtrnn_payload["sha256"], MTRNN(masks, torch.Generator().manual_seed(0))
            )
            self._models = (cae, mtrnn, Scalers.from_dict(mtrnn_payload["scalers"]))
        return self._models

    def _trial(self, target: str, k: int, experiment: str, method: str, offset: tuple[float, float] | None = None):
        """One trial of ``method``; the placement is drawn from the key unless ``offset`` (m) is given."""
        deterministic(TORCH_THREADS)
        cae, mtrnn, scalers = self.models()
        if offset is None:
            offset = placement_jitter(self._rng(target, k, f"{experiment}_placement"), self.preset.jitter_m)
        rng = self._rng(target, k, f"{experiment}_{method}")
        extra: dict[str, Any] = {}
        records: dict[str, np.ndarray] = {}
        keep_images = experiment == "exp1" and k == 1 and method == EXP1_METHODS[0]
        with TargetScene(self.targets[target], self.scene, rng, offset) as scene:
            home = home_pose(scene)
            if method == "teacher":
                waypoints = plan_joints(scene, TeachingStyle(offset_xy_m=offset))
                commander: Any = ReplayCommander(waypoints)
            elif method == "replay":
                demos = self._demo_arrays()
                commander = NearestReplay(cae, self._first_features(), demos["commands"], demos["names"])
            else:
                index = list(self.log.get_stage(MODELS, 1, "mtrnn")["input_sets"]).index(method)
                commander = MTRNNPolicy(cae, mtrnn.subset([index]), scalers, self.preset.settle_steps)
            episode = run_episode(scene, home, commander, keep_images=keep_images)
        if isinstance(commander, NearestReplay):
            extra["nearest_demonstration"] = commander.names[commander.chosen]
        if isinstance(commander, MTRNNPolicy):
            records = {f"policy_{name}": value for name, value in commander.records().items()}
            extra["cs_step20"] = records["policy_cs"][min(CS_STEP, STEPS - 1)].tolist()
        payload = {"offset_xy_m": list(offset), "method": method, **extra, **self._scores(target, episode)}
        return payload, {**episode.arrays("trial"), **records}

    # --------------------------------------------------------------- helpers
    def _scores(self, target: str, episode: Episode) -> dict[str, Any]:
        coverage = side_coverage(self.targets[target].profile_path, episode.sample_force, episode.sample_tcp_xz, episode.sample_normal_xz)
        pressed = episode.sample_force > FORCE_THRESHOLD_N
        return {
            "coverage": coverage,
            "success": side_success(coverage),
            "force_max_n": float(episode.sample_force.max()),
            "force_mean_in_contact_n": float(episode.sample_force[pressed].mean()) if pressed.any() else 0.0,
            "contact_share": float(pressed.mean()),
        }

    def _weights_path(self, name: str, create: bool = False) -> Path:
        """The weight file ``name`` in the run's weights folder (made first when ``create``: a reader never writes)."""
        folder = Path(self.log.run_dir) / WEIGHTS_DIR
        if create:
            folder.mkdir(exist_ok=True)
        return folder / name


def load_cae(log: RunLog) -> CAE:
    """The run's trained CAE from its hash-checked weight file (BadInput when not trained yet, or the file is damaged)."""
    payload = log.get_stage(MODELS, 1, "cae")
    if payload is None:
        raise BadInput(f"--run {log.run_dir}: the CAE is not trained yet; run `bootstrap mtrnn run` first")
    return load_weights(Path(log.run_dir) / WEIGHTS_DIR / payload["weights"], payload["sha256"], CAE())


def cae_reconstructions(log: RunLog) -> list[dict[str, Any]]:
    """What the CAE makes of each target's frames: the first demonstration of every training target,
    experiment 1's first learned trial of every untrained one (the frames the policy saw).

    Returns one dict per target, in the log's order: ``target``, ``sequence`` (the stage),
    ``frames`` and ``reconstructions`` ((len(CAE_FIGURE_STEPS), 96, 128, 3) uint8 at those steps)
    and ``error``, the mean squared pixel error (pixels in [0, 1]) over all the sequence's frames.
    """
    model = load_cae(log)
    sequences = [(r, "demo") for r in log.stages(stage="demonstration") if r.iteration == 1]
    sequences += [(r, "trial") for r in log.stages(stage=EXP1_LEARNED) if r.iteration == 1]
    out = []
    for record, prefix in sequences:
        images = log.load_telemetry(record.object, record.iteration, record.stage).get(f"{prefix}_images")
        if images is None:
            continue
        shown = images[list(CAE_FIGURE_STEPS)]
        out.append({
            "target": record.object, "sequence": f"{record.stage} {record.iteration}",
            "frames": shown, "reconstructions": reconstruct(model, shown), "error": reconstruction_error(model, images),
        })
    return out


EVALUATION: str = "evaluation"
"""The experiment name of `evaluate_run`'s keys (never logged; disjoint from the run's own)."""

@dataclass
class Evaluation:
    """An evaluation checked and planned by `prepare_evaluation`; calling it runs the trials.

    Attributes
    ----------
    run : MtrnnRun
        The run read (its log open read-only), with the run's own preset.
    jitter_m : float
        Half-range of the placements in world x and y (m).
    trials : dict
        Trials per target: ``{"training": n, "untrained": n}``, 0 for a set left out (``only``).
    methods : tuple of str
        The methods, each of `EXP2_METHODS`, in the order given.
    placements : dict
        (target, k) -> placement offset (x, y) in m, k = 1..trials, every method's.
    redrawn : int
        Placements drawn again because the teacher's nominal plan could not reach them.
    untrained_from : str or None
        The directory of the untrained targets met in place of the run's own (``--untrained``), None for the run's.
    """

    run: MtrnnRun
    jitter_m: float
    trials: dict[str, int]
    methods: tuple[str, ...]
    placements: dict[tuple[str, int], tuple[float, float]]
    redrawn: int
    untrained_from: str | None = None

    def __call__(self, progress: Callable[..., None] | None = None) -> dict[str, Any]:
        """Every method on every placement; the result `evaluate_run` describes."""
        run, log, targets = self.run, self.run.log, self.run.targets
        run.progress = progress
        keys = list(self.placements)
        trials: dict[str, dict[str, list[dict[str, Any]]]] = {m: {} for m in self.methods}
        total = len(keys) * len(self.methods)
        for index, ((target, k), method) in enumerate((key, m) for key in keys for m in self.methods):
            run._report(stage=f"{EVALUATION}_{method}", object=target, trial=k, done=index, total=total)
            payload, _ = run._trial(target, k, EVALUATION, method, self.placements[target, k])
            trials[method].setdefault(target, []).append(payload)
        run._report(stage="done", object="", trial=0, done=total, total=total)
        run._models = run._demos = run._first = None  # pooled runs do not hold every run's models and frames at once
        return {
            "run": str(log.run_dir), "seed": log.config.seed,
            "jitter_m": self.jitter_m, "run_jitter_m": run.preset.jitter_m, "trials": self.trials, "redrawn": self.redrawn,
            "targets": {group: ids if self.trials[group] else [] for group, ids in target_sets(targets).items()},
            "untrained_from": self.untrained_from,
            "placements": {t: [list(self.placements[key]) for key in keys if key[0] == t] for t in dict(keys)},
            "success": {method: {target: side_rates(payloads) for target, payloads in by_target.items()} for method, by_target in trials.items()},
        }


def prepare_evaluation(
    log: RunLog,
    targets: Mapping[str, Any],
    jitter_m: float | None = None,
    trials: int | None = None,
    methods: Sequence[str] = EXP2_METHODS,
    untrained: Mapping[str, TargetSpec] | None = None,
    only: str | None = None,
) -> Evaluation:
    """Every check of `evaluate_run`'s inputs (BadInput) and its placements, before any trial."""
    if only is not None and only not in TARGET_SETS:
        raise BadInput(f"--only {shown(only)}: must be one of {', '.join(TARGET_SETS)} (default: both)")
    check_run_targets(log, targets)
    untrained_from = None
    if untrained is not None:
        targets, untrained_from = with_untrained(targets, untrained), str(Path(next(iter(untrained.values())).source).parent)
    if only is not None and not target_sets(targets)[only]:
        raise BadInput(f"--only {only}: the run has no {only} targets")
    with log.decoding():  # a damaged config is a damaged log
        chosen = Preset(**log.config.parameters["preset"])
        run_jitter_m, exp1_trials, exp2_trials = float(chosen.jitter_m), int(chosen.exp1_trials), int(chosen.exp2_trials)
    jitter = run_jitter_m if jitter_m is None else float(jitter_m)
    if not (np.isfinite(jitter) and 0.0 <= jitter <= MAX_EVALUATION_JITTER_M + 1e-12):
        raise BadInput(f"--jitter-mm {jitter * 1000:.10g}: must be {JITTER_ALLOWED}")
    if trials is not None and not 1 <= trials <= MAX_EVALUATION_TRIALS:
        raise BadInput(f"--trials {trials}: must be {TRIALS_ALLOWED}")
    given = list(methods)
    methods = tuple(dict.fromkeys(given))
    if not methods or any(m not in EXP2_METHODS for m in methods):
        raise BadInput(f"--methods {','.join(given)}: each must be one of {', '.join(EXP2_METHODS)}")
    if len(methods) != len(given):
        raise BadInput(f"--methods {','.join(given)}: names a method twice")
    if not log.has_stage(MODELS, 1, "mtrnn"):
        raise BadInput(f"--run {log.run_dir}: its models are not trained yet; finish it first (bootstrap mtrnn run --run {log.run_dir})")
    run = MtrnnRun(log, targets, chosen)
    with log.decoding():  # weights (hash-checked) and what the replay reads: a damaged run answers before any trial
        run.models()
        if "replay" in methods:
            run._demo_arrays()
            run._first_features()
    counts = {"training": trials or exp2_trials, "untrained": trials or exp1_trials}
    if only is not None:
        counts = {group: n if group == only else 0 for group, n in counts.items()}
    keys = [(t, k) for group, ids in target_sets(targets).items() for t in ids for k in range(1, counts[group] + 1)]
    placements: dict[tuple[str, int], tuple[float, float]] = {}
    redrawn = 0
    for target, k in keys:
        rng = run._rng(target, k, f"{EVALUATION}_placement")
        for _ in range(DEMONSTRATION_DRAWS):
            offset = placement_jitter(rng, jitter)
            if nominal_plan_error(targets[target], run.scene, offset) is None:
                placements[target, k] = offset
                break
            redrawn += 1
        else:
            raise BadInput(
                f"--jitter-mm {jitter * 1000:.10g}: the arm cannot reach {target} at any of {DEMONSTRATION_DRAWS} "
                f"placements drawn within +-{jitter * 1000:.10g} mm; give a smaller one"
            )
    return Evaluation(run, jitter, counts, methods, placements, redrawn, untrained_from)


def with_untrained(targets: Mapping[str, TargetSpec], untrained: Mapping[str, TargetSpec]) -> dict[str, TargetSpec]:
    """A run's training targets with ``untrained`` (every one taken as ``role = "untrained"``) in place of its own untrained ones.

    Raises
    ------
    BadInput
        An id that is also one of the run's training targets, or a target the arm cannot
        wipe (`bootstrap.learned.teacher.check_reachable` at the nominal placement).
    """
    training = {key: spec for key, spec in targets.items() if spec.role == "training"}
    for key, spec in untrained.items():
        if key in training:
            raise BadInput(f"--untrained {spec.source}: {key} is a training target of the run ({training[key].source}); give it another file name")
    check_reachable(untrained, TargetSceneConfig(), 0.0)
    return {**training, **{key: replace(spec, role="untrained") for key, spec in untrained.items()}}


def evaluate_run(
    log: RunLog,
    targets: Mapping[str, Any],
    jitter_m: float | None = None,
    trials: int | None = None,
    methods: Sequence[str] = EXP2_METHODS,
    progress: Callable[..., None] | None = None,
    untrained: Mapping[str, TargetSpec] | None = None,
    only: str | None = None,
) -> dict[str, Any]:
    """A run's kept models and its baselines on fresh placements of every target; the run is not written.

    The run's models must be trained; its experiments need not have run.

    Every method of ``methods`` (`EXP2_METHODS`: the three input sets, the teacher, the
    replay) wipes every target, training and untrained alike, ``trials`` times (default:
    the preset's experiment 2 trials on training targets and experiment 1's on untrained
    ones), each at a placement within +-``jitter_m`` (default: the run's own) in world x
    and y.  Placement k of a target is drawn from the key (target, k,
    "evaluation_placement"), a stream of uniform draws scaled by ``jitter_m``, so two
    jitters meet the same directions where neither was redrawn.  A placement the teacher's
    nominal plan cannot reach is drawn again from the stream (counted in ``redrawn``); every
    method meets the same placements.  The trials' scenes are seeded from (target, k,
    "evaluation_<method>").  The figures are a pure function of the run and the arguments.

    ``untrained`` (targets of the user's own, ``--untrained DIR``) replaces the run's
    untrained targets: the policy meets objects that were in no part of the run.  Their
    placements and scenes are seeded from their ids as above.

    Returns
    -------
    dict
        ``run``, ``seed``, ``jitter_m``, ``run_jitter_m``, ``trials`` ({"training": n,
        "untrained": n}), ``redrawn``, ``targets`` ({"training": [ids], "untrained": [ids]},
        the ids met),
        ``untrained_from`` (the ``untrained`` directory, None without),
        ``placements`` ({target: [[x, y] m, ...]}) and ``success``:
        {method: {target: {side: % of trials wiped, None for a side the target lacks}}}.

    Raises
    ------
    BadInput
        (`prepare_evaluation`) Other targets than the run's, an ``untrained`` target
        named as a training one or out of the arm's reach, an ``only`` other than
        `TARGET_SETS` or naming a set without targets, a jitter outside
        0-`MAX_EVALUATION_JITTER_M`, trials outside 1-`MAX_EVALUATION_TRIALS`, an unknown method, a run without
        trained models, or a target the arm cannot reach in `DEMONSTRATION_DRAWS` draws.
    """
    return prepare_evaluation(log, targets, jitter_m, trials, methods, untrained, only)(progress)


def generation_errors(model: MTRNN, data: np.ndarray, settle_steps: int = 0) -> np.ndarray:
    """Closed-loop joint error (M,) of each model on sequences (B, T, 34): RMS, scaled units.

    Generation as in the loop (eq. 3 with alpha 1.0 for joints, 0.2 for the rest), the
    recorded tactile and image data standing in for the live ones: the joints are the
    model's own, so errors accumulate over the 107 steps.
    """
    alpha = torch.from_numpy(generation_alpha().astype(np.float32))
    batch = torch.from_numpy(data.astype(np.float32)).unsqueeze(0).expand(model.n_models, -1, -1, -1)
    joints = MODALITY_SLICES["joint"]
    with torch.no_grad():
        state = model.initial_state(batch[:, :, 0], settle_steps)
        x = batch[:, :, 0]
        squared = torch.zeros(model.n_models)
        for t in range(batch.shape[2] - 1):
            y, state = model.step(x, state)
            squared += ((y[..., joints] - batch[:, :, t + 1, joints]) ** 2).mean(dim=(1, 2))
            x = alpha * y + (1 - alpha) * batch[:, :, t + 1]
    return np.sqrt(squared.numpy() / (batch.shape[2] - 1))


def check_inputs(targets: Mapping[str, Any], seed: int, preset_name: str) -> Preset:
    """Every check of a run's inputs (BadInput), before anything is written; the preset.

    The preset and seed, a training target, and that the arm can wipe every target
    (`bootstrap.learned.teacher.check_reachable`).
    """
    chosen = preset(preset_name)
    check_seed(seed)
    if not training_ids(targets):
        raise BadInput("--targets: no target has role = \"training\"")
    check_reachable(targets, TargetSceneConfig(), chosen.jitter_m)
    return chosen


def run_mtrnn(
    run_dir: Path, targets: Mapping[str, Any], seed: int, preset_name: str, progress: Callable[..., None] | None = None
) -> None:
    """Open (create or resume) a run and run its missing stages."""
    chosen = check_inputs(targets, seed, preset_name)
    with open_run(run_dir, targets, seed, chosen) as log:
        MtrnnRun(log, targets, chosen, progress).run()


def open_run(run_dir: Path, targets: Mapping[str, Any], seed: int, chosen: Preset) -> RunLog:
    """The run's log, created or resumed (`RunLog.open`: BadInput for a folder that is not this run's).

    ``chosen`` is the preset `check_inputs` returned for these inputs.  A learning-cycle
    run is refused in one line (`check_run_kind`), and a run resumed with other targets
    by `check_run_targets`, which names the run's own.
    """
    existing = RunLog.read_existing(run_dir)
    if existing is not None:
        with existing:
            check_run_kind(run_dir, existing.config.sensor, paper3=True, writer=True)
            check_run_targets(existing, targets)
    return RunLog.open(run_dir, run_config(targets, seed, chosen))


def check_run_targets(log: RunLog, targets: Mapping[str, Any]) -> None:
    """BadInput unless ``targets`` are the ones the run was made with (their hash), naming the run's own."""
    if targets_hash(targets) == log.config.catalog_hash:
        return
    folder = Path(next(iter(targets.values())).source).parent if targets else "(none)"
    met = sorted({record.object for record in log.stages()} - {MODELS})
    named = f" (targets in its log: {', '.join(met)})" if met else ""
    raise BadInput(f"--targets {folder}: not the targets run {log.run_dir} was made with{named}; give the --targets DIR it ran on")
