"""The numerics modes: ``--numerics portable`` pins the CPU kernels, is recorded, and keeps its numbers apart.

``portable`` (h2r_eval/numerics.py) pins torch's kernels to AVX2, turns oneDNN off and puts MKL on its
COMPATIBLE branch, the code paths Intel and AMD CPUs of the AVX2 class run alike; its cells are another
draw of the floating-point noise than native ones, so they get their own result ids and feature files.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from h2r_eval import numerics
from h2r_eval.submit import check_result
from h2r_eval.tables.fingerprints import numerics_class

PROBE = ("from h2r_eval import numerics; numerics.select(None); import torch, json; numerics.apply(); "
         "x = torch.ones(64, 64); (x @ x).sum(); print(json.dumps(numerics.effective()))")


def _effective(mode: str | None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != numerics.ENV_VAR and k not in numerics.PORTABLE_ENV}
    if mode is not None:
        env[numerics.ENV_VAR] = mode
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_portable_pins_the_kernels_and_native_leaves_them():
    assert _effective(None) == {"numerics": "native", "mkl_branch": "OFF", "onednn": True}
    assert _effective("portable") == {"numerics": "portable", "mkl_branch": "COMPATIBLE", "onednn": False}


def test_a_bad_mode_is_one_line_exit_2(tmp_path):
    env = {**os.environ, "H2R_HOME": str(tmp_path / "home")}
    for argv, extra in ((["--numerics", "fast"], {}), ([], {numerics.ENV_VAR: "fast"})):
        out = subprocess.run([sys.executable, "-m", "h2r_eval.cli", "--encoder", "random-vit-tiny", "--suite",
                              "cortexbench", "--tasks", "ButtonPress", "--preset", "smoke", "--results",
                              str(tmp_path / "results"), *argv], capture_output=True, text=True, env={**env, **extra})
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
        assert "fast" in out.stderr and "portable" in out.stderr
    assert not (tmp_path / "results").exists() and not (tmp_path / "home").exists(), "nothing written"


def test_the_class_names_a_portable_cell():
    amd = {"cpu_model": "AMD EPYC", "torch_cpu_capability": "AVX2", "torch_threads": 2,
           "torch_deterministic_algorithms": True, "cuda": False}
    assert numerics_class(amd) == numerics_class({**amd, "numerics": "native"}) == "AMD EPYC AVX2, 2 threads"
    assert numerics_class({**amd, "numerics": "portable"}) == "AMD EPYC AVX2, 2 threads, portable numerics"


def test_a_portable_cell_is_recorded_and_kept_apart(tmp_path, monkeypatch):
    home, results = tmp_path / "home", tmp_path / "results"
    out = subprocess.run(
        [sys.executable, "-m", "h2r_eval.cli", "--encoder", "random-vit-tiny", "--suite", "cortexbench",
         "--tasks", "ButtonPress", "--policy", "bc", "--preset", "smoke", "--results", str(results),
         "--numerics", "portable", "--no-progress"],
        capture_output=True, text=True, env={**os.environ, "H2R_HOME": str(home)})
    assert out.returncode == 0, out.stderr
    (path,) = (results / "runs").glob("*.json")
    data = json.loads(path.read_text())
    assert data["config"]["numerics"] == "portable"
    check_result(data)  # the result schema knows the new fields
    cell = data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert {k: cell["machine"][k] for k in ("numerics", "mkl_branch", "onednn")} == \
        {"numerics": "portable", "mkl_branch": "COMPATIBLE", "onednn": False}
    (folder,) = (home / "features").iterdir()
    assert folder.name.endswith("-portable"), "its features are not a native run's"

    # the same request in the default mode is another run (another id), never this one's cells
    from h2r_eval.pipeline import Run, RunRequest
    from h2r_eval.presets import PRESETS

    monkeypatch.setenv("H2R_HOME", str(home))
    monkeypatch.delenv(numerics.ENV_VAR, raising=False)
    request = RunRequest(encoder="random-vit-tiny", suite="cortexbench", tasks=["ButtonPress"], policy="bc",
                         preset=PRESETS["smoke"], results_dir=tmp_path / "native", progress=False)
    native = Run(request)
    assert "numerics" not in native.record.data["config"] and native.record.id != data["run_id"]
    monkeypatch.setenv(numerics.ENV_VAR, "portable")
    assert Run(request).record.id == data["run_id"], "the portable id is made from the same request"


@pytest.mark.parametrize("value", ["", "native"])
def test_the_default_mode(value, monkeypatch):
    monkeypatch.setenv(numerics.ENV_VAR, value)
    assert numerics.mode() == "native"
