"""Write one picture per task: the first frame (``reset(seed=0)``) of every camera, side by side.

    python scripts/render_tasks.py [--suite rlbench] [--size 128] [--out docs/tasks]

Writes ``<out>/<Task>.png`` per task of the suite (the README shows the RLBench ones).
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
    ap.add_argument("--out", type=Path, default=Path("docs/tasks"))
    args = ap.parse_args()
    import gymnasium as gym
    import numpy as np
    from PIL import Image

    import h2r_envs

    args.out.mkdir(parents=True, exist_ok=True)
    for spec in h2r_envs.suite_specs(args.suite):
        env = gym.make(spec.env_id, cameras=spec.cameras, image_size=args.size)
        obs, _ = env.reset(seed=0)
        env.close()
        row = np.concatenate([obs["pixels"][c] for c in spec.cameras], axis=1)
        path = args.out / f"{spec.task}.png"
        Image.fromarray(row).save(path)
        print(f"wrote {path} ({', '.join(spec.cameras)})")


if __name__ == "__main__":
    main()
