"""The encoder registry: ``encoders.make(name_or_card)`` and the listing behind ``h2r-eval encoders``.

Names resolve to the built-in encoders (``random-*``, ``oracle-state``), to a card under
``encoders/zoo/`` or to a card outside the package (:func:`encoders.cards.user_cards`: the harness's own
under ``$H2R_HOME/cards/``, ``$H2R_CARDS`` folders, ``h2r.encoders`` plugins); a path to a ``.toml``
card file works wherever a name does (:func:`check_encoder`, :func:`card_reference`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from encoders.base import Encoder
from encoders.cards import Card, load_card, user_cards, zoo_cards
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
    """The zoo's cards and those outside the package (:func:`encoders.cards.user_cards`), by name.

    Raises:
        ConfigError: a card outside the package takes the name of a built-in encoder, a zoo card or
            another card.
    """
    zoo, local = zoo_cards(), user_cards()
    for name, (card, origin) in local.items():
        _check_free(name, card.path or origin, zoo)
    return {**zoo, **{name: card for name, (card, _) in local.items()}}


def _check_free(name: str, where: str, zoo: dict[str, Card]) -> None:
    if name in zoo or name in _builtin_entries():
        raise ConfigError(f"card {where}: '{name}' is already the name of a "
                          f"{'zoo card' if name in zoo else 'built-in encoder'}; rename it")


def is_card_file(name_or_path: str | Path) -> bool:
    """Whether ``--encoder`` got a card file (``*.toml``) rather than a registered name."""
    return str(name_or_path).endswith(".toml")


def card_reference(name_or_path: str | Path) -> dict[str, Any] | None:
    """For a card file: ``{"name", "path", "sha256"}`` (the card's own name, its absolute path and the
    file's hash: what a result's fingerprint records); ``None`` for a registered name.

    Raises:
        ConfigError: the file is missing or not a valid card, or its name is already registered.
    """
    if not is_card_file(name_or_path):
        return None
    path = Path(name_or_path).expanduser().resolve()
    if not path.is_file():
        raise ConfigError(f"card file {name_or_path} not found")
    card = load_card(path)
    registered = all_cards()
    other = registered.get(card.name)
    if card.name in _builtin_entries() or (other is not None and other.path != str(path)):
        what = "a built-in encoder" if other is None else f"the card {other.path}"
        raise ConfigError(f"card {path}: '{card.name}' is already the name of {what}; rename it")
    return {"name": card.name, "path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


def encoder_label(name_or_path: str | Path) -> str:
    """The name an encoder goes by in results and tables: a card file's ``name``, else the name itself."""
    ref = card_reference(name_or_path)
    return ref["name"] if ref else str(name_or_path)


def check_encoder(name_or_path: str | Path, checkpoint: str | Path | None = None) -> str:
    """Check, before any work, that ``name_or_path`` can be built: a registered name or a valid card file,
    supported, with its weights present (or ``checkpoint``). Returns its :func:`encoder_label`.

    Raises:
        UnknownNameError: an unregistered name (with the closest match).
        ConfigError / CheckpointError: a bad card, an unsupported encoder, missing weights.
    """
    label = encoder_label(name_or_path)
    card = resolve_card(name_or_path)
    if card is None:
        return label
    _check_supported(card)
    path = Path(checkpoint) if checkpoint is not None else card.weights_path
    if not path.is_file():
        raise _missing_weights(card, path)
    return label


def _check_supported(card: Card) -> None:
    if card.status != "ok":
        raise ConfigError(f"encoder '{card.name}' ({card.architecture}) is not supported by this harness yet: "
                          f"{card.description}")


def _missing_weights(card: Card, path: Path) -> CheckpointError:
    hint = f"; build it with `{card.build_command}`" if card.build_command else ""
    return CheckpointError(f"weights for '{card.name}' not found at {path}: put the file there (or set "
                           f"$H2R_WEIGHTS, or pass --checkpoint PATH, checkpoint= in Python){hint}; source: {card.source}")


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


def resolve_card(name_or_card: str | Path | Card) -> Card | None:
    """The card for a zoo name, a ``.toml`` path or a :class:`Card`; ``None`` for a built-in name."""
    if isinstance(name_or_card, Card):
        return name_or_card
    if name_or_card in _builtin_entries():
        return None
    cards = all_cards()
    if name_or_card in cards:
        return cards[name_or_card]
    if is_card_file(name_or_card):
        path = Path(name_or_card).expanduser()
        if not path.is_file():
            raise ConfigError(f"card file {name_or_card} not found")
        return load_card(path.resolve())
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

    _check_supported(card)
    path = Path(checkpoint) if checkpoint is not None else card.weights_path
    if not path.is_file():
        raise _missing_weights(card, path)
    digest = verify_sha256(path, card.sha256 or None, label=card.name)
    ckpt = read_checkpoint(path)
    state_dict = extract_state_dict(card.format, ckpt, card=card)
    model, encoder_cls, dim = build_network(card.architecture, card.arch_kwargs)
    load_strict(model, state_dict, source=f"{path} ({card.format} layout)")
    if not card.sha256:
        record_first_load(path, digest, label=card.name)
    return encoder_cls(card.name, model, input_size=card.input_size, dim=dim, mean=card.mean, std=card.std,
                       pooling=card.pooling, device=device, weights_sha256=digest, resize=card.resize)
