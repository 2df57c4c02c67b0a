"""The multiple-timescale RNN (MTRNN, paper Sec. IV-B, eqs. 1-5), several models in one computation.

Nodes: IO (34: joints 7, tactile 12, image features 15; tau 2), fast context Cf (160,
tau 5), slow context Cs (13, tau 50), tanh (Table I).  Eq. (1):
u_i(t) = (1 - 1/tau_i) u_i(t-1) + (1/tau_i) sum_j w_ij x_j(t) (+ a bias), eq. (2):
y_i = tanh(u_i).  The inputs x_j are the IO inputs and the context nodes' outputs; the
connections are the classic MTRNN's: IO <- Cf, Cf <- IO, Cf, Cs, Cs <- Cf, Cs (no direct
IO-Cs link, so the slow context acts through the fast one).  Eq. (3), the feedback:
x_io(t+1) = alpha y_io(t) + (1 - alpha) T(t+1), with alpha 0.9 for every IO node in
training (Table II) and, in generation, 1.0 for the joints and 0.2 for tactile and image.

Several models (the input sets of Table V) are trained side by side as one batched
computation: each model m has its own weights (M, N, N) and an IO mask; the IO nodes a
model lacks are held at 0 in its inputs and left out of its loss, so the model is
exactly an MTRNN with only its IO nodes (their weights get no gradient).

The initial state (`MTRNN.initial_state`) is the same rule for every sequence, in
training and in the loop, with no per-sequence learned Cs(0): from zero, the network runs
``settle_steps`` steps with its input held at the step-0 data (the robot waits at home and
looks), so it starts from a state that has seen the target instead of lunging from zero.
What the model knows of the target comes from its inputs, the first image foremost, and
builds up in Cs over the first steps (the paper reads Cs at step 20).
Training minimises eq. (4), E = sum_t sum_io (y_i(t-1) - T_i(t))^2, by BPTT (autograd).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

JOINTS, TACTILE, IMAGE = 7, 12, 15
IO: int = JOINTS + TACTILE + IMAGE
CF: int = 160
CS: int = 13
TAU = {"io": 2.0, "cf": 5.0, "cs": 50.0}

MODALITY_SLICES = {"joint": slice(0, JOINTS), "tactile": slice(JOINTS, JOINTS + TACTILE), "image": slice(JOINTS + TACTILE, IO)}
"""Where each modality sits among the IO nodes."""

TRAIN_ALPHA: float = 0.9
GENERATION_ALPHA: dict[str, float] = {"joint": 1.0, "tactile": 0.2, "image": 0.2}


def io_mask(modalities: tuple[str, ...]) -> np.ndarray:
    """Which of the 34 IO nodes (34,) of bool a model with these modalities has."""
    mask = np.zeros(IO, bool)
    for name in modalities:
        mask[MODALITY_SLICES[name]] = True
    return mask


def generation_alpha() -> np.ndarray:
    """The feedback rate (34,) of eq. (3) in generation: 1.0 joints, 0.2 tactile and image."""
    alpha = np.zeros(IO)
    for name, value in GENERATION_ALPHA.items():
        alpha[MODALITY_SLICES[name]] = value
    return alpha


def connectivity() -> torch.Tensor:
    """The (N, N) 0/1 mask of allowed connections w_ij, N = IO + CF + CS, rows i <- columns j."""
    n = IO + CF + CS
    mask = torch.zeros(n, n)
    io, cf, cs = slice(0, IO), slice(IO, IO + CF), slice(IO + CF, n)
    mask[io, cf] = 1
    mask[cf, io] = mask[cf, cf] = mask[cf, cs] = 1
    mask[cs, cf] = mask[cs, cs] = 1
    return mask


class MTRNN(nn.Module):
    """M independent MTRNNs of the same shape, stepped together.

    Parameters
    ----------
    masks : (M, 34) bool
        Each model's IO nodes.
    generator : torch.Generator
        Draws the initial weights, uniform in +-1/sqrt(N).
    """

    def __init__(self, masks: np.ndarray, generator: torch.Generator) -> None:
        super().__init__()
        masks = np.atleast_2d(np.asarray(masks, bool))
        self.n_models = len(masks)
        n = IO + CF + CS
        bound = 1.0 / np.sqrt(n)
        self.weight = nn.Parameter((torch.rand(self.n_models, n, n, generator=generator) * 2 - 1) * bound)
        self.bias = nn.Parameter(torch.zeros(self.n_models, 1, n))
        self.register_buffer("io_mask", torch.from_numpy(masks.astype(np.float32)).unsqueeze(1))
        self.register_buffer("connections", connectivity())
        tau = torch.cat([torch.full((IO,), TAU["io"]), torch.full((CF,), TAU["cf"]), torch.full((CS,), TAU["cs"])])
        self.register_buffer("rate", 1.0 / tau)

    def subset(self, indices: list[int]) -> "MTRNN":
        """Models ``indices`` of this batch as a new batched MTRNN, in that order (copies, shared nothing)."""
        picked = self.io_mask[list(indices), 0].numpy().astype(bool)
        models = MTRNN(picked, torch.Generator().manual_seed(0))
        with torch.no_grad():
            models.weight.copy_(self.weight[list(indices)])
            models.bias.copy_(self.bias[list(indices)])
        models.eval()
        return models

    def zero_state(self, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(u, y) of every node, (M, batch, N), all zero."""
        u = torch.zeros(self.n_models, batch, IO + CF + CS)
        return u, torch.tanh(u)

    def step(
        self, x_io: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor], weight_t: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """Eqs. (1)-(2) for one step: IO inputs (M, B, 34) -> IO outputs (M, B, 34) and the new state."""
        u, y = state
        if weight_t is None:
            weight_t = (self.weight * self.connections).transpose(1, 2)
        x = torch.cat((x_io * self.io_mask, y[..., IO:]), dim=-1)
        u = (1 - self.rate) * u + self.rate * torch.baddbmm(self.bias, x, weight_t)
        y = torch.tanh(u)
        return y[..., :IO], (u, y)

    def initial_state(
        self, x0: torch.Tensor, settle_steps: int, weight_t: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The state (u, y) at step 0: zero, then ``settle_steps`` steps with the input held at x0 (M, B, 34)."""
        state = self.zero_state(x0.shape[1])
        for _ in range(settle_steps):
            _, state = self.step(x0, state, weight_t)
        return state

    def teacher_forced(
        self, data: torch.Tensor, alpha: float | torch.Tensor = TRAIN_ALPHA, settle_steps: int = 0
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Run over sequences (M, B, T, 34) with eq. (3)'s feedback; returns outputs (M, B, T-1, 34) and Cs (M, B, T-1, 13).

        Output t predicts the data at t + 1.  ``alpha`` is one rate for every IO node or one
        per node (34,).  The state at step 0 is `initial_state` after ``settle_steps`` steps.
        """
        weight_t = (self.weight * self.connections).transpose(1, 2)
        state = self.initial_state(data[:, :, 0], settle_steps, weight_t)
        x = data[:, :, 0]
        outputs, slow = [], []
        for t in range(data.shape[2] - 1):
            y_io, state = self.step(x, state, weight_t)
            outputs.append(y_io)
            slow.append(state[1][..., IO + CF:])
            x = alpha * y_io + (1 - alpha) * data[:, :, t + 1]
        return torch.stack(outputs, dim=2), torch.stack(slow, dim=2)

    def loss(
        self, data: torch.Tensor, settle_steps: int = 0, alpha: float | torch.Tensor = TRAIN_ALPHA,
        step_weights: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Eq. (4) per model (M,): squared error of each output against the next step's data, over its IO nodes.

        Averaged over sequences and steps (a constant factor on eq. 4's sum); with
        ``step_weights`` (B, T-1), a weighted mean over them (0 leaves output t of a
        sequence out of the loss).  ``alpha`` is `teacher_forced`'s.
        """
        if step_weights is not None and tuple(step_weights.shape) != (data.shape[1], data.shape[2] - 1):
            raise ValueError(f"step_weights {tuple(step_weights.shape)}: must be (sequences, steps - 1) = {(data.shape[1], data.shape[2] - 1)}")
        outputs, _ = self.teacher_forced(data, alpha=alpha, settle_steps=settle_steps)
        error = ((outputs - data[:, :, 1:]) ** 2 * self.io_mask.unsqueeze(2)).sum(dim=-1)
        if step_weights is None:
            return error.mean(dim=(1, 2))
        return (error * step_weights).sum(dim=(1, 2)) / step_weights.sum()


def state_arrays(module: nn.Module) -> dict[str, np.ndarray]:
    """A module's parameters and buffers as numpy arrays (for an .npz file, no pickle)."""
    return {name: value.detach().cpu().numpy() for name, value in module.state_dict().items()}


def load_state_arrays(module: nn.Module, arrays: dict[str, np.ndarray]) -> None:
    """Load `state_arrays` output into a module of the same shape."""
    module.load_state_dict({name: torch.from_numpy(np.asarray(value)) for name, value in arrays.items()})
