"""Pre-training recipes. ``paper`` presets follow ``paper/tables.json › protocol`` and are GPU-sized;
``smoke`` runs in seconds for tests; ``sim-mae-tiny`` is the recipe of the small MAE ViT-tiny the
harness builds as its default encoder (the harness supplies its frames)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from h2r_base.errors import UnknownNameError


@dataclass(frozen=True)
class PretrainPreset:
    """One recipe. Every field is written into the output card and report."""

    name: str
    """Preset name."""
    method: str
    """``mae`` or ``r3m``."""
    architecture: str
    """Encoder architecture string (see ``encoders.architectures``)."""
    arch_kwargs: dict[str, Any] = field(default_factory=dict)
    """Extra architecture keyword arguments (``img_size`` is set from ``image_size``)."""
    image_size: int = 224
    """Side of the square training frames."""
    batch_size: int = 128
    """Samples per step (MAE: frames; R3M: five-frame tuples)."""
    steps: int | None = None
    """Optimiser steps; ``None``: derived from ``epochs``."""
    epochs: float | None = None
    """Passes over the frames (MAE), used when ``steps`` is ``None``."""
    lr: float = 4e-4
    """Peak learning rate."""
    weight_decay: float = 0.05
    """AdamW weight decay (MAE); R3M uses Adam without decay."""
    warmup_steps: int = 0
    """Linear warm-up before the cosine decay (MAE)."""
    mask_ratio: float = 0.75
    """MAE: fraction of patches masked."""
    decoder_dim: int = 512
    """MAE decoder width."""
    decoder_depth: int = 8
    """MAE decoder depth."""
    decoder_heads: int = 16
    """MAE decoder heads."""
    norm_pix_loss: bool = True
    """MAE: per-patch normalised targets."""
    crop_min_scale: float = 0.2
    """Random-resized-crop minimum area fraction (MAE's augmentation)."""
    r3m_hidden: int = 1024
    """R3M language-head width."""
    seed: int = 0
    """Seeds initialisation, masking, batches and augmentation."""
    save_every: int = 200
    """Steps between resumable training-state saves."""

    def with_overrides(self, **kw) -> PretrainPreset:
        return replace(self, **{k: v for k, v in kw.items() if v is not None})

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


PRESETS: dict[tuple[str, str], PretrainPreset] = {
    ("mae", "paper"): PretrainPreset("paper", "mae", "timm:vit_base_patch16_224", image_size=224, batch_size=128,
                                     epochs=800, lr=4e-4, warmup_steps=2000),
    ("mae", "smoke"): PretrainPreset("smoke", "mae", "timm:vit_tiny_patch16_224", image_size=32, batch_size=8, steps=30,
                                     lr=2e-3, decoder_dim=32, decoder_depth=1, decoder_heads=2, crop_min_scale=0.8,
                                     save_every=10),
    ("r3m", "paper"): PretrainPreset("paper", "r3m", "timm:vit_base_patch16_224", image_size=224, batch_size=256,
                                     steps=20_000, lr=1e-4, weight_decay=0.0),
    ("r3m", "smoke"): PretrainPreset("smoke", "r3m", "timm:vit_tiny_patch16_224", image_size=32, batch_size=8, steps=30,
                                     lr=1e-3, weight_decay=0.0, r3m_hidden=32, save_every=10),
    ("mae", "sim-mae-tiny"): PretrainPreset(
        "sim-mae-tiny", "mae", "timm:vit_tiny_patch16_224", image_size=112, batch_size=64, steps=800, lr=1.5e-3,
        warmup_steps=100, decoder_dim=128, decoder_depth=2, decoder_heads=4, crop_min_scale=0.6, seed=0,
        save_every=200,
    ),
}


def get_pretrain_preset(method: str, name: str) -> PretrainPreset:
    """The preset ``name`` for ``method``; ``sim-mae-tiny`` implies ``mae``."""
    if name == "sim-mae-tiny":
        method = "mae"
    if method not in ("mae", "r3m"):
        raise UnknownNameError("pre-training method", method, ["mae", "r3m"])
    names = sorted({n for m, n in PRESETS if m == method})
    if (method, name) not in PRESETS:
        raise UnknownNameError(f"{method} pre-training preset", name, names)
    return PRESETS[(method, name)]
