"""The expert interface."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import gymnasium as gym
import numpy as np


class Expert(ABC):
    """A scripted policy ``(obs, info) -> action`` that may read the bound env's privileged state."""

    #: Bumped whenever the expert's behaviour changes, so cached demos are not reused across versions.
    version: str = "1"

    def reset(self, env: gym.Env) -> None:
        """Bind to ``env`` for the episode that its last ``reset`` started."""
        self.env = env.unwrapped

    @abstractmethod
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """The next action, float32 in ``[-1, 1]``."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        return self.act(obs, info)
