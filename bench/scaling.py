"""Evaluation throughput with the envs in worker processes against the envs in this process.

The same evaluation -- one policy (actions read off random-vit-tiny's features of the frame), the same
evaluation seeds, the same lockstep envs (``--envs``), frames rendered and encoded every step -- is
run by :func:`h2r_eval.rollout.evaluate` with ``workers=1`` (the peer: every env stepped and
rendered here) and ``workers=--workers`` (ours: the envs in spawned worker processes, the encoder and
the policy here), alternately, ``--repeats`` times each, per suite (CortexBench ButtonPress at
112 px, Robomimic Lift at 84 px with the encoder at 112: ``quick``'s sizes). Prints episodes/hour
(median) and the ratio; both runs' episodes must be identical. Target on this 2-core machine: 1.7x
with 2 workers. Also prints the bound the machine sets: the one-process run's CPU time over its wall
time is the number of cores it already keeps busy (rendering and torch are multi-threaded), and
``cores / busy`` is the most any split over processes can gain.

Second comparison (``--peer async``, CortexBench ButtonPress): a BC policy trained here on 15 expert
demos (random-vit-tiny features, ``quick``'s 400 epochs) so that episodes end at their successes and
differ in length; ours (``--workers`` workers, each finished env refilled with the next seed) against
a plain Gymnasium loop -- ``gym.make_vec(..., vectorization_mode="async")`` (spawned), one process per env,
waves of ``--envs`` episodes, each wave stepped until its slowest episode ends. Target 1.2x.

    python bench/scaling.py [--workers 2] [--envs 12] [--episodes 12] [--steps 60] [--repeats 2]
    python bench/scaling.py --peer async [--envs 6] [--episodes 24] [--steps 200]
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
    ap.add_argument("--peer", choices=("workers", "async"), default="workers",
                    help="workers: 1 worker against --workers; async: a plain AsyncVectorEnv loop against ours")
    args = ap.parse_args()
    if args.peer == "async":
        return against_async_vector_env(args)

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
        busy = []   # the one-process run's CPU time / wall time: cores it already keeps busy
        episodes = {}
        for r in range(args.repeats):
            for workers in ((1, args.workers) if r % 2 == 0 else (args.workers, 1)):
                settings = EvalSettings(cameras=(camera,), image_size=size, max_episode_steps=args.steps,
                                        n_envs=args.envs, lazy=False, workers=workers)
                t0, c0 = time.perf_counter(), time.process_time()
                result = evaluate(env_id, enc, FromFeatures(action_dim), eval_seeds(args.episodes), settings, progress=False)
                times[workers].append(time.perf_counter() - t0)
                if workers == 1:
                    busy.append((time.process_time() - c0) / times[1][-1])
                episodes.setdefault(workers, result.episodes)
                t = result.timings
                print(f"  {suite} workers={workers}: {times[workers][-1]:.1f} s (sim {t.sim:.1f}, render {t.render:.1f}, "
                      f"encode {t.encode:.1f}, policy {t.policy:.1f})", flush=True)
        outcome = lambda eps: [(e["success"], e["length"], round(e["return"], 9)) for e in eps]
        assert outcome(episodes[1]) == outcome(episodes[args.workers]), "the episodes must not depend on the workers"
        peer, ours = statistics.median(times[1]), statistics.median(times[args.workers])
        print(f"{suite}: {args.workers} workers {3600 * args.episodes / ours:.0f} episodes/h, 1 worker "
              f"{3600 * args.episodes / peer:.0f} episodes/h: ratio {peer / ours:.2f}x (target 1.7x); episodes identical")
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        u = statistics.median(busy)
        print(f"{suite}: the 1-worker run keeps {u:.2f} of {cores} cores busy (CPU time / wall time), so no split over "
              f"processes can beat {cores / u:.2f}x on this machine")


def trained_bc(env_id: str, camera: str, size: int, enc, home: Path):
    """BC on ``enc``'s features of 15 expert demos (``quick``'s CortexBench settings: 400 epochs)."""
    from h2r_eval.data import DemoStore
    from h2r_eval.features import FeatureCache
    from h2r_eval.policies import get_policy
    from h2r_eval.policies.base import TrainContext

    demos, _ = DemoStore(home / "demos").record(env_id, list(range(15)), cameras=(camera,), image_size=size,
                                                 progress=False)
    episodes = FeatureCache(home / "features").demo_features(enc, demos, (camera,), list(range(15)), progress=False)
    spec = get_policy("bc")
    return spec.train(episodes, spec.make_config(({"epochs": 400}, True)), 0, TrainContext(progress=False))


def async_vector_loop(env_id: str, camera: str, size: int, steps: int, n_envs: int, enc, actor, seeds):
    """The plain loop: Gymnasium's AsyncVectorEnv, waves of ``n_envs`` seeds, each to its slowest episode."""
    import gymnasium as gym

    import h2r_envs  # noqa: F401

    # spawn: this process has rendered (the demos), and a GL context cannot cross a fork
    vec = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="async", vector_kwargs={"context": "spawn"},
                       cameras=(camera,), image_size=size, max_episode_steps=steps)
    outcomes = {}
    try:
        for start in range(0, len(seeds), n_envs):
            wave = seeds[start : start + n_envs]
            wave = wave + [wave[-1]] * (n_envs - len(wave))  # a short last wave: spare envs repeat a seed
            obs, _ = vec.reset(seed=wave)
            actor.reset(n_envs)
            done, success, length = np.zeros(n_envs, bool), np.zeros(n_envs, bool), np.zeros(n_envs, int)
            while not done.all():
                active = np.flatnonzero(~done)
                x = enc.encode(obs["pixels"][camera][active]).numpy()
                actions = np.zeros((n_envs, vec.single_action_space.shape[0]), np.float32)
                actions[active] = np.clip(actor.act(list(active), x, obs["agent_pos"][active]), -1, 1)
                obs, _, terminated, truncated, info = vec.step(actions)
                for i in active:
                    length[i] += 1
                    success[i] |= bool(info["is_success"][i])
                    done[i] = terminated[i] or truncated[i] or success[i]
            for i, seed in enumerate(seeds[start : start + n_envs]):
                outcomes[seed] = (bool(success[i]), int(length[i]))
    finally:
        vec.close()
    return [outcomes[s] for s in seeds]


