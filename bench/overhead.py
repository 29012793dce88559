"""Step overhead of the h2r contract: our wrapped ``step`` (state mode) against raw MetaWorld ``step``.

Ours is ``gym.make(id, obs_mode="state").step`` (registry wrappers included: TimeLimit,
OrderEnforcing); the peer is ``step`` of the very MetaWorld object inside it. Before every timed call
the simulator is restored to the same snapshot (MuJoCo integration state and MetaWorld's episode
counters, untimed), so both calls do exactly the same physics on the same memory and only the
contract layer differs. Same actions; 1000 steps after 20 warm-up steps, interleaved with the order
alternating, 3 repeats; the overhead is the median paired difference over the median raw step.
Target: overhead <= 5%.

    python bench/overhead.py
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
from common import fmt, interleaved_ms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    import gymnasium as gym
    import mujoco

    import h2r_envs

    print(f"ms per step (median of {args.frames} after 20 warm-up, {args.repeats} repeats; "
          "overhead = median paired difference / median raw step)")
    print(f"{'task':34s} {'ours (state mode)':>22s} {'raw MetaWorld':>22s} {'overhead':>9s}")
    worst = 0.0
    for spec in h2r_envs.suite_specs("cortexbench"):
        ours = gym.make(spec.env_id, obs_mode="state")
        ours.reset(seed=0)
        raw = ours.unwrapped.metaworld_env
        kind = mujoco.mjtState.mjSTATE_INTEGRATION
        snapshot = np.empty(mujoco.mj_stateSize(raw.model, kind))
        saved: dict = {}
        rng = np.random.default_rng(0)

        def between():
            if raw.curr_path_length >= 499:
                ours.reset()
            saved["action"] = rng.uniform(-1, 1, 4).astype(np.float32)
            mujoco.mj_getState(raw.model, raw.data, snapshot, kind)
            saved["meta"] = (raw.curr_path_length, raw._prev_obs.copy(), raw._last_stable_obs)

        def restore():
            mujoco.mj_setState(raw.model, raw.data, snapshot, kind)
            raw.curr_path_length, prev, raw._last_stable_obs = saved["meta"]
            raw._prev_obs = prev.copy()

        ours_ms, raw_ms, diff_ms = interleaved_ms(lambda: ours.step(saved["action"]), lambda: raw.step(saved["action"]),
                                                  frames=args.frames, repeats=args.repeats, between=between,
                                                  before_each=restore)
        overhead = statistics.median(diff_ms) / statistics.median(raw_ms)
        worst = max(worst, overhead)
        print(f"{spec.env_id:34s} {fmt(ours_ms):>22s} {fmt(raw_ms):>22s} {100 * overhead:8.1f}%")
        ours.close()
    print(f"worst overhead {100 * worst:.1f}% (target <= 5%): {'PASS' if worst <= 0.05 else 'FAIL'}")


if __name__ == "__main__":
    main()
