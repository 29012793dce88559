"""The project's errors, importable from ``h2r_envs`` as before (they live in :mod:`h2r_base.errors`)."""

from h2r_base.errors import ConfigError, H2RError, InvalidActionError, UnknownNameError

__all__ = ["ConfigError", "H2RError", "InvalidActionError", "UnknownNameError"]
