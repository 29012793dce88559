"""The :class:`Encoder` interface every frozen visual encoder implements: pixels in, features out.

``encode(images)`` maps uint8 ``(B, H, W, 3)`` frames to pooled features ``(B, D)`` and ``tokens(images)``
to spatial tokens ``(B, N, D)``; ``fingerprint`` (sha256 of weights and preprocessing) keys every
cache of an encoder's outputs.
"""

from __future__ import annotations

import hashlib
import json
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def resize_shorter(x: torch.Tensor, size: int) -> torch.Tensor:
    """Resize ``(B, C, H, W)`` so the shorter side is ``size`` (torchvision ``Resize(size)`` semantics)."""
    h, w = x.shape[-2:]
    if h <= w:
        new_h, new_w = size, int(size * w / h)
    else:
        new_h, new_w = int(size * h / w), size
    return F.interpolate(x, size=(new_h, new_w), mode="bilinear", antialias=True, align_corners=False)


def state_dict_sha256(module: torch.nn.Module) -> str:
    """sha256 over parameter names, shapes and bytes, in state-dict order."""
    h = hashlib.sha256()
    for name, tensor in module.state_dict().items():
        t = tensor.detach().cpu().contiguous()
        h.update(name.encode())
        h.update(str(tuple(t.shape)).encode())
        h.update(t.numpy().tobytes() if t.dtype != torch.bfloat16 else t.float().numpy().tobytes())
    return h.hexdigest()


class Encoder(ABC):
    """A frozen visual encoder.

    Attributes:
        name: Registry name (``random-vit-tiny``).
        dim: Size ``D`` of one pooled feature vector.
        input_size: Side of the square image the network sees after preprocessing.
        fingerprint: sha256 of the weights and the preprocessing; part of every feature-cache key.
        needs_pixels: ``False`` for pseudo-encoders that read only the simulator state.
    """

    name: str
    dim: int
    input_size: int
    fingerprint: str
    needs_pixels: bool = True

    @abstractmethod
    def encode(self, images: np.ndarray | torch.Tensor, *, state: np.ndarray | None = None) -> torch.Tensor:
        """Pooled features.

        Args:
            images: uint8 ``(B, H, W, 3)``.
            state: Privileged state ``(B, d)``; only pseudo-encoders read it.

        Returns:
            float32 ``(B, D)`` on the CPU.
        """

    def tokens(self, images: np.ndarray | torch.Tensor) -> torch.Tensor:
        """Spatial tokens, float32 ``(B, N, D)``; encoders without them raise ``NotImplementedError``."""
        raise NotImplementedError(f"{self.name} has no spatial tokens")

    def describe(self) -> dict[str, Any]:
        """A JSON-able summary recorded in every result file."""
        return {"name": self.name, "dim": self.dim, "input_size": self.input_size, "fingerprint": self.fingerprint}


