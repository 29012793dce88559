"""The CLI: one-line errors with exit code 2, the smoke run end to end, cached reruns, report."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from h2r_eval.cli import main
from tests.conftest import cli_in_process


def _run(*args, env=None):
    return subprocess.run([sys.executable, "-m", "h2r_eval.cli", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})})


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--encoder", "random-vit-tny", "--suite", "cortexbench"], "did you mean 'random-vit-tiny'"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbnch"], "did you mean 'cortexbench'"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--policy", "bcc"], "did you mean 'bc'"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--preset", "quik"], "did you mean 'quick'"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--tasks", "Hamer"], "did you mean 'Hammer'"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--cameras", "corner9"], "valid: behindGripper"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--lighting", "dark"], "valid: default"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--seeds", "a"], "comma-separated integers"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--seeds", ","], "comma-separated integers"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--seeds", "0,0"], "training seed 0 is given twice"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--env-option", "image_size=0"],
         "--env-option image_size is the harness's to set: --preset-option image_size=N"),
        (["report", "--results", "/nonexistent/typo/"], "no results folder /nonexistent/typo"),
        (["envs", "--suite", "pushtt"], "unknown suite 'pushtt'"),
        (["demos", "record", "--suite", "cortexbench", "--n", "-1"], "positive integer"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--workers", "0"], "positive integer"),
        (["--encoder", "random-vit-tiny", "--suite", "cortexbench", "--demo-density", "dense"],
         "cortexbench declares no demo densities"),
        (["--encoder", "random-vit-tiny", "--suite", "rlbench", "--demo-density", "dense", "--env-option",
          "action_mode=delta"], "not both"),
        (["--encoder", "random-vit-tiny", "--suite", "rlbench", "--env-option", "action_mode=joint"], "valid: delta, keyframe"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, needle, capsys):
    """In-process; the next test runs one as a process."""
    rc, out = cli_in_process(args, capsys)
    assert rc == 2
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in out.err
    assert out.out == ""


def test_bad_input_in_a_real_process_is_one_line_and_exit_2():
    out = _run("--encoder", "random-vit-tny", "--suite", "cortexbench")
    assert out.returncode == 2 and out.stdout == "" and "Traceback" not in out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert line.startswith("h2r-eval: error: unknown encoder 'random-vit-tny'; did you mean 'random-vit-tiny'?")


def test_smoke_run_end_to_end_and_cached_rerun(tmp_path, capsys):
    results = tmp_path / "results"
    args = ["--encoder", "random-vit-tiny,oracle-state", "--suite", "cortexbench", "--tasks", "ButtonPress",
            "--preset", "smoke", "--results", str(results), "--no-progress"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "| random-vit-tiny | bc | smoke |" in printed and "| oracle-state | bc | smoke |" in printed
    runs = sorted((results / "runs").glob("*.json"))
    assert len(runs) == 2
    data = next(json.loads(p.read_text()) for p in runs if p.name.startswith("random-vit-tiny"))
    assert data["schema_version"] == 2 and data["complete"]
    assert data["config"]["eval_seeds"]["h2r/CortexBench-ButtonPress-v0"] == [100000, 100001]
    cell = data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert [e["seed"] for e in cell["episodes"]] == [100000, 100001]
    assert all({"seed", "success", "length", "physics_error", "subgoals"} <= set(e) for e in cell["episodes"])
    assert all(1 <= e["length"] <= 15 for e in cell["episodes"])
    assert data["counters"]["frames_encoded"] > 0
    assert 100 < data["resources"]["peak_rss_mib"] < 16 * 1024, "the run records its peak memory"
    assert set(data["fingerprints"]) >= {"packages", "assets", "encoder", "demos"}
    assert data["fingerprints"]["packages"]["metaworld"] == "3.1.1"
    # A rerun with the results gone: demos and features come from the caches.
    for p in runs:
        p.unlink()
    assert main(args) == 0
    rerun = next(json.loads(p.read_text()) for p in (results / "runs").glob("random-vit-tiny*.json"))
    assert rerun["counters"]["expert_steps"] == 0 and rerun["counters"]["frames_encoded"] == 0
    new, old = (d["results"]["h2r/CortexBench-ButtonPress-v0"]["0"] for d in (rerun, data))
    assert new["episodes"] == old["episodes"] and new["final_train_loss"] == old["final_train_loss"], "same seeds, same outcome"
    board = (results / "LEADERBOARD.md").read_text()
    assert "random-vit-tiny" in board and "ButtonPress" in board and "[" in board


def test_report_and_listings(tmp_path, capsys):
    assert main(["report", "--results", str(tmp_path)]) == 0
    assert "No runs yet" in (tmp_path / "LEADERBOARD.md").read_text()
    assert main(["encoders"]) == 0
    assert "random-vit-b16" in capsys.readouterr().out
    assert main(["envs", "--suite", "cortexbench", "--episodes", "2", "--no-progress"]) == 0  # every expert: tests/envs/test_experts_slow.py
    out = capsys.readouterr().out
    assert "h2r/CortexBench-Hammer-v0" in out and "2/2 (100%)" in out and "h2r/PushT-PushT-v0" not in out


def test_an_env_option_at_its_default_is_the_default_run():
    from h2r_eval.pipeline import RunRequest
    from h2r_eval.presets import PRESETS

    def options(**env_options):
        r = RunRequest(encoder="random-vit-tiny", suite="rlbench", policy="dp", preset=PRESETS["smoke"],
                       env_options=env_options)
        r.validate()
        return r.env_options

    assert options(action_mode="keyframe") == {}, "sparse demos are RLBench's default: the same run and result file"
    assert options(action_mode="delta") == {"action_mode": "delta"}
    assert options(action_mode="delta", keyframe_steps=100) == {"action_mode": "delta"}


def test_workers_default_to_the_threads_torch_may_use(monkeypatch):
    """``--workers`` defaults to ``auto``: ``$H2R_WORKERS`` when set, else ``torch.get_num_threads()``."""
    import torch

    from h2r_base.errors import ConfigError
    from h2r_eval.cli import build_parser
    from h2r_eval.cli.commands import workers

    for argv in (["run", "--encoder", "random-vit-tiny", "--suite", "pusht"], ["demos", "record", "--suite", "pusht"]):
        args = build_parser().parse_args(argv)
        assert args.workers == "auto"
        monkeypatch.delenv("H2R_WORKERS", raising=False)
        assert workers(args) == torch.get_num_threads()
        monkeypatch.setenv("H2R_WORKERS", "3")
        assert workers(args) == 3
        monkeypatch.setenv("H2R_WORKERS", "two")
        with pytest.raises(ConfigError, match="H2R_WORKERS must be a positive integer"):
            workers(args)
    assert workers(build_parser().parse_args(["run", "--encoder", "random-vit-tiny", "--suite", "pusht", "--workers", "4"])) == 4
