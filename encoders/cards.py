"""Encoder cards: one small TOML file per encoder under ``encoders/zoo/``.

A card names the network (``architecture`` + ``arch_kwargs``), the checkpoint ``format`` (see
:mod:`encoders.formats`), preprocessing (``input_size``, optional ``resize`` before a centre crop,
``mean``/``std``), ``pooling`` (``cls`` or ``mean`` for ViTs, ``avg`` for ResNets), where the weights
come from (``source``, ``sha256`` when the publisher lists one) and which rows of the H2R paper's
tables the encoder fills (``paper_rows = [[table id, row label], ...]``, the ids and labels of the
paper's tables data).

Weights live at ``$H2R_HOME/weights/<weights_file>`` (an absolute ``weights_file`` is used as it is);
``$H2R_WEIGHTS`` points elsewhere. Cards the harness builds on this machine (the distilled positive
controls) go to ``$H2R_HOME/cards/``, which the registry reads beside the zoo (:func:`local_cards`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from encoders.base import IMAGENET_MEAN, IMAGENET_STD
from h2r_base.errors import ConfigError
from h2r_base.plugins import declarations_in, read_toml
from h2r_base.storage import h2r_home

ZOO_DIR = Path(__file__).parent / "zoo"
STATUSES = ("ok", "unsupported")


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
        """Where the weights are expected."""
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
            data[key] = tuple(float(v) for v in data[key])
    data["paper_rows"] = tuple(tuple(r) for r in data.get("paper_rows", ()))
    if data.get("status", "ok") not in STATUSES:
        raise ConfigError(f"card {path}: status must be one of {STATUSES}")
    return Card(path=str(path), **data)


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
