"""h2r_base: the infrastructure every h2r package shares, and nothing else.

* :mod:`h2r_base.errors` -- the exception root :class:`~h2r_base.errors.H2RError` and its subclasses,
  which the command line turns into one-line messages;
* :mod:`h2r_base.storage` -- ``$H2R_HOME`` and atomic writes (temp file + rename);
* :mod:`h2r_base.plugins` -- ``module:attribute`` references, entry-point plugins, declaration files;
* :mod:`h2r_base.progress` -- progress bars that stay quiet when output is not a terminal.

``h2r_envs``, ``encoders`` and ``h2r_eval`` all import it; it imports none of them.
"""

from h2r_base.errors import ConfigError, H2RError, InvalidActionError, UnknownNameError

__all__ = ["ConfigError", "H2RError", "InvalidActionError", "UnknownNameError"]
