"""Wrappers for clients that cannot take the contract's nested observations as they are."""

from __future__ import annotations

import gymnasium as gym
from gymnasium import spaces

from h2r_base.errors import ConfigError


class FlatDictObservation(gym.ObservationWrapper):
    """One-level Dict observations for clients that reject nested Dicts (stable-baselines3).

    ``{"pixels": {"corner2": img}, "agent_pos": p}`` becomes ``{"pixels/corner2": img, "agent_pos": p}``.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise ConfigError("FlatDictObservation needs a Dict observation space (obs_mode='pixels')")
        flat: dict[str, spaces.Space] = {}
        for key, sub in space.spaces.items():
            if isinstance(sub, spaces.Dict):
                flat.update({f"{key}/{k}": s for k, s in sub.spaces.items()})
            else:
                flat[key] = sub
        self.observation_space = spaces.Dict(flat)

    def observation(self, observation):
        out = {}
        for key, value in observation.items():
            if isinstance(value, dict):
                out.update({f"{key}/{k}": v for k, v in value.items()})
            else:
                out[key] = value
        return out
