"""encoders: frozen visual encoders behind one interface.

    >>> import encoders
    >>> enc = encoders.make("random-vit-tiny", input_size=112)
    >>> enc.encode(images)          # uint8 (B, H, W, 3) -> float32 (B, 192)
"""

from __future__ import annotations

from encoders.base import Encoder
from encoders.cards import Card, load_card, zoo_cards
from encoders.checkpoints import CheckpointError, UnsafeCheckpointError
from encoders.registry import available, card_reference, check_encoder, encoder_label, make, names

__all__ = ["Card", "CheckpointError", "Encoder", "UnsafeCheckpointError", "available", "card_reference", "check_encoder",
           "encoder_label", "load_card", "make", "names", "zoo_cards"]
