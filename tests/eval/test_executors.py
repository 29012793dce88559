"""The executors: a run on a real local Ray cluster gives the local executor's per-episode outcomes."""

from __future__ import annotations

import json

import pytest
import torch

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval.executors import get_executor, run_local, run_ray
from h2r_eval.pipeline import RunRequest
from h2r_eval.presets import PRESETS
from tests.conftest import assert_same_episodes


def _request(results, **kw):
    return RunRequest(encoder="random-vit-tiny", suite="cortexbench", tasks=["ButtonPress"], policy="bc",
                      preset=PRESETS["smoke"], train_seeds=(0, 1), results_dir=results, progress=False, **kw)


def test_ray_cells_equal_local_cells(tmp_path, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the Ray cells below run with one thread each
    try:
        local = run_local(_request(tmp_path / "local")).data
    finally:
        torch.set_num_threads(threads)
    lines = []
    record = run_ray(_request(tmp_path / "ray"), num_cpus=2, cpus_per_cell=1, log=lines.append)
    ray_data = json.loads(record.path.read_text())
    assert record.path.name == f"{local['run_id']}.json", "the same run, the same result file name"
    assert ray_data["complete"] and "2 cells, 1 CPUs and 0 GPUs each" in lines[0]
    env_id = "h2r/CortexBench-ButtonPress-v0"
    for seed in ("0", "1"):
        ours, theirs = ray_data["results"][env_id][seed], local["results"][env_id][seed]
        assert [e["seed"] for e in ours["episodes"]] == [e["seed"] for e in theirs["episodes"]]
        assert_same_episodes(ours["episodes"], theirs["episodes"])
        assert ours["final_train_loss"] == theirs["final_train_loss"]
        assert ours["machine"]["torch_threads"] == 1 and "partial" not in ours
    assert ray_data["fingerprints"]["demos"] == local["fingerprints"]["demos"]
    assert ray_data["counters"]["eval_episodes"] == local["counters"]["eval_episodes"] == 4
    # a rerun finds every cell done: no cluster, nothing computed, the file unchanged but its timings
    again = run_ray(_request(tmp_path / "ray"), num_cpus=2, cpus_per_cell=1, log=lines.append)
    assert again.data["results"] == ray_data["results"] and len(lines) == 3  # "2 cells" + 2 "done", nothing new


def test_executor_names_and_options_are_checked(tmp_path):
    assert get_executor("local") is run_local and get_executor("ray") is run_ray
    with pytest.raises(UnknownNameError, match="executor"):
        get_executor("slurm")
    with pytest.raises(ConfigError, match="--address apply to --executor ray"):
        run_local(_request(tmp_path), address="auto")


def test_cli_refuses_ray_options_without_ray(tmp_path, capsys):
    from h2r_eval.cli import main

    code = main(["run", "--encoder", "random-vit-tiny", "--suite", "cortexbench", "--preset", "smoke",
                 "--address", "auto", "--results", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--address apply to --executor ray" in err[0]
