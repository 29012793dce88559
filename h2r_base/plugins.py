"""References to code by name (``"package.module:Attribute"``), entry-point plugins, and declaration files.

Registries keep references as strings so that registering a task or a policy imports nothing heavy;
the object is imported only when it is used.
"""

from __future__ import annotations

import importlib
import tomllib
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any, TypeVar

from h2r_base.errors import ConfigError

T = TypeVar("T")


def check_reference(reference: str, *, what: str) -> str:
    """Return ``reference`` if it has the ``module:attribute`` form, else raise :class:`ConfigError`."""
    module, sep, attribute = str(reference).partition(":")
    if not sep or not module or not attribute:
        raise ConfigError(f"{what} must be a 'module:attribute' string, got {reference!r}")
    return reference


def resolve(reference: str) -> Any:
    """Import ``module`` and return its ``attribute`` (dots allowed: ``module:Class.method``)."""
    module, _, attribute = check_reference(reference, what="reference").partition(":")
    obj: Any = importlib.import_module(module)
    for part in attribute.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"{reference}: module '{module}' has no attribute '{attribute}'") from None
    return obj


def load_entry_points(group: str) -> list[str]:
    """Import every entry point of ``group`` (installed plugins register themselves on import).

    Returns:
        The names of the entry points loaded.
    """
    loaded = []
    for entry in metadata.entry_points(group=group):
        entry.load()
        loaded.append(entry.name)
    return loaded


def read_toml(path: Path, *, what: str) -> dict[str, Any]:
    """A TOML file as a dict; unreadable or malformed is a :class:`ConfigError` naming ``what``."""
    try:
        return tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{what} {path}: {err}") from None


def declarations_in(folder: Path, load: Callable[[Path], T], name_of: Callable[[T], str], *,
                    what: str) -> dict[str, T]:
    """One declaration per ``*.toml`` file of ``folder``, by name; each name must be its file's stem."""
    found = {}
    for path in sorted(Path(folder).glob("*.toml")):
        item = load(path)
        if name_of(item) != path.stem:
            raise ConfigError(f"{what} {path}: '{name_of(item)}' must match the file name")
        found[path.stem] = item
    return found
