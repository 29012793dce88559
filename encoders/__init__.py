"""encoders: frozen visual encoders behind one interface.

    >>> import encoders
    >>> enc = encoders.make("random-vit-tiny", input_size=112)
    >>> enc.encode(images)          # uint8 (B, H, W, 3) -> float32 (B, 192)
"""

from __future__ import annotations

from encoders.base import Encoder
from encoders.registry import available, make, names

__all__ = ["Encoder", "available", "make", "names"]
