"""Measured expert success, as ``h2r-eval envs`` (and ``h2r-eval validate``) print it."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from h2r_base.progress import progress_bar
from h2r_envs import experts


def measure_expert(env_id: str, episodes: int = 20, *, seeds: list[int] | None = None, progress: bool = True,
                   env_options: dict | None = None, max_episode_steps: int | None = None) -> dict:
    """Run the task's expert on ``seeds`` (default ``0 .. episodes-1``) in state mode (no rendering),
    under the env's episode limit or ``max_episode_steps``.

    Returns:
        ``{"successes", "episodes", "rate", "mean_length", "ms_per_step", "s_per_episode"}``, and
        ``"score"`` for a task with a declared metric: its mean over episodes (PushT's score).
    """
    limit = {"max_episode_steps": max_episode_steps} if max_episode_steps is not None else {}
    env = gym.make(env_id, obs_mode="state", **(env_options or {}), **limit)
    spec = env.unwrapped.task_spec
    metric = spec.metrics[0] if spec.metrics else None
    expert = experts.make(env_id)
    seeds = list(range(episodes)) if seeds is None else list(seeds)
    lengths, scores, wins, t0 = [], [], 0, time.perf_counter()
    try:
        for seed in progress_bar(seeds, desc=f"expert {env_id}", unit="ep", enabled=progress):
            steps = list(experts.run_expert(env, expert, seed))
            wins += bool(steps[-1].info["is_success"])
            lengths.append(len(steps))
            if metric is not None:
                value = None
                for step in steps:
                    value = metric.update(value, float(step.info[metric.info_key]))
                scores.append(value)
    finally:
        env.close()
    elapsed = time.perf_counter() - t0
    n = len(seeds)
    out = {"successes": wins, "episodes": n, "rate": wins / n, "mean_length": float(np.mean(lengths)),
           "ms_per_step": 1e3 * elapsed / max(sum(lengths), 1), "s_per_episode": elapsed / n}
    if metric is not None:
        out["score"] = float(np.mean(scores))
    return out
