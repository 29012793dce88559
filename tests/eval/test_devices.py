"""``--device``: checked before any work, recorded per cell, and a GPU cell is not paired with a CPU one silently."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from h2r_base.devices import device_name, resolve_device
from h2r_base.errors import ConfigError
from h2r_eval.policies.bc import BCConfig, train_bc
from h2r_eval.tables.fingerprints import fingerprint_conflicts, numerics_class, run_devices
from tests.conftest import cli_in_process
from tests.eval.test_numerics_mark import load_fixture, on_machine


def _on_gpu(run):
    return on_machine(run, device="cuda:NVIDIA H100 80GB HBM3")


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_without_a_gpu_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    rc, out = cli_in_process(["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--tasks", "ButtonPress",
                              "--preset", "smoke", "--device", "cuda", "--results", str(tmp_path / "r")], capsys)
    assert rc == 2 and out.err.strip() == \
        "h2r-eval: error: --device cuda: torch sees no CUDA device (use --device cpu, or auto)"
    assert not (tmp_path / "r").exists() and not (tmp_path / "home").exists()
    assert resolve_device("auto") == resolve_device(None) == "cpu" and device_name("cpu") == "cpu"
    with pytest.raises(ConfigError, match="--device 'gpu': choose one of auto, cpu, cuda"):
        resolve_device("gpu")


def test_bc_on_the_cpu_device_is_the_default_bc():
    rng = np.random.default_rng(0)
    eps = [{"features": rng.normal(size=(40, 6)).astype(np.float32),
            "agent_pos": rng.normal(size=(40, 2)).astype(np.float32),
            "actions": rng.uniform(-1, 1, size=(40, 2)).astype(np.float32)} for _ in range(3)]
    cfg = BCConfig(epochs=3, batch_size=16)
    a, la = train_bc(eps, cfg, seed=1, progress=False)
    b, lb = train_bc(eps, cfg, seed=1, progress=False, device="cpu")
    assert la == lb and all(torch.equal(x, y) for x, y in zip(a.state_dict().values(), b.state_dict().values()))


def test_a_gpu_cell_beside_a_cpu_cell_is_refused_unless_allowed():
    cpu, gpu = load_fixture("random-vit-tiny"), _on_gpu(load_fixture("sim-mae-tiny"))
    assert run_devices(cpu) == {"cpu"} and run_devices(gpu) == {"cuda"}
    conflicts, marked = fingerprint_conflicts([cpu, gpu])
    assert any(c.startswith("training device differs between") for c in conflicts)
    assert marked == {cpu["run_id"], gpu["run_id"]}
    assert fingerprint_conflicts([cpu, load_fixture("sim-mae-tiny")]) == ([], set()), "two CPU runs: no conflict"
    machine = gpu["results"]["h2r/CortexBench-Hammer-v0"]["0"]["machine"]
    assert numerics_class(machine).endswith(", on cuda:NVIDIA H100 80GB HBM3")
