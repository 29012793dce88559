"""Encoder networks built from a card's ``architecture`` string, with no weights downloaded.

* ``timm:<name>`` -- ``timm.create_model(name, pretrained=False, num_classes=0, **arch_kwargs)``
  (a ViT: pooled ``cls`` or ``mean``, tokens are the patch tokens after the final norm).
* ``torchvision:<resnet18|resnet34|resnet50>`` -- torchvision's ResNet with ``fc`` replaced by
  ``Identity``, as R3M builds its ``convnet`` (pooled: the global average pool; tokens: the cells
  of the last feature map).
"""

from __future__ import annotations

from collections.abc import Callable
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


#: Network builders by architecture family (the part before ``:``): ``fn(name, arch_kwargs) ->
#: (module, encoder class, feature dim)`` (:func:`register_architecture`).
_FAMILIES: dict[str, Callable[[str, dict[str, Any]], tuple[nn.Module, type, int]]] = {}


def register_architecture(family: str, build: Callable[[str, dict[str, Any]], tuple[nn.Module, type, int]]) -> None:
    """Make ``architecture = "<family>:<name>"`` buildable; ``build`` raises :class:`ConfigError` for
    a name it does not know."""
    if family in _FAMILIES:
        raise ConfigError(f"architecture family '{family}' is already registered")
    _FAMILIES[family] = build


def architecture_families() -> list[str]:
    """Every registered architecture family."""
    return sorted(_FAMILIES)


def _timm(name: str, kwargs: dict[str, Any]):
    import timm

    eps = kwargs.pop("norm_eps", None)
    if eps is not None:
        kwargs["norm_layer"] = partial(nn.LayerNorm, eps=eps)
    try:
        model = timm.create_model(name, pretrained=False, num_classes=0, **kwargs)
    except RuntimeError as err:  # timm: "Unknown model (...)"
        raise ConfigError(f"architecture 'timm:{name}': {err}") from None
    return model, TimmViTEncoder, model.num_features


def _torchvision(name: str, kwargs: dict[str, Any]):
    import torchvision

    if name not in TORCHVISION_RESNETS:
        raise ConfigError(f"unknown architecture 'torchvision:{name}' (valid: torchvision:{'|'.join(TORCHVISION_RESNETS)})")
    model = getattr(torchvision.models, name)(weights=None)
    dim = model.fc.in_features
    model.fc = nn.Identity()
    return model, TorchvisionResNetEncoder, dim


register_architecture("timm", _timm)


def vit_input_tokens(model, x):
    """A timm ``VisionTransformer``'s tokens as its first block receives them: patch embedding,
    position embedding and prefix tokens (timm's private ``_pos_embed``, timm 1.0.31, pinned by
    ``tests/encoders/test_vit_input_tokens.py``), patch dropout, pre-norm -- ``forward_features`` up to
    the blocks."""
    return model.norm_pre(model.patch_drop(model._pos_embed(model.patch_embed(x))))
register_architecture("torchvision", _torchvision)


def check_architecture(architecture: str) -> str:
    """``architecture`` if its family is registered and it names a network, else :class:`ConfigError`."""
    family, sep, name = str(architecture).partition(":")
    if not sep or not name or family not in _FAMILIES:
        raise ConfigError(f"unknown architecture '{architecture}' (valid: " +
                          ", ".join(f"{f}:<name>" for f in architecture_families()) + ")")
    return architecture


def build_network(architecture: str, arch_kwargs: dict[str, Any] | None = None) -> tuple[nn.Module, type, int]:
    """``(module, encoder class, feature dim)`` for an architecture string (see the module docstring)."""
    family, _, name = check_architecture(architecture).partition(":")
    return _FAMILIES[family](name, dict(arch_kwargs or {}))


def num_parameters(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
