"""The learned policy in the loop (paper Sec. V-E) and the nearest-demonstration replay baseline.

`MTRNNPolicy` is a commander for `bootstrap.learned.episode.run_episode`: every 0.2 s it
scales the live joint angles, tactile reading and the CAE's features of the camera frame
to [-0.9, 0.9], mixes them with its own previous output by eq. (3) with the generation
feedback rates (joints 1.0: the joint input is the model's own previous prediction;
tactile and image 0.2: mostly the live data), steps the MTRNN once and commands the
joint part of its output as the next step's joint angles.  Nothing else plans.  At the
first step the state is settled on the first reading (`MTRNN.initial_state`), as in training.

`NearestReplay` looks at the first frame, finds the training demonstration whose first
frame has the nearest CAE features, and replays that demonstration's commands open loop:
what memory alone achieves, against which the learned policy is compared.
"""

from __future__ import annotations

import numpy as np
import torch

from bootstrap.learned.cae import CAE, encode
from bootstrap.learned.mtrnn import CF, IO, MODALITY_SLICES, MTRNN, generation_alpha
from bootstrap.learned.normalise import Ranges
from bootstrap.sim.kinematics import LOWER_RAD, UPPER_RAD


class Scalers:
    """The three modalities' ranges; `scale` builds the 34 IO values of one step."""

    def __init__(self, joint: Ranges, tactile: Ranges, feature: Ranges) -> None:
        self.joint, self.tactile, self.feature = joint, tactile, feature

    def scale(self, joints: np.ndarray, tactile: np.ndarray, features: np.ndarray) -> np.ndarray:
        """(..., 34) scaled IO data from joints (..., 7), tactile (..., 12) and image features (..., 15)."""
        return np.concatenate((self.joint.scale(joints), self.tactile.scale(tactile), self.feature.scale(features)), axis=-1)

    def to_dict(self) -> dict:
        return {"joint": self.joint.to_dict(), "tactile": self.tactile.to_dict(), "feature": self.feature.to_dict()}

    @classmethod
    def from_dict(cls, data: dict) -> "Scalers":
        return cls(Ranges.from_dict(data["joint"]), Ranges.from_dict(data["tactile"]), Ranges.from_dict(data["feature"]))


class MTRNNPolicy:
    """The closed-loop commander: CAE features + MTRNN, eq. (3) with the generation alphas.

    With ``ensemble`` the batch's M models (of one input set) act as one policy: every
    model gets the same input, eq. (3) applied to the mean of the models' outputs (34,) and
    the live data, and keeps its own state; the command is their mean joint output.  A
    bench measures it (docs/decisions.md, "An ensemble of the restarts"); the run uses one model.
    """

    def __init__(self, cae: CAE, model: MTRNN, scalers: Scalers, settle_steps: int = 0, ensemble: bool = False) -> None:
        if model.n_models != 1 and not ensemble:
            raise ValueError("MTRNNPolicy drives the arm with one model; use MTRNN.subset([m])")
        if ensemble and not bool((model.io_mask == model.io_mask[:1]).all()):
            raise ValueError("an ensemble's models must share one input set")
        self.cae, self.model, self.scalers = cae, model, scalers
        self.alpha = torch.from_numpy(generation_alpha().astype(np.float32))
        self.settle_steps = settle_steps
        self.state = model.zero_state(1)
        self.previous: torch.Tensor | None = None
        self.inputs: list[np.ndarray] = []
        self.outputs: list[np.ndarray] = []
        self.slow: list[np.ndarray] = []
        self.features: list[np.ndarray] = []

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray:
        features = encode(self.cae, image[None])[0]
        data = torch.from_numpy(self.scalers.scale(joints, tactile, features).astype(np.float32)).view(1, 1, IO)
        x = data if self.previous is None else self.alpha * self.previous + (1 - self.alpha) * data
        members = self.model.n_models
        with torch.no_grad():
            if self.previous is None:
                self.state = self.model.initial_state(data.expand(members, 1, IO), self.settle_steps)
            y, self.state = self.model.step(x.expand(members, 1, IO), self.state)
        slow = self.state[1][..., IO + CF:]
        if members > 1:
            y, slow = y.mean(dim=0, keepdim=True), slow.mean(dim=0)
        self.previous = y
        self.features.append(features)
        self.inputs.append(x.view(IO).numpy().copy())
        self.outputs.append(y.view(IO).numpy().copy())
        self.slow.append(slow.reshape(-1).numpy().copy())
        command = self.scalers.joint.unscale(y.view(IO)[MODALITY_SLICES["joint"]].numpy().astype(float))
        return np.clip(command, LOWER_RAD, UPPER_RAD)

    def records(self) -> dict[str, np.ndarray]:
        """Per step: image features (T, 15), model inputs x (T, 34), outputs y (T, 34), Cs outputs (T, 13).

        For an ensemble, y and Cs are the means over its models.
        """
        return {
            "features": np.array(self.features), "inputs": np.array(self.inputs),
            "outputs": np.array(self.outputs), "cs": np.array(self.slow),
        }


class NearestReplay:
    """Open-loop replay of the training demonstration whose first frame is nearest in CAE features."""

    def __init__(self, cae: CAE, first_features: np.ndarray, commands: np.ndarray, names: list[str]) -> None:
        self.cae, self.first_features, self.commands, self.names = cae, first_features, commands, names
        self.chosen: int | None = None

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray:
        if self.chosen is None:
            features = encode(self.cae, image[None])[0]
            self.chosen = int(np.argmin(np.linalg.norm(self.first_features - features, axis=1)))
        return self.commands[self.chosen][t]

