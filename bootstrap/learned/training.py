"""Training of the CAE and the MTRNNs, seeded and deterministic, and their weight files.

Both train with Adam (the paper's eq. 5 is plain gradient descent with eta = 1e-4; see
docs/decisions.md for why Adam).  The CAE trains on mini-batches of replay frames drawn by
a seeded generator; the MTRNNs on the whole set of sequences per iteration (full batch,
BPTT through 107 steps).  Torch runs deterministic algorithms on a fixed number of
threads, so the same seed on the same machine gives the same weights.

Weights go to ``.npz`` files (``numpy.savez``, no pickle) beside the run log; the stage
payload keeps their sha256 and `load_weights` refuses a file whose hash differs.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from bootstrap.errors import BadInput, ControlError
from bootstrap.files import write_atomically
from bootstrap.learned.cae import CAE, reconstruction_error, to_tensor
from bootstrap.learned.mtrnn import MTRNN, TRAIN_ALPHA, load_state_arrays, state_arrays

Progress = Callable[..., None] | None

CAE_LEARNING_RATE: float = 1e-3
MTRNN_LEARNING_RATE: float = 1e-3
CAE_BATCH: int = 32
CAE_DRAWS: int = 3
"""Initial weights the CAE may draw before one leaves the mean image (`train_cae_drawn`)."""
CAE_STUCK_SHARE: float = 0.9
"""A CAE whose reconstruction error is not below this share of the mean image's is stuck there."""


def deterministic(threads: int) -> None:
    """Fix torch to deterministic algorithms on ``threads`` intra-op threads."""
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)


def torch_generator(seed_sequence: np.random.SeedSequence) -> torch.Generator:
    """A torch generator seeded from a numpy seed sequence (one 63-bit word of it)."""
    generator = torch.Generator()
    generator.manual_seed(int(seed_sequence.generate_state(1, np.uint64)[0] >> np.uint64(1)))
    return generator


