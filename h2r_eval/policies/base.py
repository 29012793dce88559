"""The policy seam: what a policy is to the harness, and the card saved beside every trained one.

A policy is one :class:`PolicySpec` registration: a name, a typed config dataclass holding its
defaults once (:class:`PolicyConfig`), a ``train`` function that returns an :class:`Actor`, and a
``load`` function that reads a saved actor back. The pipeline and the evaluation runner talk to
these objects only; they never branch on a policy's name.

The inputs an actor reads are one of :data:`INPUT_KINDS`, named by its config's ``reads``:

* ``features`` -- pooled encoder outputs, cameras concatenated: float32 ``(B, C*D)``;
* ``tokens`` -- spatial tokens per camera: ``{camera: float32 (B, N, D)}``;
* ``pixels`` -- frames per camera: ``{camera: uint8 (B, S, S, 3)}`` (the encoder trains inside).
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import ConfigError
from h2r_base.storage import atomic_write_json

INPUT_KINDS = ("features", "tokens", "pixels")
CARD_FILE = "h2r_policy.json"
CARD_FORMAT = 2


def _type_problem(value: Any, hint: Any) -> str | None:
    """Why ``value`` does not fit the field type ``hint`` (int, float, bool, str, ``tuple[X, ...]``,
    ``X | None``; other types are not checked), or ``None``. Floats must be finite; an int field takes
    no float (``1.5``, ``1e9``) and no bool."""
    if hint is Any:
        return None
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        problems = [_type_problem(value, a) for a in args if a is not type(None)]
        return None if any(p is None for p in problems) else problems[0]
    if hint is bool:
        return None if isinstance(value, bool) else "must be true or false"
    if hint is int:
        return None if isinstance(value, int) and not isinstance(value, bool) else "must be a whole number"
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "must be a number"
        return None if math.isfinite(value) else "must be a finite number"
    if hint is str:
        return None if isinstance(value, str) else "must be a string"
    if typing.get_origin(hint) is tuple:
        if not isinstance(value, tuple):
            return "must be a list, e.g. [256, 256]"
        inner = args[0] if args else Any
        return next((f"item {i}: {p}" for i, p in ((i, _type_problem(v, inner)) for i, v in enumerate(value)) if p),
                    None)
    return None


@dataclass(frozen=True)
class PolicyConfig:
    """Base of every policy's settings: a frozen dataclass, a docstring under each field.

    Subclasses add their fields with defaults; presets and the command line override them by name
    (:meth:`with_options`). Every field is recorded in the result file and the saved card.
    """

    @property
    def reads(self) -> str:
        """What the actor reads: one of :data:`INPUT_KINDS`."""
        return "features"

    def validate(self) -> PolicyConfig:
        """Raise :class:`ConfigError` on a setting that cannot be used; returns ``self``."""
        return self

    def epochs_for(self, n_samples: int) -> int | None:
        """The epochs it trains on ``n_samples`` demo samples (``None``: a policy without epochs)."""
        epochs = getattr(self, "epochs", None)
        return epochs if isinstance(epochs, int) else None

    @classmethod
    def option_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    def with_options(self, options: Mapping[str, Any], *, policy: str, strict: bool = True) -> PolicyConfig:
        """A copy with ``options`` applied by field name.

        Args:
            options: ``{field: value}``; lists become tuples.
            policy: The policy's name, for the error message.
            strict: Unknown names are an error; with ``False`` they are skipped (presets' ``*`` entries
                apply to whichever policies have the field).
        """
        known = set(self.option_names())
        unknown = sorted(set(options) - known)
        if unknown and strict:
            raise ConfigError(f"policy '{policy}' has no option {', '.join(map(repr, unknown))} "
                              f"(its options: {', '.join(self.option_names())})")
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in options.items() if k in known}
        hints = typing.get_type_hints(type(self))
        for k, v in values.items():
            problem = _type_problem(v, hints.get(k, Any))
            if problem:
                raise ConfigError(f"policy '{policy}' option {k}={v!r}: {problem}")
        return dataclasses.replace(self, **values)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


class Actor(ABC):
    """A trained policy stepping a lockstep batch of ``n`` envs.

    Attributes:
        reads: One of :data:`INPUT_KINDS`: what :meth:`act` receives as ``obs``.
        losses: Mean training loss of every epoch (empty for a loaded actor).
        gradient_steps: Optimiser steps its training took (``None``: not counted, or loaded).
    """

    reads: str = "features"
    losses: list[float]
    gradient_steps: int | None = None

    @abstractmethod
    def reset(self, n: int) -> None:
        """Start ``n`` new episodes (slots ``0 .. n-1``)."""

    @abstractmethod
    def act(self, slots: Sequence[int], obs: Any, agent_pos: np.ndarray) -> np.ndarray:
        """Actions ``(len(slots), A)`` for the envs ``slots``.

        Args:
            slots: The envs still running, in order.
            obs: This step's inputs for those envs (see :data:`INPUT_KINDS`), or ``None`` on a step
                for which :meth:`needs_observation` returned false.
            agent_pos: Proprioception ``(len(slots), n)``.
        """

    def needs_observation(self) -> bool:
        """Whether the coming step's observation is read (the runner renders and encodes only then)."""
        return True

    def can_restart(self) -> bool:
        """Whether :meth:`restart` may be called before the coming step (default: never).

        An actor that can start a new episode in one slot while the others go on lets the runner
        refill a finished env with the next evaluation seed at once instead of waiting for the
        slowest episode of the batch.
        """
        return False

    def restart(self, slots: Sequence[int]) -> None:
        """Start new episodes in ``slots`` (finished ones) while the other slots go on; the coming
        :meth:`act` gets their first observations. Only called when :meth:`can_restart` is true."""
        raise NotImplementedError(f"{type(self).__name__} cannot restart single slots")

    def seed_episodes(self, slots: Sequence[int], seeds: Sequence[int]) -> None:
        """The evaluation seeds of the episodes starting in ``slots`` (called after :meth:`reset` and
        before :meth:`restart`). A policy that samples draws each episode's randomness from a generator
        seeded by that episode's seed, so that an episode's outcome does not depend on which other
        episodes share its batch. Default: nothing to seed (a deterministic policy)."""

    @abstractmethod
    def save(self, path: str | Path) -> Path:
        """Write the actor to the folder ``path`` (its weights and a :data:`CARD_FILE`)."""


