"""The encoder registry: ``encoders.make(name)`` and the listing behind ``h2r-eval encoders``."""

from __future__ import annotations

from dataclasses import dataclass

from encoders.base import Encoder
from h2r_envs.errors import ConfigError, UnknownNameError


@dataclass(frozen=True)
class EncoderEntry:
    """One registered encoder as listed by ``h2r-eval encoders``."""

    name: str
    architecture: str
    source: str
    weights_available: bool


def _entries() -> dict[str, EncoderEntry]:
    from encoders.builtin import RANDOM_ARCHS

    out = {
        name: EncoderEntry(name, arch, f"built-in: random init, seed 0", True)
        for name, (arch, _, _) in RANDOM_ARCHS.items()
    }
    out["oracle-state"] = EncoderEntry("oracle-state", "privileged state", "built-in: simulator state", True)
    return out


def names() -> list[str]:
    """Every registered encoder name."""
    return sorted(_entries())


def available() -> list[EncoderEntry]:
    """Every registered encoder with whether its weights are present."""
    return [e for _, e in sorted(_entries().items())]


def make(name: str, checkpoint: str | None = None, device=None, *, input_size: int | None = None) -> Encoder:
    """Build a registered encoder.

    Args:
        name: Registry name, e.g. ``random-vit-tiny`` or ``oracle-state``.
        checkpoint: Path to a weights file; the built-in encoders take none.
        device: Torch device (default CPU).
        input_size: Side of the square network input (default: the architecture's own).

    Raises:
        UnknownNameError: for an unregistered name, with the closest match.
        ConfigError: for a checkpoint given to an encoder that takes none.
    """
    from encoders.builtin import RANDOM_ARCHS, OracleStateEncoder, make_random

    if name not in _entries():
        raise UnknownNameError("encoder", name, names())
    if checkpoint is not None:
        raise ConfigError(f"encoder '{name}' is built in and takes no checkpoint")
    if name == "oracle-state":
        return OracleStateEncoder()
    if name in RANDOM_ARCHS:
        return make_random(name, input_size=input_size, device=device)
    raise UnknownNameError("encoder", name, names())
