"""Write one picture per task: the first frame (``reset(seed=0)``) of every camera, side by side.

    python scripts/render_tasks.py [--suite rlbench] [--size 128] [--lighting default[,disturbed]] [--out docs/tasks]

Writes ``<out>/<suite>/<Task>.png`` per task of the suite, one row per lighting mode (the pages of docs/tasks/ show the
RLBench ones, and the UR5 replicas under ``default`` and ``disturbed`` lighting).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="rlbench")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--lighting", default="default", help="comma-separated lighting modes, one row each")
    ap.add_argument("--out", type=Path, default=Path("docs/tasks"))
    args = ap.parse_args()
    lightings = [m for m in args.lighting.split(",") if m]
    import gymnasium as gym
    import numpy as np
    from PIL import Image

    import h2r_envs

    for spec in h2r_envs.suite_specs(args.suite, extended=True):
        rows = []
        for lighting in lightings:
            env = gym.make(spec.env_id, cameras=spec.cameras, image_size=args.size, lighting=lighting)
            obs, _ = env.reset(seed=0)
            env.close()
            rows.append(np.concatenate([obs["pixels"][c] for c in spec.cameras], axis=1))
        path = args.out / spec.suite / f"{spec.task}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(np.concatenate(rows, axis=0)).save(path)
        print(f"wrote {path} ({', '.join(spec.cameras)}; rows: {', '.join(lightings)})")


if __name__ == "__main__":
    main()
