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

from bootstrap.errors import BadInput
from bootstrap.files import write_atomically
from bootstrap.learned.cae import CAE, to_tensor
from bootstrap.learned.mtrnn import MTRNN, load_state_arrays, state_arrays

Progress = Callable[..., None] | None

CAE_LEARNING_RATE: float = 1e-3
MTRNN_LEARNING_RATE: float = 1e-3
CAE_BATCH: int = 32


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


def train_mtrnn(
    data: np.ndarray, masks: np.ndarray, iterations: int, seed: np.random.SeedSequence, progress: Progress = None
) -> tuple[MTRNN, np.ndarray]:
    """Train one MTRNN per mask side by side on sequences (B, T, 34) scaled to [-0.9, 0.9].

    Returns the models and the loss (eq. 4 per sequence and step) per iteration and model,
    (iterations, M).
    """
    model = MTRNN(masks, torch_generator(seed))
    return model, fit_mtrnn(model, data, iterations, progress)


def fit_mtrnn(model: MTRNN, data: np.ndarray, iterations: int, progress: Progress = None) -> np.ndarray:
    """BPTT with Adam on eq. (4) for every model of ``model`` at once; the loss (iterations, M)."""
    optimiser = torch.optim.Adam(model.parameters(), lr=MTRNN_LEARNING_RATE)
    batch = torch.from_numpy(np.asarray(data, np.float32)).unsqueeze(0).expand(model.n_models, -1, -1, -1).contiguous()
    losses = np.zeros((iterations, model.n_models))
    for iteration in range(iterations):
        optimiser.zero_grad()
        loss = model.loss(batch)
        loss.sum().backward()
        optimiser.step()
        losses[iteration] = loss.detach().numpy()
        if progress is not None:
            progress(stage="mtrnn", iteration=iteration + 1, total=iterations, loss=float(losses[iteration].mean()))
    return losses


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
        raise BadInput(f"{path}: cannot read the weights: {error.strerror or error}; start a new --run DIR") from None
    if hashlib.sha256(data).hexdigest() != sha256:
        raise BadInput(f"{path}: the weights' sha256 differs from the one the run log recorded; restore the file or start a new --run DIR")
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        load_state_arrays(module, {name: archive[name] for name in archive.files})
    module.eval()
    return module
