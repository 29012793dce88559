"""Built-in encoders: shapes, seeded weights, fingerprints, the oracle, registry errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import encoders
from h2r_base.errors import ConfigError, UnknownNameError


@pytest.mark.parametrize("name,dim,tokens", [("random-vit-tiny", 192, 16), ("random-resnet18", 512, 4)])
def test_shapes_and_determinism(name, dim, tokens):
    enc = encoders.make(name, input_size=64)
    imgs = np.random.default_rng(0).integers(0, 256, (3, 80, 80, 3), dtype=np.uint8)  # resized by the encoder
    out = enc.encode(imgs)
    assert out.shape == (3, dim) and out.dtype == torch.float32 and enc.dim == dim
    assert enc.tokens(imgs).shape == (3, tokens, dim)
    twin = encoders.make(name, input_size=64)
    assert twin.fingerprint == enc.fingerprint
    torch.testing.assert_close(twin.encode(imgs), out)
    assert not torch.allclose(out[0], out[1]), "different images, different features"


def test_vit_b16_has_the_paper_shape():
    enc = encoders.make("random-vit-b16", input_size=32)
    assert enc.dim == 768 and sum(p.numel() for p in enc.model.parameters()) > 80e6


def test_encoder_rejects_bad_images():
    enc = encoders.make("random-vit-tiny", input_size=32)
    with pytest.raises(ValueError, match="uint8"):
        enc.encode(np.zeros((1, 32, 32, 3), np.float32))


def test_oracle_needs_state():
    enc = encoders.make("oracle-state")
    assert not enc.needs_pixels
    np.testing.assert_array_equal(enc.encode(None, state=np.ones((2, 5))).numpy(), np.ones((2, 5), np.float32))
    with pytest.raises(ValueError, match="state"):
        enc.encode(np.zeros((1, 8, 8, 3), np.uint8))


def test_registry_errors():
    with pytest.raises(UnknownNameError, match="did you mean 'random-vit-tiny'"):
        encoders.make("random-vit-tinny")
    with pytest.raises(ConfigError, match="no checkpoint"):
        encoders.make("random-vit-tiny", checkpoint="/nonexistent.pth")
    assert {"random-vit-tiny", "random-vit-b16", "random-resnet18", "oracle-state"} <= set(encoders.names())


def test_vit_pooling_choices():
    from encoders.base import TimmViTEncoder

    cls_enc = encoders.make("random-vit-tiny", input_size=32)
    mean_enc = TimmViTEncoder("mean-pooled", cls_enc.model, input_size=32, dim=cls_enc.dim, pooling="mean")
    imgs = np.random.default_rng(1).integers(0, 256, (2, 32, 32, 3), dtype=np.uint8)
    tokens = cls_enc.tokens(imgs)
    torch.testing.assert_close(mean_enc.encode(imgs), tokens.mean(dim=1))
    assert not torch.allclose(cls_enc.encode(imgs), mean_enc.encode(imgs))
    assert mean_enc.fingerprint != cls_enc.fingerprint, "pooling is part of the fingerprint"
