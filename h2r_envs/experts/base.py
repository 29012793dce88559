"""The expert interface and the one loop that runs an expert through an env."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from h2r_envs.specs import TaskSpec


class Expert(ABC):
    """A scripted policy ``(obs, info) -> action`` that may read the bound env's privileged state.

    Args:
        spec: The task it solves (its ``params`` carry what the expert needs to know about it).
    """

    #: Bumped whenever the expert's behaviour changes, so cached demos are not reused across versions.
    version: str = "1"

    def __init__(self, spec: TaskSpec):
        self.spec = spec

    def reset(self, env: gym.Env) -> None:
        """Bind to ``env`` for the episode that its last ``reset`` started."""
        self.env = env.unwrapped

    @abstractmethod
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """The next action, float32 in ``[-1, 1]``."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        return self.act(obs, info)


@dataclass
class ExpertStep:
    """One step of an expert episode."""

    obs: Any
    """The observation the action was chosen from."""
    state: np.ndarray
    """The privileged state at that observation, float32 ``(d,)``."""
    action: np.ndarray
    """The expert's action, float32 ``(a,)``."""
    reward: float
    """The reward of the step."""
    info: dict[str, Any]
    """The ``info`` after the action."""


def run_expert(env: gym.Env, expert: Expert, seed: int) -> Iterator[ExpertStep]:
    """Run ``expert`` on ``env`` from ``reset(seed=seed)`` until success, termination or truncation.

    The expert acts only through ``env.step``. Yields one :class:`ExpertStep` per step.
    """
    obs, info = env.reset(seed=seed)
    expert.reset(env)
    base = env.unwrapped
    while True:
        state = base.privileged_state()
        action = np.asarray(expert(obs, info), np.float32)
        next_obs, reward, terminated, truncated, info = env.step(action)
        yield ExpertStep(obs, state, action, float(reward), info)
        obs = next_obs
        if info["is_success"] or terminated or truncated:
            return
