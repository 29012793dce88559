"""Checkpoint layouts of the projects whose encoders the harness loads, and how each maps to a model.

Each function takes the top-level dict of a file and returns the encoder's state dict in the naming
of the model that :mod:`encoders.architectures` builds (timm ViT or torchvision ResNet). The layouts
(see ``tests/encoders/checkpoint_layouts.py`` for the upstream sources):

* ``mae`` -- facebookresearch/mae: ``main_pretrain.py`` saves ``{"model", "optimizer", "epoch",
  "scaler", "args"}`` with encoder *and* decoder weights under ``model``; the released
  ``mae_pretrain_vit_*.pth`` files hold ``{"model": encoder}``. Decoder weights (``decoder_*``) and
  ``mask_token`` are dropped; the encoder names are timm's.
* ``mvp`` -- ir413/mvp: ``{"model": encoder}`` in timm naming, no head.
* ``vc1`` -- facebookresearch/eai-vc: ``{"model": ...}``, ``decoder*`` and ``mask_token`` filtered
  as ``load_mae_encoder`` does.
* ``r3m`` -- facebookresearch/r3m: ``{"r3m": state_dict of DataParallel(R3M)}`` (+ ``global_step``
  in ``snapshot.pt``): ``module.convnet.*`` beside the language heads ``module.lang_enc.*`` /
  ``module.lang_rew.*``, which are dropped as ``remove_language_head`` does. ``convnet`` is a
  torchvision ResNet (fc removed) or, for R3M's ViT option, a Hugging Face ``ViTModel``, whose names
  are converted to timm's here.
* ``timm`` / ``torchvision`` -- a plain state dict (also nested under ``state_dict`` or ``model``),
  in a ``.pth`` or ``.safetensors`` file.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import torch

from encoders.checkpoints import CheckpointError
from h2r_base.errors import ConfigError


def _top(ckpt: dict[str, Any], key: str, fmt: str) -> dict[str, torch.Tensor]:
    if key not in ckpt or not isinstance(ckpt[key], dict):
        raise CheckpointError(f"not a {fmt} checkpoint: no '{key}' entry (top-level keys: {sorted(ckpt)})")
    return dict(ckpt[key])


def _drop_mae_decoder(sd: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {k: v for k, v in sd.items() if not k.startswith("decoder") and k != "mask_token"}


def hf_vit_to_timm(sd: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Hugging Face ``ViTModel`` names -> timm ``VisionTransformer`` names (q, k, v fused to qkv)."""
    out: dict[str, torch.Tensor] = {}
    simple = {
        "embeddings.cls_token": "cls_token",
        "embeddings.position_embeddings": "pos_embed",
        "embeddings.patch_embeddings.projection.weight": "patch_embed.proj.weight",
        "embeddings.patch_embeddings.projection.bias": "patch_embed.proj.bias",
        "layernorm.weight": "norm.weight",
        "layernorm.bias": "norm.bias",
    }
    per_layer = {
        "layernorm_before": "norm1",
        "layernorm_after": "norm2",
        "attention.output.dense": "attn.proj",
        "intermediate.dense": "mlp.fc1",
        "output.dense": "mlp.fc2",
    }
    qkv: dict[tuple[int, str], dict[str, torch.Tensor]] = {}
    for key, value in sd.items():
        if key in simple:
            out[simple[key]] = value
            continue
        if key.startswith("pooler."):
            continue  # ViTModel's pooler (dense + tanh) is not part of the features
        m = re.fullmatch(r"encoder\.layer\.(\d+)\.(.+)\.(weight|bias)", key)
        if not m:
            out[key] = value  # left as is: load_strict reports it as unexpected
            continue
        i, name, kind = int(m.group(1)), m.group(2), m.group(3)
        qm = re.fullmatch(r"attention\.attention\.(query|key|value)", name)
        if qm:
            qkv.setdefault((i, kind), {})[qm.group(1)] = value
        elif name in per_layer:
            out[f"blocks.{i}.{per_layer[name]}.{kind}"] = value
        else:
            out[key] = value
    for (i, kind), parts in qkv.items():
        if set(parts) != {"query", "key", "value"}:
            raise CheckpointError(f"layer {i}: attention {kind} needs query, key and value, found {sorted(parts)}")
        out[f"blocks.{i}.attn.qkv.{kind}"] = torch.cat([parts["query"], parts["key"], parts["value"]], dim=0)
    return out


#: Checkpoint layouts by name: ``fn(top-level dict, card) -> state dict`` (:func:`register_format`).
_FORMATS: dict[str, Callable[[dict[str, Any], Any], dict[str, torch.Tensor]]] = {}


def register_format(name: str, extract: Callable[[dict[str, Any], Any], dict[str, torch.Tensor]]) -> None:
    """Make ``format = "<name>"`` loadable: ``extract(top-level dict, card)`` returns the encoder's state
    dict in the naming of the model :mod:`encoders.architectures` builds (raise :class:`CheckpointError`
    when the file is not of that layout)."""
    if name in _FORMATS:
        raise ConfigError(f"checkpoint format '{name}' is already registered")
    _FORMATS[name] = extract


def format_names() -> list[str]:
    """Every registered checkpoint format."""
    return sorted(_FORMATS)


def _under_model(fmt: str, drop_decoder: bool):
    def extract(ckpt, card):
        sd = _top(ckpt, "model", fmt)
        return _drop_mae_decoder(sd) if drop_decoder else sd
    return extract


def _r3m(ckpt, card):
    sd = _top(ckpt, "r3m", "r3m")
    sd = {k.removeprefix("module."): v for k, v in sd.items()}
    sd = {k: v for k, v in sd.items() if not k.startswith(("lang_enc.", "lang_rew."))}
    if any(not k.startswith("convnet.") for k in sd):
        others = sorted(k for k in sd if not k.startswith("convnet."))
        raise CheckpointError(f"not an R3M checkpoint: entries outside convnet/lang heads: {others[:8]}")
    sd = {k[len("convnet."):]: v for k, v in sd.items()}
    return hf_vit_to_timm(sd) if getattr(card, "convnet", "resnet") == "hf-vit" else sd


def _plain(ckpt, card):
    for key in ("state_dict", "model"):
        if key in ckpt and isinstance(ckpt[key], dict):
            return dict(ckpt[key])
    return {k: v for k, v in ckpt.items() if isinstance(v, torch.Tensor)}


for _name, _fn in (("mae", _under_model("mae", True)), ("vc1", _under_model("vc1", True)),
                   ("mvp", _under_model("mvp", False)), ("r3m", _r3m), ("timm", _plain), ("torchvision", _plain)):
    register_format(_name, _fn)


def check_format(fmt: str) -> str:
    """``fmt`` if it is registered, else :class:`ConfigError` naming the valid ones."""
    if fmt not in _FORMATS:
        raise ConfigError(f"unknown checkpoint format '{fmt}' (valid: {', '.join(format_names())})")
    return fmt


def extract_state_dict(fmt: str, ckpt: dict[str, Any], *, card: Any = None) -> dict[str, torch.Tensor]:
    """The encoder's state dict from a checkpoint of layout ``fmt`` (see the module docstring).

    Args:
        fmt: A registered format (:func:`format_names`).
        ckpt: The file's top-level dict.
        card: The encoder's card (``convnet`` tells R3M's ResNet from its Hugging Face ViT).
    """
    if fmt not in _FORMATS:
        raise CheckpointError(f"unknown checkpoint format '{fmt}' (valid: {', '.join(format_names())})")
    return _FORMATS[fmt](ckpt, card)