@dataclass(frozen=True)
class TrainContext:
    """What a policy's ``train`` may use beside the episodes."""

    encoder: Any = None
    """The encoder that produced the inputs (fine-tuning trains a copy of its network)."""
    cameras: tuple[str, ...] = ()
    """The cameras of the inputs, in order."""
    progress: bool = True
    """Show a progress bar."""
    desc: str = "train"
    """The progress bar's label."""
    checkpoint_every: int | None = None
    """Every this many epochs (but the last), hand a snapshot to ``on_checkpoint`` (max over training)."""
    on_checkpoint: Callable[[Actor, int], None] | None = None
    """Called with an actor of the policy as it is after that epoch, and the epoch."""
    device: str = "cpu"
    """Where the policy trains (``cpu`` or ``cuda``, resolved); a policy's own ``device`` setting, when not
    ``auto``, wins."""


@dataclass(frozen=True)
class PolicySpec:
    """One registered policy.

    Attributes:
        name: The command-line name (``bc``).
        config: Its config dataclass; ``config()`` gives the defaults.
        train: ``train(episodes, config, seed, context) -> Actor``. Each episode is a dict with
            ``agent_pos`` ``(T, n)``, ``actions`` ``(T, A)`` and the inputs ``config.reads`` names
            (``features`` ``(T, C*D)``, ``tokens`` ``{camera: (T, N, D)}`` or ``pixels``
            ``{camera: uint8 (T, S, S, 3)}``).
        load: ``load(path, card, encoder) -> Actor`` for a folder :meth:`Actor.save` wrote.
        summary: One line for listings.
        family: ``per-step`` or ``chunked`` (:data:`h2r_envs.specs.POLICY_FAMILIES`): which of a task's
            training budgets it takes (``TaskSpec.preset_overrides``).
    """

    name: str
    config: type[PolicyConfig]
    train: Callable[[list[dict], Any, int, TrainContext], Actor]  # Any: each policy's own config class
    load: Callable[[Path, dict, Any], Actor]
    summary: str = ""
    family: str = "per-step"

    def make_config(self, *layers: tuple[Mapping[str, Any], bool]) -> PolicyConfig:
        """The defaults with each ``(options, strict)`` layer applied in order, validated."""
        config = self.config()
        for options, strict in layers:
            config = config.with_options(options, policy=self.name, strict=strict)
        return config.validate()


def write_card(path: Path, policy: str, config: PolicyConfig, **extra: Any) -> Path:
    """Write ``path/h2r_policy.json``: the policy's name, its config, and ``extra`` (JSON-able)."""
    atomic_write_json(Path(path) / CARD_FILE, {"format": CARD_FORMAT, "policy": policy, "config": config.as_dict(),
                                                **extra})
    return Path(path)


def read_card(path: str | Path) -> dict[str, Any]:
    """The card of a saved policy folder.

    Raises:
        ConfigError: no card, or a card format this version cannot read.
    """
    card_path = Path(path) / CARD_FILE
    if not card_path.is_file():
        raise ConfigError(f"{path} holds no saved h2r policy ({CARD_FILE} missing)")
    card = json.loads(card_path.read_text())
    if card.get("format") != CARD_FORMAT:
        raise ConfigError(f"{card_path}: unsupported policy card format {card.get('format')!r} "
                          f"(this version reads format {CARD_FORMAT}; retrain the policy)")
    return card
