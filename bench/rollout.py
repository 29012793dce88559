"""PushT evaluation throughput: our runner against lerobot's ``eval_policy`` on the same policy.

One Diffusion Policy (lerobot's class, trained briefly on cached frozen features of PushT demos) is
evaluated by both loops with the same frozen encoder, the same seeds (``100000 + i``), the same number
of parallel envs and ``n_action_steps``:

* ours: ``h2r_eval.rollout.evaluate`` -- lockstep envs, frames rendered and encoded only for the
  steps whose observation DP reads (the 2 observations ending each 8-action chunk), finished envs
  dropped;
* peer: ``lerobot.scripts.lerobot_eval.eval_policy`` on lerobot's own PushT vector env
  (``lerobot.envs.factory.make_env``, ``pixels_agent_pos`` at the same size), with
  ``max_episodes_rendered=0``; the frozen encoder runs in a lerobot processor step that turns
  ``observation.image`` into the policy's ``observation.environment_state`` -- the usual way to put
  a frozen encoder in front of a lerobot policy, encoding every step.

The two alternate, ``--repeats`` times each; episodes/hour is the median. The breakdown splits each
loop's wall time into render, encode, policy and sim (the rest of the loop). Target: ours >= 1.2x.

    python bench/rollout.py [--envs 8] [--episodes 8] [--repeats 2]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("MUJOCO_GL", "egl")


class _Clock:
    """Seconds accumulated per part of a loop."""

    def __init__(self):
        self.parts = {"render": 0.0, "encode": 0.0, "policy": 0.0}

    def wrap(self, part: str, fn):
        def timed(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                self.parts[part] += time.perf_counter() - t0

        return timed


def lerobot_processors(encoder, actor, clock: _Clock):
    """lerobot pipelines: frozen encoder + our standardisation in front, [-1, 1] -> PushT pixels behind."""
    from lerobot.processor import ActionProcessorStep, ObservationProcessorStep, PolicyProcessorPipeline
    from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action

    class FrozenEncoderStep(ObservationProcessorStep):
        def observation(self, observation):
            t0 = time.perf_counter()
            image = observation.pop("observation.image")  # float [0, 1], (B, 3, H, W)
            frames = (image * 255.0).round().to(torch.uint8).permute(0, 2, 3, 1).numpy()  # exact inverse
            feats = actor.norms["features"](encoder.encode(frames).numpy())
            observation["observation.environment_state"] = torch.from_numpy(feats)
            observation["observation.state"] = torch.from_numpy(actor.norms["state"](observation["observation.state"].numpy()))
            clock.parts["encode"] += time.perf_counter() - t0
            return observation

        def transform_features(self, features):
            return features

    class ToWorkspace(ActionProcessorStep):
        def action(self, action):
            return (action.clamp(-1.0, 1.0) + 1.0) * 256.0  # the env contract's mapping to [0, 512]

        def transform_features(self, features):
            return features

    pre = PolicyProcessorPipeline(steps=[FrozenEncoderStep()])
    post = PolicyProcessorPipeline(steps=[ToWorkspace()], to_transition=policy_action_to_transition,
                                   to_output=transition_to_policy_action)
    return pre, post


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--encoder", default="random-vit-tiny")
    ap.add_argument("--size", type=int, default=96, help="frame side and encoder input")
    args = ap.parse_args()
    torch.set_num_threads(len(os.sched_getaffinity(0)))

    import gymnasium as gym
    from lerobot.envs.configs import PushtEnv
    from lerobot.envs.factory import make_env, make_env_pre_post_processors
    from lerobot.scripts.lerobot_eval import eval_policy

    import encoders
    from h2r_eval.data import DemoStore
    from h2r_eval.features import FeatureCache
    from h2r_eval.policies.base import TrainContext
    from h2r_eval.policies.dp import SPEC as DP
    from h2r_eval.policies.dp import DPConfig
    from h2r_eval.rollout import EVAL_SEED_BASE, EvalSettings, eval_seeds, evaluate

    env_id, cam, size = "h2r/PushT-PushT-v0", "top", args.size
    enc = encoders.make(args.encoder, input_size=size)
    with tempfile.TemporaryDirectory() as tmp:
        demos, _ = DemoStore(Path(tmp) / "demos").record(env_id, list(range(4)), cameras=(cam,), image_size=size,
                                                         progress=False)
        eps = FeatureCache(Path(tmp) / "features").demo_features(enc, demos, (cam,), demos.successful_seeds(),
                                                                 progress=False)
    actor = DP.train(eps, DPConfig(epochs=3), 0, TrainContext(cameras=(cam,), progress=False))
    policy = actor.policy
    seeds = eval_seeds(args.episodes)

    env_cfg = PushtEnv(observation_height=size, observation_width=size)
    vec = make_env(env_cfg, n_envs=args.envs)["pusht"][0]
    env_pre, env_post = make_env_pre_post_processors(env_cfg, policy.config)
    peer_clock = _Clock()
    pre, post = lerobot_processors(enc, actor, peer_clock)
    for sub in vec.envs:  # time gym-pusht's frame rendering inside env.step
        base = sub.unwrapped
        base._render = peer_clock.wrap("render", base._render)
    select = policy.select_action
    results = {"ours": [], "lerobot": []}
    breakdown = {"ours": [], "lerobot": []}
    for rep in range(args.repeats):
        for which in (("ours", "lerobot") if rep % 2 == 0 else ("lerobot", "ours")):
            torch.manual_seed(0)
            t0 = time.perf_counter()
            if which == "ours":
                result = evaluate(env_id, enc, actor, seeds, EvalSettings(cameras=(cam,), image_size=size,
                                                                          n_envs=args.envs), progress=False)
                recs, timings = result.episodes, result.timings
                wall = time.perf_counter() - t0
                parts = {"render": timings.render, "encode": timings.encode, "policy": timings.policy}
                success = np.mean([r["success"] for r in recs])
                steps = sum(r["length"] for r in recs)
            else:
                peer_clock.parts = dict.fromkeys(peer_clock.parts, 0.0)
                policy.select_action = peer_clock.wrap("policy", select)
                with contextlib.redirect_stderr(io.StringIO()):  # lerobot's per-step progress bars
                    info = eval_policy(vec, policy, env_pre, env_post, pre, post, n_episodes=args.episodes,
                                       max_episodes_rendered=0, start_seed=EVAL_SEED_BASE)
                del policy.select_action
                wall = time.perf_counter() - t0
                parts = dict(peer_clock.parts)
                success = info["aggregated"]["pc_success"] / 100.0
                steps = None
            parts["sim + loop"] = wall - sum(parts.values())
            results[which].append(args.episodes / wall * 3600.0)
            breakdown[which].append((wall, parts, success, steps))
    vec.close()

    ours, peer = statistics.median(results["ours"]), statistics.median(results["lerobot"])
    print(f"PushT evaluation, {args.encoder} @ {size}px + lerobot DiffusionPolicy (n_action_steps "
          f"{policy.config.n_action_steps}), {args.episodes} episodes on {args.envs} envs, seeds "
          f"{seeds[0]}..{seeds[-1]}, {args.repeats} alternating repeats")
    print(f"{'loop':10s} {'episodes/h':>11s} {'wall s':>8s} " + " ".join(f"{k:>11s}" for k in breakdown["ours"][0][1]) + "  success")
    for which in ("ours", "lerobot"):
        wall, parts, success, steps = breakdown[which][-1]
        print(f"{which:10s} {statistics.median(results[which]):11.1f} {wall:8.1f} "
              + " ".join(f"{v:10.1f}s" for v in parts.values()) + f"  {100 * success:.0f}%")
    print(f"ratio (ours / lerobot eval_policy): {ours / peer:.2f}x  (target >= 1.2x)")
    print("note: lerobot steps every env of a batch until the slowest is done; ours drops finished envs. "
          "Render is gym-pusht's frame drawing; sim + loop is the rest (physics, processors, bookkeeping).")
    del gym


if __name__ == "__main__":
    main()
