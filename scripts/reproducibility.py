"""Which stage of a cell is bit-reproducible across machines, and by how much the others move.

One BC cell (CortexBench ButtonPress, the ``smoke`` preset with 50 BC epochs, random-vit-tiny) is made
from an empty ``$H2R_HOME`` in a fresh process per *variant*: this machine as it is, then with the
choices another machine makes differently forced here -- torch's CPU kernels for another instruction
set (``ATEN_CPU_CAPABILITY``, oneDNN's ``ONEDNN_MAX_CPU_ISA``), another thread count, and a narrower
software rasteriser (Mesa llvmpipe's ``LP_NATIVE_VECTOR_WIDTH``). Each stage is compared with the
first variant: demo frames, encoder features, trained weights, per-episode returns and outcomes.

    python scripts/reproducibility.py [--epochs 50]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CELL = r"""
import json, sys
from pathlib import Path
import numpy as np, torch
torch.set_num_threads(int(sys.argv[2]))
from safetensors.numpy import load_file
from h2r_eval.pipeline import Run, RunRequest, run
from h2r_eval.presets import PRESETS
out, epochs = Path(sys.argv[1]), int(sys.argv[3])
req = RunRequest(encoder="random-vit-tiny", suite="cortexbench", tasks=["ButtonPress"], policy="bc",
                 preset=PRESETS["smoke"], policy_options={"epochs": epochs}, results_dir=out / "results",
                 save_policies=out / "policies", progress=False)
record = run(req)
job = Run(req)
plan = job.plans[0]
demos, good = job.demos(plan)
arrays = {f"frames_{c}": np.concatenate([demos.episode(s).pixels[c] for s in good]) for c in plan.cameras}
arrays["features"] = np.concatenate([e["features"] for e in job.training_episodes(plan, demos, good)])
for p in sorted((out / "policies").rglob("*.safetensors")):
    for k, v in load_file(p).items():
        arrays[f"weights/{k}"] = v
cell = record.data["results"][plan.spec.env_id]["0"]
arrays["returns"] = np.array([e["return"] for e in cell["episodes"]])
arrays["successes"] = np.array([e["success"] for e in cell["episodes"]])
arrays["lengths"] = np.array([e["length"] for e in cell["episodes"]])
np.savez(out / "stages.npz", **arrays)
print(json.dumps(cell["machine"]))
"""

#: (label, environment variables, torch threads); the first is the reference.
VARIANTS = [
    ("this machine", {}, None),
    ("torch AVX2 kernels", {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2"}, None),
    ("torch scalar kernels", {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41"}, None),
    ("1 torch thread", {}, 1),
    ("rasteriser 128-bit", {"LP_NATIVE_VECTOR_WIDTH": "128"}, None),
]

STAGES = [("demo frames", "frames_"), ("features", "features"), ("weights", "weights/"), ("returns", "returns")]


def _compare(ref: dict[str, np.ndarray], got: dict[str, np.ndarray], prefix: str) -> str:
    keys = sorted(k for k in ref if k.startswith(prefix))
    if sorted(k for k in got if k.startswith(prefix)) != keys:
        return "differs (other arrays)"
    if any(ref[k].shape != got[k].shape for k in keys):
        return "differs (other shapes)"
    if all(np.array_equal(ref[k], got[k]) for k in keys):
        return "identical"
    if ref[keys[0]].dtype == np.uint8:
        differ = sum(int((ref[k] != got[k]).sum()) for k in keys)
        total = sum(ref[k].size for k in keys)
        worst = max(int(np.abs(ref[k].astype(int) - got[k].astype(int)).max()) for k in keys)
        return f"{differ / total:.2%} of values differ, by up to {worst}"
    worst = max(float(np.abs(ref[k].astype(float) - got[k].astype(float)).max()) for k in keys)
    scale = max(float(np.abs(ref[k]).max()) for k in keys)
    return f"max |diff| {worst:.2e} (values up to {scale:.2e})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=50, help="BC epochs of the cell (default 50)")
    args = ap.parse_args()
    threads = len(os.sched_getaffinity(0))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, env, n_threads) in enumerate(VARIANTS):
            out = Path(tmp) / str(i)
            out.mkdir()
            proc = subprocess.run([sys.executable, "-c", CELL, str(out), str(n_threads or threads), str(args.epochs)],
                                  capture_output=True, text=True,
                                  env={**os.environ, "H2R_HOME": str(out / "home"), "MUJOCO_GL": "egl", **env})
            if proc.returncode != 0:
                print(f"{label}: failed\n{proc.stderr[-2000:]}", file=sys.stderr)
                sys.exit(1)
            machine = json.loads(proc.stdout.strip().splitlines()[-1])
            with np.load(out / "stages.npz") as z:
                results.append((label, machine, {k: z[k] for k in z.files}))
    ref = results[0][2]
    print(f"{'variant':22s} {'torch kernels':>13s} {'threads':>7s}  " + "  ".join(f"{s:>34s}" for s, _ in STAGES)
          + "  outcomes")
    for label, machine, arrays in results:
        same = (np.array_equal(arrays["successes"], ref["successes"]) and np.array_equal(arrays["lengths"], ref["lengths"]))
        cols = "  ".join(f"{_compare(ref, arrays, p):>34s}" for _, p in STAGES)
        print(f"{label:22s} {machine['torch_cpu_capability']:>13s} {machine['torch_threads']:>7d}  {cols}  "
              f"{'same' if same else 'differ'} ({int(arrays['successes'].sum())}/{len(arrays['successes'])} successes)")
    print(f"reference: {results[0][1]['cpu_model']}, {threads} CPUs")


if __name__ == "__main__":
    main()
