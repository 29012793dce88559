"""Measured expert success, as ``h2r-eval envs`` prints it."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from h2r_base.progress import progress_bar
from h2r_envs import experts


def measure_expert(env_id: str, episodes: int = 20, *, progress: bool = True, env_options: dict | None = None) -> dict:
    """Run the task's expert on seeds ``0 .. episodes-1`` in state mode (no rendering), with ``env_options``.

    Returns:
        ``{"successes", "episodes", "rate", "mean_length", "ms_per_step", "s_per_episode"}``.
    """
    env = gym.make(env_id, obs_mode="state", **(env_options or {}))
    expert = experts.make(env_id)
    lengths, wins, t0 = [], 0, time.perf_counter()
    try:
        for seed in progress_bar(range(episodes), desc=f"expert {env_id}", unit="ep", enabled=progress):
            steps = list(experts.run_expert(env, expert, seed))
            wins += bool(steps[-1].info["is_success"])
            lengths.append(len(steps))
    finally:
        env.close()
    elapsed = time.perf_counter() - t0
    return {"successes": wins, "episodes": episodes, "rate": wins / episodes,
            "mean_length": float(np.mean(lengths)), "ms_per_step": 1e3 * elapsed / max(sum(lengths), 1),
            "s_per_episode": elapsed / episodes}
