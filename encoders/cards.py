"""Encoder cards: one small TOML file per encoder under ``encoders/zoo/``.

A card names the network (``architecture`` + ``arch_kwargs``), the checkpoint ``format`` (see
:mod:`encoders.formats`), preprocessing (``input_size``, optional ``resize`` before a centre crop,
``mean``/``std``), ``pooling`` (``cls`` or ``mean`` for ViTs, ``avg`` for ResNets), where the weights
come from (``source``, ``sha256`` when the publisher lists one) and which rows of the H2R paper's
tables the encoder fills (``paper_rows = [[table id, row label], ...]``, the ids and labels of the
paper's tables data).

Weights live at ``$H2R_HOME/weights/<weights_file>`` (``$H2R_WEIGHTS`` points elsewhere); an absolute
``weights_file`` is used as it is, and a card outside the package finds a relative one beside itself
first (``my.toml`` next to ``my.pth``).

Your own encoders need no edit of the package (:func:`user_cards`): the registry reads, beside the zoo,
every card in ``$H2R_HOME/cards/`` (where the harness puts the cards it builds: the distilled positive
controls), in each folder of ``$H2R_CARDS`` (``h2r-eval --cards DIR`` sets it) and those that installed
packages declare under the ``h2r.encoders`` entry-point group; and ``--encoder path/to/card.toml``
takes a card file directly.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

from encoders.base import IMAGENET_MEAN, IMAGENET_STD
from h2r_base.errors import ConfigError
from h2r_base.plugins import declarations_in, read_toml
from h2r_base.storage import h2r_home

ZOO_DIR = Path(__file__).parent / "zoo"
STATUSES = ("ok", "unsupported")
POOLINGS = ("cls", "mean", "avg")
#: Folders of cards to read beside ``$H2R_HOME/cards`` (``os.pathsep``-separated).
CARDS_ENV = "H2R_CARDS"
#: Entry-point group of installed packages' cards (see :func:`plugin_cards`).
PLUGIN_GROUP = "h2r.encoders"


@dataclass(frozen=True)
class Card:
    """One encoder card (see the module docstring for the fields)."""

    name: str
    description: str
    architecture: str
    format: str
    weights_file: str
    source: str
    input_size: int = 224
    resize: int | None = None
    mean: tuple[float, float, float] = IMAGENET_MEAN
    std: tuple[float, float, float] = IMAGENET_STD
    pooling: str = "cls"
    convnet: str = "resnet"
    arch_kwargs: dict[str, Any] = field(default_factory=dict)
    sha256: str = ""
    pretraining: str = ""
    paper_rows: tuple[tuple[str, str], ...] = ()
    status: str = "ok"
    build_command: str = ""
    path: str = ""

    @property
    def weights_path(self) -> Path:
        """Where the weights are expected (see the module docstring)."""
        if Path(self.weights_file).is_absolute():
            return Path(self.weights_file)
        if self.path and Path(self.path).parent != ZOO_DIR:
            beside = Path(self.path).parent / self.weights_file
            if beside.is_file():
                return beside
        root = os.environ.get("H2R_WEIGHTS")
        if root:
            return Path(root) / self.weights_file
        return h2r_home() / "weights" / self.weights_file


def load_card(path: str | Path) -> Card:
    """Parse one card file.

    Raises:
        ConfigError: unreadable TOML, unknown or missing fields.
    """
    path = Path(path)
    data = read_toml(path, what="card")
    known = set(Card.__dataclass_fields__) - {"path"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"card {path}: unknown fields {unknown}")
    required = ("name", "description", "architecture", "format", "weights_file", "source")
    missing = [k for k in required if k not in data]
    if missing:
        raise ConfigError(f"card {path}: missing fields {missing}")
    for key in ("mean", "std"):
        if key in data:
            try:
                data[key] = tuple(float(v) for v in data[key])
            except (TypeError, ValueError):
                raise ConfigError(f"card {path}: '{key}' must be a list of 3 numbers, got {data[key]!r}") from None
    data["paper_rows"] = tuple(tuple(r) for r in data.get("paper_rows", ()))
    _check_values(path, data)
    return Card(path=str(path), **data)


def _check_values(path: Path, data: dict[str, Any]) -> None:
    """One-line errors for card values the loader would trip over later."""
    from encoders.architectures import check_architecture
    from encoders.formats import check_format

    for key in ("name", "description", "architecture", "format", "weights_file", "source"):
        if not isinstance(data[key], str) or not data[key]:
            raise ConfigError(f"card {path}: '{key}' must be a non-empty string")
    if data.get("status", "ok") not in STATUSES:
        raise ConfigError(f"card {path}: status must be one of {STATUSES}")
    if data.get("status", "ok") != "ok":
        return  # a listed but unsupported encoder may name a format or network the harness lacks
    try:
        check_format(data["format"])
        check_architecture(data["architecture"])
    except ConfigError as err:
        raise ConfigError(f"card {path}: {err}") from None
    size = data.get("input_size", 224)
    if not isinstance(size, int) or isinstance(size, bool) or size < 1:
        raise ConfigError(f"card {path}: 'input_size' must be a positive integer, got {size!r}")
    if data.get("pooling", "cls") not in POOLINGS:
        raise ConfigError(f"card {path}: 'pooling' must be one of {', '.join(POOLINGS)}, got {data['pooling']!r}")
    for key in ("mean", "std"):
        if key in data and len(data[key]) != 3:
            raise ConfigError(f"card {path}: '{key}' must have 3 values (RGB), got {len(data[key])}")


@lru_cache(maxsize=1)
def zoo_cards() -> dict[str, Card]:
    """Every card under ``encoders/zoo/``, by name (the file name)."""
    return declarations_in(ZOO_DIR, load_card, lambda card: card.name, what="card")


def local_cards_dir() -> Path:
    """``$H2R_HOME/cards``: cards built on this machine."""
    return h2r_home() / "cards"


def local_cards() -> dict[str, Card]:
    """Every card under :func:`local_cards_dir` by name (read anew on every call: a command may build one)."""
    folder = local_cards_dir()
    return declarations_in(folder, load_card, lambda card: card.name, what="card") if folder.is_dir() else {}


def card_dirs() -> list[Path]:
    """The folders of ``$H2R_CARDS``; a missing one is a :class:`ConfigError`."""
    out = []
    for entry in os.environ.get(CARDS_ENV, "").split(os.pathsep):
        if entry:
            folder = Path(entry).expanduser()
            if not folder.is_dir():
                raise ConfigError(f"cards folder {folder} (${CARDS_ENV} / --cards) is not a folder")
            out.append(folder)
    return out


def _cards_of(obj: Any, where: str) -> list[Card]:
    """Cards from what an entry point gives: a :class:`Card`, a card file, a folder of cards, a callable
    returning any of these, or a list of them."""
    if callable(obj) and not isinstance(obj, Card):
        obj = obj()
    if isinstance(obj, Card):
        return [obj]
    if isinstance(obj, (str, Path)):
        path = Path(obj)
        if path.is_dir():
            return list(declarations_in(path, load_card, lambda card: card.name, what="card").values())
        if path.is_file():
            return [load_card(path)]
        raise ConfigError(f"encoder plugin {where}: {path} is neither a card file nor a folder of cards")
    if isinstance(obj, Iterable):
        return [c for item in obj for c in _cards_of(item, where)]
    raise ConfigError(f"encoder plugin {where}: gives {type(obj).__name__}, not cards (a Card, a card file or "
                      "folder, or a callable returning them)")


def plugin_cards() -> dict[str, tuple[Card, str]]:
    """Cards of installed packages: every ``h2r.encoders`` entry point, by name, with where it came from."""
    out: dict[str, tuple[Card, str]] = {}
    for entry in metadata.entry_points(group=PLUGIN_GROUP):
        where = f"'{entry.name}' ({entry.value})"
        try:
            obj = entry.load()
        except Exception as err:  # noqa: BLE001  (a broken plugin is named, not a traceback)
            raise ConfigError(f"encoder plugin {where} failed to load: {type(err).__name__}: {err}") from None
        for card in _cards_of(obj, where):
            out[card.name] = (card, f"plugin {where}")
    return out


def user_cards() -> dict[str, tuple[Card, str]]:
    """The cards outside the package, by name, each with where it came from: ``$H2R_HOME/cards``, the
    folders of ``$H2R_CARDS``, installed plugins (see the module docstring).

    Raises:
        ConfigError: two of them take one name.
    """
    found: dict[str, tuple[Card, str]] = {}

    def add(card: Card, origin: str) -> None:
        if card.name in found and found[card.name][0].path != card.path:
            first, where = found[card.name]
            raise ConfigError(f"encoder '{card.name}' is declared twice: {first.path or where} and "
                              f"{card.path or origin}; rename one")
        found[card.name] = (card, origin)

    for card in local_cards().values():
        add(card, str(local_cards_dir()))
    for folder in card_dirs():
        for card in declarations_in(folder, load_card, lambda c: c.name, what="card").values():
            add(card, str(folder))
    for card, origin in plugin_cards().values():
        add(card, origin)
    return found
