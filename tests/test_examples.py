"""The three scripts of examples/ run as a user runs them, on the smoke preset, and print real results."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str, cwd: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return out.stdout


def test_the_env_example_runs_an_expert_episode(tmp_path):
    out = _run(str(ROOT / "examples" / "env_with_expert.py"), "--seed", "0", cwd=tmp_path)
    assert out.startswith("h2r/CortexBench-ButtonPress-v0: '") and "cameras ['corner2']" in out
    assert "seed 0: success True" in out


def test_scoring_then_the_paired_test_from_the_result_files(tmp_path):
    out = _run(str(ROOT / "examples" / "score_encoder.py"), "--results", "results", cwd=tmp_path)
    runs = sorted((tmp_path / "results" / "runs").glob("*.json"))
    assert [p.name.split("-cortexbench")[0] for p in runs] == ["oracle-state", "random-vit-tiny"]
    assert "| random-vit-tiny | bc | smoke |" in out and "| oracle-state | bc | smoke |" in out
    out = _run(str(ROOT / "examples" / "paired_test.py"), str(runs[1]), str(runs[0]), cwd=tmp_path)
    lines = out.splitlines()
    assert lines[0].startswith("oracle-state - random-vit-tiny, paired")
    assert any("h2r/CortexBench-ButtonPress-v0:" in line and "over 2 pairs, exact McNemar p" in line for line in lines)
    assert any(line.strip().startswith("pooled:") for line in lines)