def train_cae(
    images: np.ndarray, iterations: int, seed: np.random.SeedSequence, progress: Progress = None
) -> tuple[CAE, np.ndarray]:
    """Train the CAE on frames (N, 96, 128, 3) uint8; returns the model and the loss per iteration."""
    init, batches = seed.spawn(2)
    with torch.random.fork_rng(devices=[]):  # the initial weights' draw leaves torch's global generator as it was
        torch.manual_seed(int(init.generate_state(1)[0]))
        model = CAE()
    model.start_from_mean(to_tensor(images[:: max(1, len(images) // 512)]))
    optimiser = torch.optim.Adam(model.parameters(), lr=CAE_LEARNING_RATE)
    rng = np.random.default_rng(batches)
    losses = np.zeros(iterations)
    for iteration in range(iterations):
        pick = rng.choice(len(images), size=min(CAE_BATCH, len(images)), replace=False)
        x = to_tensor(images[np.sort(pick)])
        optimiser.zero_grad()
        loss = ((model(x) - x) ** 2).mean()
        loss.backward()
        optimiser.step()
        losses[iteration] = float(loss.detach())
        if progress is not None:
            progress(stage="cae", iteration=iteration + 1, total=iterations, loss=losses[iteration])
    model.eval()
    return model, losses


def train_cae_drawn(
    images: np.ndarray, iterations: int, seed: np.random.SeedSequence, progress: Progress = None,
    draws: int = CAE_DRAWS, stuck_share: float = CAE_STUCK_SHARE,
) -> tuple[CAE, np.ndarray, dict[str, float]]:
    """`train_cae`, drawn again (from ``seed``'s children) while the CAE stays at the mean image.

    A CAE is stuck when its reconstruction error on every ~N/400-th frame is not below
    ``stuck_share`` of the mean image's.  Returns the model, its losses and
    ``reconstruction_error``, ``mean_image_error`` and ``draws``; ControlError after
    ``draws`` stuck ones.
    """
    check = images[:: max(1, len(images) // 400)]
    mean_error = float(((check / 255.0 - images.mean(axis=0) / 255.0) ** 2).mean())  # no float copy of every frame
    draw_seed = seed
    for draw in range(1, draws + 1):
        model, losses = train_cae(images, iterations, draw_seed, progress)
        error = reconstruction_error(model, check)
        if error < stuck_share * mean_error:
            return model, losses, {"reconstruction_error": error, "mean_image_error": mean_error, "draws": draw}
        draw_seed = seed.spawn(1)[0]  # after train_cae's own children, so the first draw is train_cae(seed)
    raise ControlError(
        f"the CAE stayed at the mean image in {draws} draws (reconstruction error {error:.4f}, "
        f"mean image {mean_error:.4f}): are the frames all alike?"
    )


def train_mtrnn(
    data: np.ndarray, masks: np.ndarray, iterations: int, seed: np.random.SeedSequence, progress: Progress = None, **options
) -> tuple[MTRNN, np.ndarray]:
    """Train one MTRNN per mask side by side on sequences (B, T, 34) scaled to [-0.9, 0.9].

    Returns the models and the loss (eq. 4 per sequence and step) per iteration and model,
    (iterations, M).  ``options`` are `fit_mtrnn`'s.
    """
    model = MTRNN(masks, torch_generator(seed))
    return model, fit_mtrnn(model, data, iterations, progress, **options)


def fit_mtrnn(
    model: MTRNN,
    data: np.ndarray,
    iterations: int,
    progress: Progress = None,
    settle_steps: int = 0,
    final_lr_share: float = 1.0,
    on_iteration: Callable[[int, MTRNN], None] | None = None,
    alpha: float | np.ndarray = TRAIN_ALPHA,
    step_weights: np.ndarray | None = None,
) -> np.ndarray:
    """BPTT with Adam on eq. (4) for every model of ``model`` at once; the loss (iterations, M).

    Eq. (3)'s feedback rate ``alpha`` is the paper's 0.9 unless given (one rate, or one per
    IO node (34,)); ``step_weights`` (B, T-1) weight each output step in the loss
    (`MTRNN.loss`); the state at step 0 is `MTRNN.initial_state` after ``settle_steps``
    steps; the learning rate decays by cosine from `MTRNN_LEARNING_RATE` to
    ``final_lr_share`` of it over the iterations; ``on_iteration(i, model)`` is called
    after iteration i (1-based).
    """
    optimiser = torch.optim.Adam(model.parameters(), lr=MTRNN_LEARNING_RATE)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda i: final_lr_share + (1 - final_lr_share) * 0.5 * (1 + np.cos(np.pi * min(i, iterations) / iterations))
    )
    batch = torch.from_numpy(np.asarray(data, np.float32)).unsqueeze(0).expand(model.n_models, -1, -1, -1).contiguous()
    rate = torch.from_numpy(np.asarray(alpha, np.float32)) if np.ndim(alpha) else float(alpha)
    weights = None if step_weights is None else torch.from_numpy(np.asarray(step_weights, np.float32))
    losses = np.zeros((iterations, model.n_models))
    for iteration in range(iterations):
        optimiser.zero_grad()
        loss = model.loss(batch, settle_steps=settle_steps, alpha=rate, step_weights=weights)
        loss.sum().backward()
        optimiser.step()
        schedule.step()
        losses[iteration] = loss.detach().numpy()
        if progress is not None:
            progress(stage="mtrnn", iteration=iteration + 1, total=iterations, loss=float(losses[iteration].mean()))
        if on_iteration is not None:
            on_iteration(iteration + 1, model)
    return losses


class CheckpointSelection:
    """Keeps, per model, the weights of the checkpoint that scored best on validation (an ``on_iteration`` hook).

    Every ``every`` iterations (0: never) ``score(model)`` gives each model's validation
    score (M,); a model's best checkpoint is the one with the highest score, the later
    one on a tie.
    """

    def __init__(self, every: int, score: Callable[[MTRNN], np.ndarray]) -> None:
        self.every, self.score = every, score
        self.iterations: list[int] = []
        self.scores: list[np.ndarray] = []
        self._best: dict[int, tuple[float, int, torch.Tensor, torch.Tensor]] = {}
        self._last = 0

    def __call__(self, iteration: int, model: MTRNN) -> None:
        self._last = iteration
        if self.every <= 0 or iteration % self.every:
            return
        with torch.no_grad():
            scores = np.asarray(self.score(model), float)
            for m, value in enumerate(scores):
                if m not in self._best or value >= self._best[m][0]:
                    self._best[m] = (float(value), iteration, model.weight[m].clone(), model.bias[m].clone())
        self.iterations.append(iteration)
        self.scores.append(scores)

    def restore_best(self, model: MTRNN) -> None:
        """Put each model's best checkpoint into ``model`` (nothing when there was no checkpoint)."""
        with torch.no_grad():
            for m, (_, _, weight, bias) in self._best.items():
                model.weight[m].copy_(weight)
                model.bias[m].copy_(bias)

    def iteration_of(self, model: int) -> int:
        """The iteration (1-based) of model ``model``'s kept weights: its best checkpoint, or the last without one."""
        return self._best[model][1] if model in self._best else self._last

    def best_scores(self, n_models: int) -> np.ndarray:
        """Each model's best validation score (n_models,); NaN for a model never scored."""
        return np.array([self._best[m][0] if m in self._best else np.nan for m in range(n_models)])

    def summary(self, names: list[str], models: list[int] | None = None) -> dict[str, dict[str, float]]:
        """``selected_iteration`` and its ``validation_success`` under ``names[i]`` for model ``models[i]``.

        ``models`` defaults to every model in order; empty without checkpoints.
        """
        if not self._best:
            return {}
        picked = list(range(len(names))) if models is None else models
        return {
            "selected_iteration": {name: self._best[m][1] for name, m in zip(names, picked)},
            "validation_success": {name: self._best[m][0] for name, m in zip(names, picked)},
        }


def pick_restarts(scores: np.ndarray, final_losses: np.ndarray, n_sets: int) -> list[int]:
    """The model kept per input set among its restarts, as indices into the batch.

    Model ``r * n_sets + s`` is restart r of input set s; ``scores`` (M,) are the best
    validation scores (`CheckpointSelection.best_scores`, NaN without validation),
    ``final_losses`` (M,) the last iteration's losses.  The highest score wins, the lower
    final loss on a tie (and without validation).
    """
    scores = np.nan_to_num(np.asarray(scores, float), nan=-np.inf)
    restarts = len(scores) // n_sets
    kept = []
    for s in range(n_sets):
        candidates = [r * n_sets + s for r in range(restarts)]
        kept.append(min(candidates, key=lambda m: (-scores[m], final_losses[m])))
    return kept


def save_weights(path: Path, module: torch.nn.Module) -> str:
    """Write a module's state as ``.npz`` (atomic rename); returns the file's sha256."""
    buffer = io.BytesIO()
    np.savez(buffer, **state_arrays(module))
    data = buffer.getvalue()
    write_atomically(path, data)
    return hashlib.sha256(data).hexdigest()


def load_weights(path: Path, sha256: str, module: torch.nn.Module) -> torch.nn.Module:
    """Load weights into ``module`` after checking the file's sha256 (BadInput if it differs)."""
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise BadInput(f"{path}: cannot read the weights: {error.strerror or error}; restore the file or redo the run in a new folder") from None
    if hashlib.sha256(data).hexdigest() != sha256:
        raise BadInput(f"{path}: the weights' sha256 differs from the one the run log recorded; restore the file or redo the run in a new folder")
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        load_state_arrays(module, {name: archive[name] for name in archive.files})
    module.eval()
    return module
