"""The encoder registry: ``encoders.make(name_or_card)`` and the listing behind ``h2r-eval encoders``.

Names resolve to the built-in encoders (``random-*``, ``oracle-state``), to a card under
``encoders/zoo/`` or to one the harness built under ``$H2R_HOME/cards/`` (the distilled positive
controls); a path to a ``.toml`` card file works too.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from encoders.base import Encoder
from encoders.cards import Card, load_card, local_cards, zoo_cards
from encoders.checkpoints import CheckpointError, load_strict, read_checkpoint, record_first_load, verify_sha256
from h2r_base.errors import ConfigError, UnknownNameError


@dataclass(frozen=True)
class EncoderEntry:
    """One registered encoder as listed by ``h2r-eval encoders``."""

    name: str
    architecture: str
    source: str
    weights_available: bool
    weights_path: str = ""
    status: str = "ok"


def _builtin_entries() -> dict[str, EncoderEntry]:
    from encoders.builtin import RANDOM_ARCHS

    out = {name: EncoderEntry(name, arch, "built-in: random init, seed 0", True)
           for name, (arch, _, _) in RANDOM_ARCHS.items()}
    out["oracle-state"] = EncoderEntry("oracle-state", "privileged state", "built-in: simulator state", True)
    return out


def all_cards() -> dict[str, Card]:
    """The zoo's cards and the ones built here (``$H2R_HOME/cards/``), by name.

    Raises:
        ConfigError: a card built here takes the name of a built-in encoder or a zoo card.
    """
    zoo, local = zoo_cards(), local_cards()
    for name, card in local.items():
        if name in zoo or name in _builtin_entries():
            raise ConfigError(f"card {card.path}: '{name}' is already the name of a "
                              f"{'zoo card' if name in zoo else 'built-in encoder'}; rename or remove the file")
    return {**zoo, **local}


def names() -> list[str]:
    """Every registered encoder name (built-ins and cards)."""
    return sorted(set(_builtin_entries()) | set(all_cards()))


def available() -> list[EncoderEntry]:
    """Every registered encoder with whether its weights are present."""
    out = dict(_builtin_entries())
    for name, card in all_cards().items():
        out[name] = EncoderEntry(name, card.architecture, card.source, card.weights_path.is_file(),
                                 str(card.weights_path), card.status)
    return [e for _, e in sorted(out.items())]


def resolve_card(name_or_card: str | Card) -> Card | None:
    """The card for a zoo name, a ``.toml`` path or a :class:`Card`; ``None`` for a built-in name."""
    if isinstance(name_or_card, Card):
        return name_or_card
    if name_or_card in _builtin_entries():
        return None
    cards = all_cards()
    if name_or_card in cards:
        return cards[name_or_card]
    if str(name_or_card).endswith(".toml"):
        return load_card(name_or_card)
    raise UnknownNameError("encoder", str(name_or_card), names())


def make(name_or_card: str | Card, checkpoint: str | Path | None = None, device=None, *,
         input_size: int | None = None) -> Encoder:
    """Build an encoder.

    Args:
        name_or_card: A registry name (``random-vit-tiny``, ``mae-h2r``), a card file path or a Card.
        checkpoint: Weights file for a card (default: the card's ``$H2R_HOME/weights/`` path).
        device: Torch device (default CPU).
        input_size: Network input side for the built-in random encoders (cards fix their own).

    Raises:
        UnknownNameError: an unregistered name, with the closest match.
        CheckpointError: missing weights (the message names the path to use), an unsafe pickle, a
            wrong layout or a partial load (missing / unexpected keys listed).
    """
    from encoders.builtin import RANDOM_ARCHS, OracleStateEncoder, make_random

    card = resolve_card(name_or_card)
    if card is None:
        if checkpoint is not None:
            raise ConfigError(f"encoder '{name_or_card}' is built in and takes no checkpoint")
        if name_or_card == "oracle-state":
            return OracleStateEncoder()
        assert name_or_card in RANDOM_ARCHS
        return make_random(str(name_or_card), input_size=input_size, device=device)
    return make_from_card(card, checkpoint, device=device)


def make_from_card(card: Card, checkpoint: str | Path | None = None, *, device=None) -> Encoder:
    """Load ``card``'s network with weights from ``checkpoint`` (or the card's weights path)."""
    from encoders.architectures import build_network
    from encoders.formats import extract_state_dict

    if card.status != "ok":
        raise ConfigError(f"encoder '{card.name}' ({card.architecture}) is not supported by this harness yet: "
                          f"{card.description}")
    path = Path(checkpoint) if checkpoint is not None else card.weights_path
    if not path.is_file():
        hint = f"; build it with `{card.build_command}`" if card.build_command else ""
        raise CheckpointError(
            f"weights for '{card.name}' not found at {path}: put the file there (or set $H2R_WEIGHTS, or pass "
            f"checkpoint=...){hint}; source: {card.source}"
        )
    digest = verify_sha256(path, card.sha256 or None, label=card.name)
    ckpt = read_checkpoint(path)
    state_dict = extract_state_dict(card.format, ckpt, convnet=card.convnet)
    model, encoder_cls, dim = build_network(card.architecture, card.arch_kwargs)
    load_strict(model, state_dict, source=f"{path} ({card.format} layout)")
    if not card.sha256:
        record_first_load(path, digest, label=card.name)
    return encoder_cls(card.name, model, input_size=card.input_size, dim=dim, mean=card.mean, std=card.std,
                       pooling=card.pooling, device=device, weights_sha256=digest, resize=card.resize)
