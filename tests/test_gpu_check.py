"""``scripts/gpu_check.sh`` on a machine without CUDA: every stage that can run runs at the smoke sizes,
the CUDA ones say "no CUDA device", and it exits 0 well inside its nine minutes (slow: ~3 minutes here)."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA: the check runs at the paper's sizes")
def test_the_gpu_check_runs_without_cuda(tmp_path):
    t0 = time.perf_counter()
    out = subprocess.run([str(ROOT / "scripts" / "gpu_check.sh"), str(tmp_path / "out")], capture_output=True,
                         text=True, env={**os.environ, "GPU_CHECK_BUDGET": "530"})
    wall = time.perf_counter() - t0
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert wall < 540
    assert "no CUDA device" in out.stdout and "preset smoke" in out.stdout
    summary = (tmp_path / "out" / "summary.txt").read_text()
    for stage in ("doctor: ok", "gpu tests: ok", "bench: ok", "numerics on this host's CPU: ok"):
        assert stage in summary
    assert "SKIPPED" in (tmp_path / "out" / "gpu_tests.txt").read_text()
    figures = json.loads((tmp_path / "out" / "gpu.json").read_text())
    assert figures["device"] == "cpu" and figures["features"]["bf16"] == "no CUDA device"
    assert figures["features"]["fp32"] > 0 and all(v["steps_per_s"] > 0 for v in figures["policies"].values())
    assert figures["pusht_dp"]["steps"] > 0 and figures["pusht_dp"]["loss_curve"]
    assert {t["table"] for t in figures["tables"]} >= {"il_res", "real_world"}
    assert all(t["total_h"] > 0 for t in figures["tables"])
    numerics = (tmp_path / "out" / "numerics.txt").read_text()
    assert "numerics native" in numerics and "numerics portable" in numerics
