"""Step overhead of the h2r contract: our wrapped ``step`` (state mode) against raw MetaWorld ``step``.

Ours is ``gym.make(id, obs_mode="state")`` (registry wrappers included: TimeLimit, OrderEnforcing);
the peer is the MetaWorld env object of a second instance of the same task, stepped directly. Both
take the same actions; each call is timed, median of 200 steps after 20 warm-up steps, interleaved,
3 repeats. Target: overhead <= 5%.

    python bench/overhead.py
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from common import fmt, interleaved_ms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    import gymnasium as gym

    import h2r_envs

    print(f"ms per step (median of {args.frames} after 20 warm-up, {args.repeats} repeats)")
    print(f"{'task':34s} {'ours (state mode)':>22s} {'raw MetaWorld':>22s} {'overhead':>9s}")
    worst = 0.0
    for spec in h2r_envs.suite_specs("cortexbench"):
        ours = gym.make(spec.env_id, obs_mode="state")
        ours.reset(seed=0)
        peer_h2r = gym.make(spec.env_id, obs_mode="state")
        peer_h2r.reset(seed=0)
        raw = peer_h2r.unwrapped.metaworld_env
        rng = np.random.default_rng(0)
        action = {"a": np.zeros(4, np.float32)}

        def next_action():
            action["a"] = rng.uniform(-1, 1, 4).astype(np.float32)
            if ours.unwrapped.metaworld_env.curr_path_length >= 499:
                ours.reset()
            if raw.curr_path_length >= 499:
                raw.reset()

        ours_ms, raw_ms = interleaved_ms(lambda: ours.step(action["a"]), lambda: raw.step(action["a"]),
                                         frames=args.frames, repeats=args.repeats, between=next_action)
        overhead = statistics.median(ours_ms) / statistics.median(raw_ms) - 1
        worst = max(worst, overhead)
        print(f"{spec.env_id:34s} {fmt(ours_ms):>22s} {fmt(raw_ms):>22s} {100 * overhead:8.1f}%")
        ours.close()
        peer_h2r.close()
    print(f"worst overhead {100 * worst:.1f}% (target <= 5%): {'PASS' if worst <= 0.05 else 'FAIL'}")


if __name__ == "__main__":
    main()
