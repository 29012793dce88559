"""h2r_envs: every task of the H2R paper as a Gymnasium env under the ``h2r/`` namespace.

``import h2r_envs`` registers the ids with string entry points; no simulator is imported until
``gymnasium.make`` builds an env. Each suite folder's ``tasks.py`` declares its tasks
(:func:`h2r_envs.specs.register_task`); installed packages add suites through the ``h2r.suites``
entry-point group.

    >>> import gymnasium as gym, h2r_envs
    >>> env = gym.make("h2r/CortexBench-Assembly-v0", cameras=("corner2",), image_size=224)
    >>> obs, info = env.reset(seed=0)   # obs["pixels"]["corner2"]: uint8 (224, 224, 3)
"""

from __future__ import annotations

import importlib
import os
import pkgutil
from pathlib import Path

# Headless machines (the common case here) render through EGL; set before mujoco is imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from h2r_base.errors import H2RError, InvalidActionError, UnknownNameError
from h2r_base.plugins import load_entry_points
from h2r_envs.specs import (
    EpisodeMetric,
    TaskSpec,
    all_specs,
    env_ids,
    get_spec,
    register_task,
    suite_specs,
    suites,
)

__all__ = [
    "EpisodeMetric",
    "H2RError",
    "InvalidActionError",
    "TaskSpec",
    "UnknownNameError",
    "all_specs",
    "env_ids",
    "get_spec",
    "register_task",
    "suite_specs",
    "suites",
]

SUITE_PLUGIN_GROUP = "h2r.suites"


def _discover_suites() -> None:
    """Import ``h2r_envs.<suite>.tasks`` for every suite folder, then the installed suite plugins."""
    for module in pkgutil.iter_modules(__path__):
        if module.ispkg and (Path(__path__[0]) / module.name / "tasks.py").is_file():
            importlib.import_module(f"{__name__}.{module.name}.tasks")
    load_entry_points(SUITE_PLUGIN_GROUP)


_discover_suites()