class TorchImageEncoder(Encoder):
    """An encoder around a torch module: resize + normalise, then the module, under inference mode.

    Subclasses implement :meth:`forward_pooled` and optionally :meth:`forward_tokens` on preprocessed
    float input ``(B, 3, S, S)``; both are differentiable, so a policy that fine-tunes the network
    calls them (after :meth:`preprocess_float`) inside its own forward pass.

    Attributes:
        model: The torch module (frozen: eval mode, no gradients).
        device: Where it runs.
    """

    def __init__(
        self,
        name: str,
        model: torch.nn.Module,
        *,
        input_size: int,
        dim: int,
        mean: tuple[float, float, float] = IMAGENET_MEAN,
        std: tuple[float, float, float] = IMAGENET_STD,
        pooling: str = "cls",
        device: str | torch.device | None = None,
        weights_sha256: str | None = None,
        resize: int | None = None,
    ):
        self.name = name
        self.device = torch.device(device or "cpu")
        self.model = model.eval().requires_grad_(False).to(self.device)
        self.input_size = int(input_size)
        self.resize = int(resize) if resize else None
        self.dim = int(dim)
        self.pooling = pooling
        self._mean = torch.tensor(mean, device=self.device).view(1, 3, 1, 1)
        self._std = torch.tensor(std, device=self.device).view(1, 3, 1, 1)
        # uint8 frames that need no resizing are normalised in one pass: (x - 255 mean) / (255 std)
        self._mean255, self._std255 = self._mean * 255.0, self._std * 255.0
        preprocessing = {"input_size": self.input_size, "resize": self.resize, "mean": list(mean), "std": list(std),
                         "pooling": pooling}
        weights = weights_sha256 or state_dict_sha256(self.model)
        self.fingerprint = hashlib.sha256(
            json.dumps({"weights": weights, "preprocessing": preprocessing}, sort_keys=True).encode()
        ).hexdigest()

    def preprocess(self, images: np.ndarray | torch.Tensor) -> torch.Tensor:
        """uint8 ``(B, H, W, 3)`` -> normalised float ``(B, 3, S, S)`` on the encoder's device.

        Frames already ``S x S`` are only normalised. Others are resized to ``S`` -- or, with
        ``resize`` set, resized to ``resize`` and centre-cropped to ``S``, as R3M's
        ``Resize(256) + CenterCrop(224)`` does -- with antialiased bilinear interpolation.
        """
        x = torch.as_tensor(np.asarray(images) if not isinstance(images, torch.Tensor) else images)
        if x.dtype != torch.uint8 or x.ndim != 4 or x.shape[-1] != 3:
            raise ValueError(f"images must be uint8 (B, H, W, 3), got {x.dtype} {tuple(x.shape)}")
        s = self.input_size
        x = x.to(self.device).permute(0, 3, 1, 2)
        if x.shape[-2:] == (s, s):
            return x.float().sub_(self._mean255).div_(self._std255)
        return self.preprocess_float(x.float().div_(255.0))

    def preprocess_float(self, x: torch.Tensor) -> torch.Tensor:
        """Float ``(B, 3, H, W)`` in ``[0, 1]`` (lerobot's image layout) -> normalised ``(B, 3, S, S)``.

        Differentiable, so a policy that fine-tunes the encoder (``--mode finetune``) uses it inside
        its forward pass; :meth:`preprocess` calls it for uint8 frames that need resizing.
        """
        s = self.input_size
        if self.resize:
            x = resize_shorter(x, self.resize)
            top, left = int(round((x.shape[-2] - s) / 2.0)), int(round((x.shape[-1] - s) / 2.0))  # CenterCrop
            x = x[..., top : top + s, left : left + s]
        elif x.shape[-2:] != (s, s):
            x = F.interpolate(x, size=(s, s), mode="bilinear", antialias=True, align_corners=False)
        # the constants follow the input (a fine-tuned copy of the network may live on another device)
        return (x - self._mean.to(x.device)) / self._std.to(x.device)

    def encode(self, images, *, state=None) -> torch.Tensor:
        with torch.inference_mode():
            return self.forward_pooled(self.preprocess(images)).float().cpu()

    def tokens(self, images) -> torch.Tensor:
        with torch.inference_mode():
            return self.forward_tokens(self.preprocess(images)).float().cpu()

    @abstractmethod
    def forward_pooled(self, x: torch.Tensor) -> torch.Tensor:
        """Pooled features ``(B, D)`` of preprocessed input ``(B, 3, S, S)`` (with gradients if enabled)."""

    def forward_tokens(self, x: torch.Tensor) -> torch.Tensor:
        """Spatial tokens ``(B, N, D)`` of preprocessed input ``(B, 3, S, S)``."""
        raise NotImplementedError(f"{self.name} has no spatial tokens")


class TimmViTEncoder(TorchImageEncoder):
    """A timm VisionTransformer: ``cls`` (final-norm CLS token), ``mean`` (mean of patch tokens)."""

    def forward_pooled(self, x):
        tokens = self.model.forward_features(x)
        if self.pooling == "mean":
            return tokens[:, self.model.num_prefix_tokens :].mean(dim=1)
        return tokens[:, 0]

    def forward_tokens(self, x):
        return self.model.forward_features(x)[:, self.model.num_prefix_tokens :]


class TimmConvEncoder(TorchImageEncoder):
    """A timm CNN (ResNet): global average pool of the last feature map; tokens are its cells."""

    def forward_pooled(self, x):
        return self.model.forward_features(x).mean(dim=(2, 3))

    def forward_tokens(self, x):
        fmap = self.model.forward_features(x)
        return fmap.flatten(2).transpose(1, 2)
