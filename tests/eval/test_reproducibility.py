"""One cell made twice in two processes, each from an empty $H2R_HOME: identical weights and outcomes."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

from h2r_eval.results import machine
from h2r_eval.submit import check_result

ENV_ID = "h2r/CortexBench-ButtonPress-v0"


def _cell(root: Path) -> tuple[dict, dict[str, str], dict]:
    """Run the smoke BC cell in a fresh process with its own home; returns the cell, weight digests, file."""
    home, results, policies = root / "home", root / "results", root / "policies"
    out = subprocess.run(
        [sys.executable, "-m", "h2r_eval.cli", "--encoder", "random-vit-tiny", "--suite", "cortexbench",
         "--tasks", "ButtonPress", "--policy", "bc", "--preset", "smoke", "--results", str(results),
         "--save-policies", str(policies), "--no-progress"],
        capture_output=True, text=True, env={**os.environ, "H2R_HOME": str(home)})
    assert out.returncode == 0, out.stderr
    (path,) = (results / "runs").glob("*.json")
    data = json.loads(path.read_text())
    weights = {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
               for p in sorted(policies.rglob("*")) if p.is_file() and p.suffix != ".json"}
    return data["results"][ENV_ID]["0"], weights, data


def test_a_bc_cell_trained_twice_in_two_processes_is_identical(tmp_path):
    (first, w1, data), (second, w2, _) = _cell(tmp_path / "a"), _cell(tmp_path / "b")
    assert w1 and w1 == w2, "the trained weights are bit-identical"
    assert first["final_train_loss"] == second["final_train_loss"]
    assert first["episodes"] == second["episodes"], "identical per-episode outcomes, returns included"
    assert all(isinstance(e["return"], float) and e["return"] != 0.0 for e in first["episodes"])
    # the result file says what the floats depend on beside the pinned stack, and passes its schema
    recorded = first["machine"]
    here = machine()
    assert {k: recorded[k] for k in ("cpu_model", "cpus", "torch_cpu_capability", "cuda")} == \
        {k: here[k] for k in ("cpu_model", "cpus", "torch_cpu_capability", "cuda")}
    assert recorded["torch_deterministic_algorithms"] is True and recorded["torch_threads"] == here["cpus"]
    assert "eval_machine" not in first
    check_result(data)
