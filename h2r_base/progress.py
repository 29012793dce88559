"""Progress bars that stay quiet when nobody watches: off when asked, and off when stderr is not a terminal.

A log file of a long run should not grow by a carriage-return update per step; ``tqdm`` writes
them whenever it is enabled, so a bar is shown only on an interactive terminal.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

from tqdm.auto import tqdm


def progress_bar(iterable: Iterable | None = None, *, enabled: bool = True, **kwargs: Any) -> tqdm:
    """``tqdm(iterable, **kwargs)``, disabled unless ``enabled`` and stderr is a terminal.

    ``leave`` defaults to ``False`` (finished bars disappear); every other keyword is tqdm's.
    """
    kwargs.setdefault("leave", False)
    return tqdm(iterable, disable=not (enabled and sys.stderr.isatty()), **kwargs)
