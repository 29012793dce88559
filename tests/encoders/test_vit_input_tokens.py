"""``encoders.architectures.vit_input_tokens`` (timm's private ``_pos_embed``), pinned to the locked
timm: the tokens it gives, run through the blocks and the final norm, are ``forward_features``."""

from __future__ import annotations

from importlib.metadata import version

import torch

from encoders.architectures import vit_input_tokens

PINNED = "1.0.31"  # requirements.lock


def test_the_locked_timm_is_the_one_checked():
    assert version("timm") == PINNED, "re-check encoders.architectures.vit_input_tokens, then update PINNED"


def test_input_tokens_then_the_blocks_are_forward_features():
    import timm

    torch.manual_seed(0)
    model = timm.create_model("vit_tiny_patch16_224", pretrained=False, num_classes=0, img_size=32, depth=2).eval()
    x = torch.randn(2, 3, 32, 32)
    with torch.no_grad():
        tokens = vit_input_tokens(model, x)
        assert tokens.shape == (2, 1 + 4, 192)  # the class token and a 2x2 grid of patches
        out = model.norm(model.blocks(tokens))
        torch.testing.assert_close(out, model.forward_features(x), rtol=0, atol=0)
