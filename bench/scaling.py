"""Evaluation throughput with the envs in worker processes against the envs in this process.

The same evaluation -- one policy (actions read off random-vit-tiny's features of the frame), the same
evaluation seeds, the same lockstep envs (``--envs``), frames rendered and encoded every step -- is
run by :func:`h2r_eval.rollout.evaluate` with ``workers=1`` (the peer: every env stepped and
rendered here) and ``workers=--workers`` (ours: the envs in spawned worker processes, the encoder and
the policy here), alternately, ``--repeats`` times each, per suite (CortexBench ButtonPress at
112 px, Robomimic Lift at 84 px with the encoder at 112: ``quick``'s sizes). Prints episodes/hour
(median) and the ratio; both runs' episodes must be identical. Target on this 2-core machine: 1.7x
with 2 workers.

    python bench/scaling.py [--workers 2] [--envs 12] [--episodes 12] [--steps 60] [--repeats 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("MUJOCO_GL", "egl")

SUITES = {  # env id, camera, frame size, action dim
    "cortexbench": ("h2r/CortexBench-ButtonPress-v0", "corner2", 112, 4),
    "robomimic": ("h2r/Robomimic-Lift-v0", "agentview", 84, 7),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--envs", type=int, default=12)
    ap.add_argument("--episodes", type=int, default=12)
    ap.add_argument("--steps", type=int, default=60, help="episode limit")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--suites", default=",".join(SUITES))
    args = ap.parse_args()

    import torch

    import encoders
    from h2r_eval.policies.base import Actor
    from h2r_eval.rollout import EvalSettings, eval_seeds, evaluate

    torch.set_num_threads(min(2, os.cpu_count() or 1))
    enc = encoders.make("random-vit-tiny", input_size=112)

    class FromFeatures(Actor):  # actions read off the encoded frames, so every step is rendered and encoded
        reads, name = "features", "from-features"

        def __init__(self, action_dim):
            self.action_dim = action_dim

        def reset(self, n):
            pass

        def act(self, slots, x, agent_pos):
            return np.tanh(4 * x[:, : self.action_dim])

        def save(self, path):
            raise NotImplementedError

    print(f"{args.episodes} episodes of at most {args.steps} steps, {args.envs} lockstep envs, every step rendered "
          f"and encoded; torch threads {torch.get_num_threads()}, {os.cpu_count()} CPUs")
    for suite in args.suites.split(","):
        env_id, camera, size, action_dim = SUITES[suite]
        times = {1: [], args.workers: []}
        episodes = {}
        for r in range(args.repeats):
            for workers in ((1, args.workers) if r % 2 == 0 else (args.workers, 1)):
                settings = EvalSettings(cameras=(camera,), image_size=size, max_episode_steps=args.steps,
                                        n_envs=args.envs, lazy=False, workers=workers)
                t0 = time.perf_counter()
                result = evaluate(env_id, enc, FromFeatures(action_dim), eval_seeds(args.episodes), settings, progress=False)
                times[workers].append(time.perf_counter() - t0)
                episodes.setdefault(workers, result.episodes)
                t = result.timings
                print(f"  {suite} workers={workers}: {times[workers][-1]:.1f} s (sim {t.sim:.1f}, render {t.render:.1f}, "
                      f"encode {t.encode:.1f}, policy {t.policy:.1f})", flush=True)
        outcome = lambda eps: [(e["success"], e["length"], round(e["return"], 9)) for e in eps]  # noqa: E731
        assert outcome(episodes[1]) == outcome(episodes[args.workers]), "the episodes must not depend on the workers"
        peer, ours = statistics.median(times[1]), statistics.median(times[args.workers])
        print(f"{suite}: {args.workers} workers {3600 * args.episodes / ours:.0f} episodes/h, 1 worker "
              f"{3600 * args.episodes / peer:.0f} episodes/h: ratio {peer / ours:.2f}x (target 1.7x); episodes identical")


if __name__ == "__main__":
    main()
