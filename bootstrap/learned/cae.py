"""The convolutional autoencoder (CAE, paper Sec. IV-A): 128 x 96 x 3 images to 15 features and back.

Encoder: four stride-2 4x4 convolutions (3 -> 8 -> 16 -> 32 -> 32 channels, 96 x 128 ->
6 x 8), a fully connected layer to 15 features (tanh, so that every feature is
bounded); decoder: the mirror image (fully connected, four transposed convolutions),
plus a learned per-pixel offset that starts at the mean training image, through a
sigmoid to pixels.  ReLU between layers, as in the paper.  Trained on the replay frames to
reconstruct them (mean squared pixel error).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

FEATURES: int = 15
CHANNELS: tuple[int, ...] = (3, 8, 16, 32, 32)
_BOTTOM = (6, 8)


class CAE(nn.Module):
    """The autoencoder; images are (B, 3, 96, 128) float in [0, 1]."""

    def __init__(self, features: int = FEATURES) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        for c_in, c_out in zip(CHANNELS[:-1], CHANNELS[1:]):
            layers += [nn.Conv2d(c_in, c_out, 4, stride=2, padding=1), nn.ReLU()]
        flat = CHANNELS[-1] * _BOTTOM[0] * _BOTTOM[1]
        self.encoder = nn.Sequential(*layers, nn.Flatten(), nn.Linear(flat, features), nn.Tanh())
        up: list[nn.Module] = [nn.Linear(features, flat), nn.ReLU(), nn.Unflatten(1, (CHANNELS[-1], *_BOTTOM))]
        reverse = CHANNELS[::-1]
        for k, (c_in, c_out) in enumerate(zip(reverse[:-1], reverse[1:])):
            up.append(nn.ConvTranspose2d(c_in, c_out, 4, stride=2, padding=1))
            if k < len(reverse) - 2:
                up.append(nn.ReLU())
        self.decoder = nn.Sequential(*up)
        self.pixel_logit = nn.Parameter(torch.zeros(1, CHANNELS[0], 96, 128))

    def start_from_mean(self, images: torch.Tensor) -> None:
        """Start the output at the mean training image (its per-pixel logit), so learning begins there."""
        mean = images.mean(dim=0, keepdim=True).clamp(0.02, 0.98)
        with torch.no_grad():
            self.pixel_logit.copy_(torch.log(mean / (1 - mean)))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.decoder(self.encoder(images)) + self.pixel_logit)


def to_tensor(images_uint8: np.ndarray) -> torch.Tensor:
    """Frames (N, 96, 128, 3) uint8 as a (N, 3, 96, 128) float tensor in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(images_uint8)).permute(0, 3, 1, 2).float() / 255.0


def encode(model: CAE, images_uint8: np.ndarray, batch: int = 256) -> np.ndarray:
    """The 15 features (N, 15) of frames (N, 96, 128, 3) uint8."""
    out = []
    with torch.no_grad():
        for start in range(0, len(images_uint8), batch):
            out.append(model.encoder(to_tensor(images_uint8[start:start + batch])).numpy())
    return np.concatenate(out).astype(np.float64) if out else np.zeros((0, FEATURES))


def reconstruct(model: CAE, images_uint8: np.ndarray) -> np.ndarray:
    """The CAE's reconstruction (N, 96, 128, 3) uint8 of frames (N, 96, 128, 3) uint8."""
    with torch.no_grad():
        out = model(to_tensor(images_uint8)).permute(0, 2, 3, 1).numpy()
    return np.round(out * 255.0).astype(np.uint8)


def reconstruction_error(model: CAE, images_uint8: np.ndarray) -> float:
    """Mean squared pixel error (pixels in [0, 1]) of the CAE on frames (N, 96, 128, 3)."""
    with torch.no_grad():
        x = to_tensor(images_uint8)
        return float(((model(x) - x) ** 2).mean())
