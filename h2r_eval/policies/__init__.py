"""Policies trained on frozen features. ``POLICIES`` maps a CLI name to its module."""

from __future__ import annotations

from h2r_envs.errors import UnknownNameError

POLICIES = {"bc": "h2r_eval.policies.bc", "dp": "h2r_eval.policies.chunked", "act": "h2r_eval.policies.chunked"}


def check_policy(name: str) -> str:
    """Return ``name`` if it is a registered policy, else raise with the closest match."""
    if name not in POLICIES:
        raise UnknownNameError("policy", name, POLICIES)
    return name