def against_async_vector_env(args) -> None:
    import tempfile

    import torch

    import encoders
    from h2r_eval.rollout import EvalSettings, eval_seeds, evaluate

    torch.set_num_threads(min(2, os.cpu_count() or 1))
    env_id, camera, size, _ = SUITES["cortexbench"]
    enc = encoders.make("random-vit-tiny", input_size=size)
    with tempfile.TemporaryDirectory() as home:
        actor = trained_bc(env_id, camera, size, enc, Path(home))
    seeds = eval_seeds(args.episodes)
    print(f"{args.episodes} episodes of at most {args.steps} steps, {args.envs} envs, a trained BC policy "
          f"(episodes end at success); torch threads {torch.get_num_threads()}, {os.cpu_count()} CPUs")
    times: dict[str, list[float]] = {"async": [], "ours": []}
    outcomes = {}
    for r in range(args.repeats):
        for name in (("async", "ours") if r % 2 == 0 else ("ours", "async")):
            t0 = time.perf_counter()
            if name == "async":
                out = async_vector_loop(env_id, camera, size, args.steps, args.envs, enc, actor, seeds)
            else:
                settings = EvalSettings(cameras=(camera,), image_size=size, max_episode_steps=args.steps,
                                        n_envs=args.envs, workers=args.workers)
                out = [(e["success"], e["length"]) for e in evaluate(env_id, enc, actor, seeds, settings,
                                                                     progress=False).episodes]
            times[name].append(time.perf_counter() - t0)
            outcomes.setdefault(name, out)
            print(f"  {name}: {times[name][-1]:.1f} s, {sum(s for s, _ in out)}/{len(out)} successes, "
                  f"lengths {min(n for _, n in out)}-{max(n for _, n in out)}", flush=True)
    peer, ours = statistics.median(times["async"]), statistics.median(times["ours"])
    same = sum(a == b for a, b in zip(outcomes["async"], outcomes["ours"]))
    print(f"cortexbench: ours ({args.workers} workers, refill) {3600 * args.episodes / ours:.0f} episodes/h, "
          f"AsyncVectorEnv waves {3600 * args.episodes / peer:.0f} episodes/h: ratio {peer / ours:.2f}x "
          f"(target 1.2x); {same}/{len(seeds)} episodes with the same outcome and length")


if __name__ == "__main__":
    main()
