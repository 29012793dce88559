"""Measured expert success, as ``h2r-eval envs`` prints it."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm


def measure_expert(env_id: str, episodes: int = 20, *, progress: bool = True) -> dict:
    """Run the task's expert on seeds ``0 .. episodes-1`` in state mode (no rendering).

    Returns:
        ``{"successes", "episodes", "rate", "mean_length", "ms_per_step", "s_per_episode"}``.
    """
    from h2r_envs import experts

    env = gym.make(env_id, obs_mode="state")
    expert = experts.make(env_id)
    lengths, wins, steps, t0 = [], 0, 0, time.perf_counter()
    try:
        for seed in tqdm(range(episodes), desc=f"expert {env_id}", unit="ep", disable=not progress, leave=False):
            obs, info = env.reset(seed=seed)
            expert.reset(env)
            length = 0
            while True:
                obs, _, term, trunc, info = env.step(expert(obs, info))
                length += 1
                if info["is_success"] or term or trunc:
                    break
            wins += bool(info["is_success"])
            lengths.append(length)
            steps += length
    finally:
        env.close()
    elapsed = time.perf_counter() - t0
    return {"successes": wins, "episodes": episodes, "rate": wins / episodes,
            "mean_length": float(np.mean(lengths)), "ms_per_step": 1e3 * elapsed / max(steps, 1),
            "s_per_episode": elapsed / episodes}
