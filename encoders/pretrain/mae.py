"""The MAE objective (He et al. 2022) on a timm ViT encoder, following facebookresearch/mae
``models_mae.py``: random masking by per-sample shuffling, encoder on the visible patches plus the
CLS token, a light Transformer decoder with mask tokens, MSE on the masked patches (optionally on
per-patch normalised pixels). Positional embeddings are fixed 2-D sin-cos, as in MAE.

The encoder keeps timm's parameter names, so ``encoder.state_dict()`` loads into
``timm.create_model(arch, num_classes=0)`` directly, and the whole model's state dict has MAE's own
layout (``decoder_*``, ``mask_token`` beside the encoder).
"""

from __future__ import annotations

import numpy as np
import torch
from timm.models.vision_transformer import Block
from torch import nn


def sincos_2d(embed_dim: int, grid: int, cls_token: bool = True) -> np.ndarray:
    """MAE's ``get_2d_sincos_pos_embed``: ``(grid*grid [+1], embed_dim)``."""
    gh, gw = np.meshgrid(np.arange(grid, dtype=np.float64), np.arange(grid, dtype=np.float64))
    pos = np.stack([gh, gw], axis=0).reshape(2, 1, grid, grid)

    def one_d(dim, p):
        omega = 1.0 / 10000 ** (np.arange(dim // 2, dtype=np.float64) / (dim / 2.0))
        out = np.einsum("m,d->md", p.reshape(-1), omega)
        return np.concatenate([np.sin(out), np.cos(out)], axis=1)

    emb = np.concatenate([one_d(embed_dim // 2, pos[0]), one_d(embed_dim // 2, pos[1])], axis=1)
    if cls_token:
        emb = np.concatenate([np.zeros([1, embed_dim]), emb], axis=0)
    return emb


class MaskedAutoencoder(nn.Module):
    """MAE around a timm ``VisionTransformer`` (``encoder``).

    Args:
        encoder: timm ViT with ``num_classes=0`` and a CLS token.
        decoder_dim, decoder_depth, decoder_heads: The decoder (MAE ViT-B: 512, 8, 16).
        norm_pix_loss: Normalise each target patch by its mean and variance (MAE's default for ViT-B).
    """

    def __init__(self, encoder: nn.Module, *, decoder_dim: int = 512, decoder_depth: int = 8,
                 decoder_heads: int = 16, norm_pix_loss: bool = True):
        super().__init__()
        self.encoder = encoder
        d = encoder.embed_dim
        self.patch = encoder.patch_embed.patch_size[0]
        self.grid = encoder.patch_embed.grid_size[0]
        n = self.grid * self.grid
        self.norm_pix_loss = norm_pix_loss
        with torch.no_grad():
            encoder.pos_embed.copy_(torch.from_numpy(sincos_2d(d, self.grid)).float().unsqueeze(0))
        encoder.pos_embed.requires_grad_(False)
        self.mask_token = nn.Parameter(torch.zeros(1, 1, decoder_dim))
        self.decoder_embed = nn.Linear(d, decoder_dim)
        self.decoder_pos_embed = nn.Parameter(
            torch.from_numpy(sincos_2d(decoder_dim, self.grid)).float().unsqueeze(0), requires_grad=False)
        self.decoder_blocks = nn.ModuleList(
            [Block(decoder_dim, decoder_heads, mlp_ratio=4.0, qkv_bias=True) for _ in range(decoder_depth)])
        self.decoder_norm = nn.LayerNorm(decoder_dim, eps=1e-6)
        self.decoder_pred = nn.Linear(decoder_dim, self.patch * self.patch * 3)
        assert n == encoder.patch_embed.num_patches
        nn.init.normal_(self.mask_token, std=0.02)
        for m in [self.decoder_embed, self.decoder_pred, *self.decoder_blocks.modules()]:
            if isinstance(m, nn.Linear):
                nn.init.xavier_uniform_(m.weight)
                if m.bias is not None:
                    nn.init.zeros_(m.bias)

    def patchify(self, imgs: torch.Tensor) -> torch.Tensor:
        """``(B, 3, H, W)`` -> ``(B, L, p*p*3)`` in MAE's order."""
        p, h = self.patch, self.grid
        x = imgs.reshape(imgs.shape[0], 3, h, p, h, p)
        return torch.einsum("nchpwq->nhwpqc", x).reshape(imgs.shape[0], h * h, p * p * 3)

    def random_masking(self, x: torch.Tensor, mask_ratio: float, generator: torch.Generator | None = None):
        n, length, d = x.shape
        keep = int(length * (1 - mask_ratio))
        noise = torch.rand(n, length, generator=generator).to(x.device)  # drawn on the CPU: one mask on any device
        ids_shuffle = torch.argsort(noise, dim=1)
        ids_restore = torch.argsort(ids_shuffle, dim=1)
        x_kept = torch.gather(x, 1, ids_shuffle[:, :keep].unsqueeze(-1).expand(-1, -1, d))
        mask = torch.ones(n, length, device=x.device)
        mask[:, :keep] = 0
        return x_kept, torch.gather(mask, 1, ids_restore), ids_restore

    def forward(self, imgs: torch.Tensor, mask_ratio: float = 0.75, generator: torch.Generator | None = None):
        """Loss on normalised images ``(B, 3, H, W)``; returns ``(loss, pred, mask)``."""
        enc = self.encoder
        x = enc.patch_embed(imgs) + enc.pos_embed[:, 1:, :]
        x, mask, ids_restore = self.random_masking(x, mask_ratio, generator)
        cls = (enc.cls_token + enc.pos_embed[:, :1, :]).expand(x.shape[0], -1, -1)
        x = torch.cat([cls, x], dim=1)
        x = enc.norm(enc.blocks(x))
        x = self.decoder_embed(x)
        mask_tokens = self.mask_token.expand(x.shape[0], ids_restore.shape[1] + 1 - x.shape[1], -1)
        x_ = torch.cat([x[:, 1:, :], mask_tokens], dim=1)
        x_ = torch.gather(x_, 1, ids_restore.unsqueeze(-1).expand(-1, -1, x.shape[2]))
        x = torch.cat([x[:, :1, :], x_], dim=1) + self.decoder_pos_embed
        for blk in self.decoder_blocks:
            x = blk(x)
        pred = self.decoder_pred(self.decoder_norm(x))[:, 1:, :]
        target = self.patchify(imgs)
        if self.norm_pix_loss:
            mean, var = target.mean(dim=-1, keepdim=True), target.var(dim=-1, keepdim=True)
            target = (target - mean) / (var + 1.0e-6) ** 0.5
        loss = ((pred - target) ** 2).mean(dim=-1)
        return (loss * mask).sum() / mask.sum(), pred, mask
