"""Policies trained on encoder outputs, behind one registry.

Every module of this package that declares a policy calls :func:`register_policy` with a
:class:`~h2r_eval.policies.base.PolicySpec` (``bc``, ``dp``, ``act``); installed packages add
policies through the ``h2r.policies`` entry-point group. Modules are imported on the first lookup,
and heavy dependencies (lerobot) only when a policy trains or loads.

    >>> from h2r_eval import policies
    >>> spec = policies.get_policy("bc")
    >>> actor = spec.train(episodes, spec.make_config(), 0, TrainContext())
    >>> policies.load_actor(actor.save("out/bc"))   # the same actions under one seed
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_base.plugins import load_entry_points
from h2r_envs.specs import POLICY_FAMILIES
from h2r_eval.policies.base import Actor, PolicyConfig, PolicySpec, TrainContext, read_card

__all__ = ["Actor", "PolicyConfig", "PolicySpec", "TrainContext", "get_policy", "load_actor", "policy_names",
           "register_policy", "unregister_policy"]

PLUGIN_GROUP = "h2r.policies"
_REGISTRY: dict[str, PolicySpec] = {}
_discovered = False


def register_policy(spec: PolicySpec) -> PolicySpec:
    """Add ``spec`` to the registry (an existing name with another spec is an error)."""
    known = _REGISTRY.get(spec.name)
    if known is not None and known != spec:
        raise ConfigError(f"policy '{spec.name}' is already registered")
    if not isinstance(spec.config(), PolicyConfig):
        raise ConfigError(f"policy '{spec.name}': config must be a PolicyConfig dataclass")
    if spec.family not in POLICY_FAMILIES:
        raise ConfigError(f"policy '{spec.name}': family must be one of {', '.join(POLICY_FAMILIES)}, got '{spec.family}'")
    _REGISTRY[spec.name] = spec
    return spec


def builtin_family(family: str) -> list[str]:
    """The policies of this package (not plugins) in ``family``: whose settings a task's budget for
    that family fills in the recorded preset (so a plugin never changes another policy's run id)."""
    _discover()
    return sorted(name for name, spec in _REGISTRY.items()
                  if spec.family == family and getattr(spec.train, "__module__", "").startswith(f"{__name__}."))


def unregister_policy(name: str) -> None:
    """Remove a policy (tests that add toy policies use it)."""
    _REGISTRY.pop(name, None)


def _discover() -> None:
    global _discovered
    if _discovered:
        return
    _discovered = True
    for module in pkgutil.iter_modules(__path__):
        if not module.name.startswith("_"):
            importlib.import_module(f"{__name__}.{module.name}")
    load_entry_points(PLUGIN_GROUP)


def policy_names() -> list[str]:
    """Every registered policy name."""
    _discover()
    return sorted(_REGISTRY)


def get_policy(name: str) -> PolicySpec:
    """The registered policy ``name``; raises :class:`UnknownNameError` with the closest match."""
    _discover()
    if name not in _REGISTRY:
        raise UnknownNameError("policy", name, _REGISTRY)
    return _REGISTRY[name]


def load_actor(path: str | Path, encoder=None) -> Actor:
    """Load an actor saved by ``Actor.save``; its card names the policy.

    ``encoder`` is needed only by policies that carry the encoder's network (fine-tuned ones); they
    rebuild it from the card when it is not given.
    """
    card = read_card(path)
    return get_policy(card["policy"]).load(Path(path), card, encoder)
