"""Render cost per 224x224 frame: our settings against MetaWorld's defaults, same run.

For each CortexBench task, both envs step with the same actions and each frame's render call is
timed: ours (``MujocoCameras``: no multisampling, shadows, reflections, skybox) and MetaWorld's own
``env.render()`` (its scene settings: 4x multisampling, 4096 shadow map). Median of 200 frames after
20 warm-up frames, the two interleaved, 3 repeats. Target: ours >= 5x faster.

    python bench/render.py [--size 224] [--frames 200]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from common import fmt, interleaved_ms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    import gymnasium as gym
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    import h2r_envs

    print(f"ms per {args.size}x{args.size} frame (median of {args.frames} after 20 warm-up, {args.repeats} repeats)")
    print(f"{'task':34s} {'ours':>22s} {'MetaWorld default':>22s} {'ratio':>7s}")
    ratios = []
    for spec in h2r_envs.suite_specs("cortexbench"):
        ours = gym.make(spec.env_id, cameras=("corner2",), image_size=args.size)
        ours.reset(seed=0)
        peer = ALL_V3_ENVIRONMENTS[spec.kwargs["metaworld_name"]](
            render_mode="rgb_array", camera_name="corner2", width=args.size, height=args.size
        )
        peer._set_task_called, peer._freeze_rand_vec, peer.seeded_rand_vec = True, False, True
        peer.reset()
        rng = np.random.default_rng(0)
        base = ours.unwrapped

        def step_both():
            a = rng.uniform(-1, 1, 4).astype(np.float32)
            for env in (ours, peer):
                *_, trunc, _ = env.step(a)
                if trunc:
                    env.reset()

        ours_ms, peer_ms = interleaved_ms(lambda: base._render_camera("corner2"), peer.render,
                                          frames=args.frames, repeats=args.repeats, between=step_both)
        ratio = statistics.median(peer_ms) / statistics.median(ours_ms)
        ratios.append(ratio)
        print(f"{spec.env_id:34s} {fmt(ours_ms):>22s} {fmt(peer_ms):>22s} {ratio:6.1f}x")
        ours.close()
        peer.close()
    print(f"min ratio {min(ratios):.1f}x (target >= 5x): {'PASS' if min(ratios) >= 5 else 'FAIL'}")


if __name__ == "__main__":
    main()
