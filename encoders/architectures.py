"""Encoder networks built from a card's ``architecture`` string, with no weights downloaded.

* ``timm:<name>`` -- ``timm.create_model(name, pretrained=False, num_classes=0, **arch_kwargs)``
  (a ViT: pooled ``cls`` or ``mean``, tokens are the patch tokens after the final norm).
* ``torchvision:<resnet18|resnet34|resnet50>`` -- torchvision's ResNet with ``fc`` replaced by
  ``Identity``, as R3M builds its ``convnet`` (pooled: the global average pool; tokens: the cells
  of the last feature map).
"""

from __future__ import annotations

from functools import partial
from typing import Any

import torch
from torch import nn

from encoders.base import TimmViTEncoder, TorchImageEncoder
from h2r_base.errors import ConfigError

TORCHVISION_RESNETS = ("resnet18", "resnet34", "resnet50")


class TorchvisionResNetEncoder(TorchImageEncoder):
    """A torchvision ResNet whose ``fc`` is ``Identity`` (R3M's ``convnet``)."""

    def forward_pooled(self, x):
        return self.model(x)

    def forward_tokens(self, x):
        m = self.model
        x = m.maxpool(m.relu(m.bn1(m.conv1(x))))
        x = m.layer4(m.layer3(m.layer2(m.layer1(x))))
        return x.flatten(2).transpose(1, 2)


def build_network(architecture: str, arch_kwargs: dict[str, Any] | None = None) -> tuple[nn.Module, type, int]:
    """``(module, encoder class, feature dim)`` for an architecture string (see the module docstring)."""
    kwargs = dict(arch_kwargs or {})
    family, _, name = architecture.partition(":")
    if family == "timm":
        import timm

        eps = kwargs.pop("norm_eps", None)
        if eps is not None:
            kwargs["norm_layer"] = partial(nn.LayerNorm, eps=eps)
        model = timm.create_model(name, pretrained=False, num_classes=0, **kwargs)
        return model, TimmViTEncoder, model.num_features
    if family == "torchvision" and name in TORCHVISION_RESNETS:
        import torchvision

        model = getattr(torchvision.models, name)(weights=None)
        dim = model.fc.in_features
        model.fc = nn.Identity()
        return model, TorchvisionResNetEncoder, dim
    raise ConfigError(f"unknown architecture '{architecture}' (valid: timm:<vit name>, "
                      f"torchvision:{'|'.join(TORCHVISION_RESNETS)})")


def num_parameters(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
