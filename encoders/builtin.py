"""Encoders that need no download: seeded random initialisations and the ``oracle-state`` ceiling."""

from __future__ import annotations

import hashlib

import numpy as np
import torch

from encoders.base import Encoder, TimmConvEncoder, TimmViTEncoder

RANDOM_INIT_SEED = 0

# name -> (timm architecture, default input size, encoder class)
RANDOM_ARCHS = {
    "random-vit-tiny": ("vit_tiny_patch16_224", 224, TimmViTEncoder),
    "random-vit-b16": ("vit_base_patch16_224", 224, TimmViTEncoder),
    "random-resnet18": ("resnet18", 224, TimmConvEncoder),
}


def make_random(name: str, *, input_size: int | None = None, device=None, seed: int = RANDOM_INIT_SEED) -> Encoder:
    """A seeded random initialisation of a timm architecture; the same seed gives the same weights."""
    import timm

    arch, default_size, cls = RANDOM_ARCHS[name]
    size = int(input_size or default_size)
    kwargs = {"img_size": size} if cls is TimmViTEncoder else {}
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = timm.create_model(arch, pretrained=False, num_classes=0, **kwargs)
    dim = model.num_features
    return cls(name, model, input_size=size, dim=dim, pooling="cls" if cls is TimmViTEncoder else "avg", device=device)


class OracleStateEncoder(Encoder):
    """The privileged simulator state as the "feature": the ceiling row of every table.

    ``encode(images, state=S)`` returns ``S`` as float32 ``(B, d)``; images are ignored.
    """

    name = "oracle-state"
    needs_pixels = False
    input_size = 0
    fingerprint = hashlib.sha256(b"oracle-state/v1").hexdigest()

    def __init__(self, state_dim: int | None = None):
        self.dim = state_dim or 0

    def encode(self, images, *, state=None) -> torch.Tensor:
        if state is None:
            raise ValueError("oracle-state needs the privileged state: encode(images, state=...)")
        out = torch.as_tensor(np.asarray(state, dtype=np.float32))
        self.dim = out.shape[-1]
        return out
