"""Modules swapped into lerobot's policies so they read our encoders' outputs instead of a ResNet's."""

from __future__ import annotations

import copy
import math

import torch
from torch import nn

from h2r_base.errors import ConfigError


class TokenGrid(nn.Module):
    """ACT backbone for cached tokens: the input already is the ``(B, D, g, g)`` grid."""

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"feature_map": x}


def tokens_to_grid(tokens: torch.Tensor) -> torch.Tensor:
    """``(B, N, D)`` tokens of a square grid -> ``(B, D, g, g)``."""
    b, n, d = tokens.shape
    g = math.isqrt(n)
    if g * g != n:
        raise ConfigError(f"spatial tokens must form a square grid, got {n} tokens")
    return tokens.transpose(1, 2).reshape(b, d, g, g)


def frames_to_float(frames: torch.Tensor) -> torch.Tensor:
    """uint8 ``(..., H, W, 3)`` -> lerobot's float ``(..., 3, H, W)`` in ``[0, 1]``."""
    x = torch.as_tensor(frames)
    return x.movedim(-1, -3).float().div_(255.0)


class EncoderBackbone(nn.Module):
    """A torch image encoder's network, trainable, on lerobot images (float ``(B, 3, H, W)`` in [0, 1]).

    ``output="pooled"`` returns ``(B, D)`` (DP's ``rgb_encoder``; ``feature_dim = D``), ``"grid"``
    returns ``{"feature_map": (B, D, g, g)}`` (ACT's ``backbone``). The encoder given is untouched:
    its network is deep-copied here.
    """

    def __init__(self, encoder, output: str):
        super().__init__()
        from encoders.base import TorchImageEncoder

        if not isinstance(encoder, TorchImageEncoder):
            raise ConfigError(f"{encoder.name} is not a torch image encoder and cannot be fine-tuned")
        self.encoder = copy.copy(encoder)  # shares nothing mutable but the module, replaced below
        self.net = copy.deepcopy(encoder.model).requires_grad_(True)
        self.encoder.model = self.net
        self.output, self.feature_dim = output, encoder.dim

    def forward(self, x: torch.Tensor):
        x = self.encoder.preprocess_float(x)
        if self.output == "pooled":
            return self.encoder.forward_pooled(x)
        return {"feature_map": tokens_to_grid(self.encoder.forward_tokens(x))}
