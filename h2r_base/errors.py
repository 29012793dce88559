"""The exception hierarchy of every h2r package: one root, :class:`H2RError`, that the CLI turns into one line."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class H2RError(Exception):
    """Root of every error this project raises on purpose."""


class UnknownNameError(H2RError):
    """A name (env id, encoder, policy, suite, preset, ...) that is not registered."""

    def __init__(self, kind: str, name: object, choices: Iterable[str]):
        self.kind, self.name, self.choices = kind, name, sorted(choices)
        close = difflib.get_close_matches(name, self.choices, n=1, cutoff=0.4) if isinstance(name, str) else []
        hint = f"; did you mean '{close[0]}'?" if close else ""
        shown = f"'{name}'" if isinstance(name, str) else f"{name!r} (not a name)"
        super().__init__(f"unknown {kind} {shown}{hint} (valid: {', '.join(self.choices)})")


class InvalidActionError(H2RError, ValueError):
    """An action of the wrong shape or with non-finite entries."""


class ConfigError(H2RError, ValueError):
    """An option value that cannot be used (bad range, wrong type, missing file)."""
