"""Can this machine train an Adroit state expert? SAC on the privileged state, with its learning curve.

Issue 33's optional point: an Adroit task (``AdroitHandPen-v1``, ``AdroitHandRelocate-v1`` of
gymnasium-robotics) enters the suite only with a demo source, and the only demo source that needs no
teleoperated data is an expert trained by reinforcement learning on the env's own state. This script
measures whether a CPU budget trains one: stable-baselines3's SAC (its defaults: two 256-unit layers,
batch 256, one gradient step per env step) on the env's dense reward, evaluated every ``--every``
env steps on ``--episodes`` fixed seeds (``100000 + i``, the harness's evaluation seeds) with the
deterministic action. An episode succeeds by the DAPG rule the Adroit tasks were published with:
the env's per-step ``success`` on more than 20 steps (Pen) or 25 steps (Relocate) of the episode.

Each line of the curve: env steps, wall seconds of training so far and of the whole run (evaluations
included), mean episode return, successes out of the episodes. The first line (0 steps) is the untrained policy. ``docs/tasks/adroit.md``
records what it measured.

    python scripts/adroit_expert_curve.py --env AdroitHandPen-v1 --minutes 20 [--every 10000]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

#: More than this many successful steps make an episode a success (DAPG's ``evaluate_success``).
SUCCESS_STEPS = {"AdroitHandPen-v1": 20, "AdroitHandRelocate-v1": 25, "AdroitHandDoor-v1": 25,
                 "AdroitHandHammer-v1": 25}


def evaluate(model, env_id: str, episodes: int) -> tuple[float, int]:
    """Mean return and successes of the deterministic policy on seeds ``100000 + i``."""
    import gymnasium as gym

    env = gym.make(env_id)
    returns, successes = [], 0
    for i in range(episodes):
        obs, _ = env.reset(seed=100000 + i)
        env.action_space.seed(100000 + i)
        total, good, done = 0.0, 0, False
        while not done:
            action = env.action_space.sample() if model is None else model.predict(obs, deterministic=True)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            good += bool(info.get("success", False))
            done = terminated or truncated
        returns.append(total)
        successes += good > SUCCESS_STEPS[env_id]
    env.close()
    return float(np.mean(returns)), successes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="AdroitHandPen-v1", choices=sorted(SUCCESS_STEPS))
    parser.add_argument("--minutes", type=float, default=20.0, help="training wall budget")
    parser.add_argument("--every", type=int, default=10_000, help="env steps between evaluations")
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes (seeds 100000 + i)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.minutes <= 0 or args.every <= 0 or args.episodes <= 0:
        print("adroit_expert_curve: --minutes, --every and --episodes must be positive", file=sys.stderr)
        return 2
    threads = int(os.environ.get("TORCH_THREADS", "2"))
    import gymnasium as gym
    import gymnasium_robotics
    import torch
    from stable_baselines3 import SAC

    gym.register_envs(gymnasium_robotics)
    torch.set_num_threads(threads)
    model = SAC("MlpPolicy", gym.make(args.env), seed=args.seed, device="cpu", verbose=0)
    ret, ok = evaluate(None, args.env, args.episodes)
    print(f"{args.env}: random actions: return {ret:.1f}, success {ok}/{args.episodes}", flush=True)
    print("env steps | train wall s | wall s | mean return | success", flush=True)
    trained, start = 0.0, time.perf_counter()
    while trained < args.minutes * 60:
        tick = time.perf_counter()
        model.learn(total_timesteps=args.every, reset_num_timesteps=False)
        trained += time.perf_counter() - tick
        ret, ok = evaluate(model, args.env, args.episodes)
        print(f"{model.num_timesteps} | {trained:.0f} | {time.perf_counter() - start:.0f} | {ret:.1f} | "
              f"{ok}/{args.episodes}", flush=True)
    print(f"total wall {time.perf_counter() - start:.0f} s ({threads} torch threads)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
