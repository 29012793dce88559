"""Trace `quick`'s Square BC policy on the privileged state, step by step, on chosen evaluation seeds.

``docs/VALIDITY.md`` (Robomimic) reports what it showed. Trains the policy exactly as
``h2r-eval --encoder oracle-state --suite robomimic --tasks Square --policy bc`` does (the expert's
demos from the demo store, `quick`'s BC settings, training seed 0), then rolls it out one env at a
time and prints, every ``--every`` steps, the gripper site and nut positions (m), the action and the
subgoals reached at that step. ``TORCH_THREADS`` (default 2) sets torch's threads; the trained
weights, and so the exact trace, depend on it (the VALIDITY traces used 1 thread; with 2, seed 100003
fails the same way: the nut rests on the peg's top from step ~100 on).

    python scripts/trace_square.py 100002 100003
"""

from __future__ import annotations

import argparse
import os
import warnings
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+", help="evaluation seeds (quick's are 100000..100024)")
    ap.add_argument("--every", type=int, default=10, help="print every this many steps")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import gymnasium as gym
    import torch

    from h2r_eval.pipeline import Run, RunRequest
    from h2r_eval.presets import get_preset
    from h2r_eval.rollout import EvalSettings, eval_env_kwargs

    torch.set_num_threads(int(os.environ.get("TORCH_THREADS", "2")))
    with TemporaryDirectory() as results:
        run = Run(RunRequest(encoder="oracle-state", suite="robomimic", policy="bc", preset=get_preset("quick"),
                             tasks=["Square"], results_dir=Path(results), progress=False))
        plan = run.plans[0]
        demos, good = run.demos(plan)
        actor, _ = run.train(plan, run.training_episodes(plan, demos, good), 0)
    print(f"trained: {actor.gradient_steps} steps, final loss {actor.losses[-1]:.5f}", flush=True)
    settings = EvalSettings(cameras=plan.cameras, image_size=plan.preset.image_size,
                            max_episode_steps=plan.preset.max_episode_steps)
    env = gym.make(plan.spec.env_id, **eval_env_kwargs(run.encoder, settings))
    u = env.unwrapped
    for seed in args.seeds:
        env.reset(seed=seed)
        actor.reset(1)
        rs = u.robosuite_env
        site, nut = rs.robots[0].eef_site_id["right"], rs.obj_body_id["SquareNut"]
        t, ended = 0, False
        while not ended:  # the env truncates at the task's episode limit
            x = run.encoder.encode(None, state=u.privileged_state()[None]).numpy()
            a = actor.act([0], x, u.agent_pos()[None])[0]
            _, _, terminated, truncated, info = env.step(np.clip(a, -1.0, 1.0))
            ended = info["is_success"] or terminated or truncated
            if t % args.every == 0 or ended:
                reached = ",".join(k for k, v in info["subgoals"].items() if v) or "-"
                print(f"seed {seed} step {t:3d}  hand {np.round(rs.sim.data.site_xpos[site], 3)}  "
                      f"nut {np.round(rs.sim.data.body_xpos[nut], 3)}  action {np.round(a, 2)}  {reached}", flush=True)
            t += 1


if __name__ == "__main__":
    main()
