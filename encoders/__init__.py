"""encoders: frozen visual encoders behind one interface.

    >>> import encoders
    >>> enc = encoders.make("random-vit-tiny", input_size=112)
    >>> enc.encode(images)          # uint8 (B, H, W, 3) -> float32 (B, 192)
"""

from __future__ import annotations

from encoders.base import Encoder
from encoders.cards import Card, load_card, zoo_cards
from encoders.checkpoints import CheckpointError, UnsafeCheckpointError
from encoders.registry import available, make, names

__all__ = ["Card", "CheckpointError", "Encoder", "UnsafeCheckpointError", "available", "load_card", "make", "names", "zoo_cards"]
