"""Peak memory of training lerobot's Diffusion Policy on the ``paper`` preset's demo count for one task.

Each case runs in a fresh process: the frozen path the harness trains on (cached pooled features of
every camera, concatenated, memory-mapped from the feature cache as the pipeline reads them), demos of
the task's expert length, the paper preset's demo count and cameras, ViT-B/16 features (768 per
camera), one epoch of DP at ``paper``'s settings (lerobot's defaults: epsilon prediction, batch 64).
It prints the process's peak resident memory beside the same process's after its imports (the
peer: what Python, torch and lerobot cost before any data) and the budget, 8 GiB.

    python bench/memory.py [--cases robomimic,dual]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

#: case: (demos, frames per demo, cameras, agent_pos size, action size) -- the paper preset's demo count
#: and cameras, the expert's episode length (Robomimic Square ~157 steps; the dual-arm tasks ~300).
CASES = {"robomimic": (200, 160, 2, 9, 7), "dual": (300, 300, 3, 28, 14)}
FEATURE_DIM = 768
BUDGET_GIB = 8.0


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_case(name: str) -> dict:
    import numpy as np
    import torch

    from h2r_eval.policies.base import TrainContext
    from h2r_eval.policies.chunked import train_chunked
    from h2r_eval.policies.dp import DPConfig

    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", "2")))
    base = _rss_mib()
    demos, length, cameras, n_pos, n_act = CASES[name]
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        episodes = []
        for i in range(demos):  # written and read back memory-mapped, as the feature cache is
            path = Path(tmp) / f"{i}.npy"
            np.save(path, rng.standard_normal((length, cameras * FEATURE_DIM), dtype=np.float32))
            episodes.append({"features": np.load(path, mmap_mode="r"),
                             "agent_pos": rng.standard_normal((length, n_pos)).astype(np.float32),
                             "actions": rng.uniform(-1, 1, (length, n_act)).astype(np.float32)})
        frames = demos * length
        actor = train_chunked("dp", episodes, DPConfig(epochs=1), seed=0, context=TrainContext(progress=False))
        assert actor.gradient_steps > 0
    return {"case": name, "demos": demos, "frames": frames, "cameras": cameras, "steps": actor.gradient_steps,
            "base_mib": round(base, 1),
            "peak_mib": round(_rss_mib(), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="robomimic,dual")
    ap.add_argument("--case", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        print(json.dumps(run_case(args.case)))
        return
    print(f"peak resident memory of DP training on the paper preset's demos (ViT-B features, {FEATURE_DIM} per camera)")
    print(f"{'case':10s} {'demos':>6s} {'frames':>8s} {'cams':>5s} {'after imports':>14s} {'peak':>10s} "
          f"{'budget / peak':>14s}")
    ok = True
    for case in args.cases.split(","):
        out = subprocess.run([sys.executable, __file__, "--case", case],
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        ratio = BUDGET_GIB * 1024 / r["peak_mib"]
        ok &= ratio >= 1.0
        print(f"{case:10s} {r['demos']:6d} {r['frames']:8d} {r['cameras']:5d} {r['base_mib']:11.0f} MiB "
              f"{r['peak_mib']:7.0f} MiB {ratio:13.1f}x", flush=True)
    print(f"budget {BUDGET_GIB:g} GiB: {'PASS' if ok else 'FAIL'}")


if __name__ == "__main__":
    main()
