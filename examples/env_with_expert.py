"""The env API with an expert: one seeded episode of a task, driven by its offline expert.

    python examples/env_with_expert.py [--env h2r/CortexBench-ButtonPress-v0] [--seed 0]
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import h2r_envs  # noqa: F401  (registers the h2r/ ids)
from h2r_envs import experts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="h2r/CortexBench-ButtonPress-v0")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    env = gym.make(args.env, image_size=64)  # pixels from the task's default cameras, 64x64
    expert = experts.make(args.env)
    obs, info = env.reset(seed=args.seed)
    expert.reset(env)
    print(f"{args.env}: '{info['task']}'; cameras {sorted(obs['pixels'])}, agent_pos {obs['agent_pos'].shape}")
    for step in range(1, env.spec.max_episode_steps + 1):
        obs, _reward, terminated, truncated, info = env.step(expert(obs, info))
        if info["is_success"] or terminated or truncated:
            break
    reached = [name for name, done in info["subgoals"].items() if done]
    print(f"seed {args.seed}: success {info['is_success']} after {step} steps; subgoals reached {reached}")
    env.close()


if __name__ == "__main__":
    main()
