"""Importing demonstrations recorded elsewhere into the demo store, one module per file format.

Each module of this package names its ``FORMAT`` and implements
``import_file(path, env_id, *, cameras=None, image_size=None, store=None, n=None, progress=True)
-> (DemoSet, [report, ...])`` (the first ``n`` demos; those imported before are kept) and
``describe(path, env_id) -> {"format", "sha256", "demos"}`` (checks the file against the task without
importing; what ``h2r-eval --demos FORMAT:PATH`` records). A task accepts a format when its spec lists
it in ``datasets``. Adding a format is one new module here.
"""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

from h2r_base.errors import UnknownNameError


def _modules() -> dict[str, ModuleType]:
    found = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        found[module.FORMAT] = module
    return found


def formats() -> list[str]:
    """Every importable file format."""
    return sorted(_modules())


def importer(fmt: str) -> ModuleType:
    """The module that imports files of format ``fmt``; raises :class:`UnknownNameError` otherwise."""
    modules = _modules()
    if fmt not in modules:
        raise UnknownNameError("import format", fmt, modules)
    return modules[fmt]
