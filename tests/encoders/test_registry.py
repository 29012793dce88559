"""Registry-wide: every registered encoder either builds and encodes, or says exactly what is missing."""

from __future__ import annotations

import numpy as np
import pytest

import encoders
from encoders.checkpoints import CheckpointError
from encoders.registry import resolve_card
from h2r_base.errors import ConfigError


@pytest.mark.parametrize("name", encoders.names())
def test_every_encoder_builds_or_names_what_is_missing(name, tmp_path, monkeypatch):
    monkeypatch.setenv("H2R_HOME", str(tmp_path))  # no weights anywhere
    monkeypatch.delenv("H2R_WEIGHTS", raising=False)
    card = resolve_card(name)
    if card is None:  # built in: needs no files
        enc = encoders.make(name, input_size=32)
        images = np.random.default_rng(0).integers(0, 256, (2, 32, 32, 3), dtype=np.uint8)
        out = enc.encode(images, state=np.zeros((2, 5), np.float32)).numpy()
        assert out.shape == (2, enc.dim) and np.isfinite(out).all() and len(enc.fingerprint) == 64
    elif card.status != "ok":
        with pytest.raises(ConfigError, match="not supported by this harness yet"):
            encoders.make(name)
    else:
        with pytest.raises(CheckpointError, match=f"weights for '{name}' not found at {tmp_path}"):
            encoders.make(name)
