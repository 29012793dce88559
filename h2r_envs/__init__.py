"""h2r_envs: every task of the H2R paper as a Gymnasium env under the ``h2r/`` namespace.

``import h2r_envs`` registers the ids with string entry points; no simulator is imported until
``gymnasium.make`` builds an env.

    >>> import gymnasium as gym, h2r_envs
    >>> env = gym.make("h2r/CortexBench-Assembly-v0", cameras=("corner2",), image_size=224)
    >>> obs, info = env.reset(seed=0)   # obs["pixels"]["corner2"]: uint8 (224, 224, 3)
"""

from __future__ import annotations

import os

# Headless machines (the common case here) render through EGL; set before mujoco is imported.
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

from h2r_envs.errors import H2RError, InvalidActionError, UnknownNameError  # noqa: E402
from h2r_envs.specs import SPECS, TaskSpec, env_ids, get_spec, suite_specs, suites  # noqa: E402

__all__ = [
    "H2RError",
    "InvalidActionError",
    "UnknownNameError",
    "TaskSpec",
    "env_ids",
    "get_spec",
    "suite_specs",
    "suites",
]

for _spec in SPECS:
    if _spec.env_id not in gym.registry:
        gym.register(
            id=_spec.env_id,
            entry_point=_spec.entry_point,
            max_episode_steps=_spec.max_episode_steps,
            # check_env runs over every id in the tests; the passive checker would only repeat it.
            disable_env_checker=True,
            kwargs=dict(_spec.kwargs),
        )
