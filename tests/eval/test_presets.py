"""``--preset-option``: preset fields pinned for one run, over each task's own overrides, in the run's name."""

from __future__ import annotations

import json

import pytest

import h2r_envs
from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval.cli import main
from h2r_eval.presets import PRESETS

LIFT = "h2r/Robomimic-Lift-v0"


def test_pinned_fields_win_over_the_tasks_overrides_and_name_the_preset():
    quick, lift = PRESETS["quick"], h2r_envs.get_spec(LIFT)
    assert quick.for_task(lift).n_demos == 50 and quick.for_task(lift).n_eval_episodes == 25  # Robomimic's own
    pinned = quick.with_fields(n_demos=20, max_episode_steps=None)
    assert pinned.name == "quick+max_episode_steps=None+n_demos=20"
    task = pinned.for_task(lift)
    assert task.n_demos == 20 and task.n_eval_episodes == 25 and task.image_size == 84 and task.max_episode_steps is None
    assert task.policy_layers("bc") == quick.for_task(lift).policy_layers("bc"), "training settings untouched"
    assert pinned.with_fields(n_demos=30).name == "quick+max_episode_steps=None+n_demos=30"
    assert "pinned" not in quick.as_dict() and quick.with_fields() is quick, "plain presets keep their run ids"
    assert pinned.as_dict()["pinned"] == {"n_demos": 20, "max_episode_steps": None}


@pytest.mark.parametrize("fields,error,needle", [
    ({"n_demo": 3}, UnknownNameError, "did you mean 'n_demos'"),
    ({"training": {}}, UnknownNameError, "unknown preset option 'training'"),
    ({"n_demos": 0}, ConfigError, "positive integer, got 0"),
    ({"n_eval_episodes": 2.5}, ConfigError, "positive integer, got 2.5"),
    ({"n_envs": None}, ConfigError, "positive integer, got None"),
    ({"image_size": True}, ConfigError, "positive integer, got True"),
    ({"demo_action_noise": -0.1}, ConfigError, "demo_action_noise must be a number >= 0, got -0.1"),
    ({"demo_action_noise": "0.1"}, ConfigError, "demo_action_noise must be a number >= 0, got '0.1'"),
    ({"demo_plan_steps": 1}, ConfigError, "demo_plan_steps must be an integer >= 2 .*got 1"),
    ({"demo_plan_steps": 15.0}, ConfigError, "demo_plan_steps must be an integer >= 2 .*got 15.0"),
])
def test_bad_preset_options_are_refused(fields, error, needle):
    with pytest.raises(error, match=needle):
        PRESETS["quick"].with_fields(**fields)


def test_a_run_with_preset_options_records_them(tmp_path, capsys):
    results = tmp_path / "results"
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--tasks", "ButtonPress", "--preset", "smoke",
                 "--preset-option", "n_eval_episodes=3", "--preset-option", "n_demos=1", "--results", str(results),
                 "--no-progress"]) == 0
    assert "| oracle-state | bc | smoke+n_demos=1+n_eval_episodes=3 |" in capsys.readouterr().out
    (path,) = (results / "runs").glob("*.json")
    assert path.name.startswith("oracle-state-cortexbench-bc-smoke+n_demos=1+n_eval_episodes=3-")
    data = json.loads(path.read_text())
    settings = data["config"]["preset_settings"]["h2r/CortexBench-ButtonPress-v0"]
    assert settings["pinned"] == {"n_eval_episodes": 3, "n_demos": 1} and settings["n_eval_episodes"] == 3
    cell = data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert len(cell["episodes"]) == 3 and cell["demos_used"] == 1
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--preset-option", "n_demos=-2"]) == 2
    assert capsys.readouterr().err.strip() == "h2r-eval: error: preset option n_demos must be a positive integer, got -2"


@pytest.mark.parametrize("command", [["validate", "--suite", "pusht"], ["demos", "record", "--suite", "pusht"],
                                     ["run", "--encoder", "oracle-state", "--suite", "pusht"]])
def test_every_command_with_a_preset_takes_preset_options(command):
    from h2r_eval.cli import build_parser
    from h2r_eval.cli.commands import chosen_preset

    args = build_parser().parse_args([*command, "--preset", "smoke", "--preset-option", "n_demos=3"])
    assert chosen_preset(args).name == "smoke+n_demos=3" and chosen_preset(args).n_demos == 3


def test_demo_action_noise_is_off_unless_pinned_and_recorded_only_when_set():
    """No task's `quick` demos carry action noise; ``--preset-option demo_action_noise=X`` sets it for a run."""
    quick, square = PRESETS["quick"], h2r_envs.get_spec("h2r/Robomimic-Square-v0")
    assert quick.for_task(square).demo_action_noise == 0.0
    assert "demo_action_noise" not in quick.for_task(square).as_dict(), "unset: run ids unchanged"
    noisy = quick.with_fields(demo_action_noise=0.1)
    assert noisy.name == "quick+demo_action_noise=0.1"
    task = noisy.for_task(square)
    assert task.demo_action_noise == 0.1 and task.as_dict()["demo_action_noise"] == 0.1 and task.n_demos == 50
    assert quick.with_fields(demo_action_noise=0).for_task(square).demo_action_noise == 0.0
    assert "demo_plan_steps" not in quick.for_task(square).as_dict()
    planned = quick.with_fields(demo_action_noise=0.1, demo_plan_steps=15)
    assert planned.name == "quick+demo_action_noise=0.1+demo_plan_steps=15"
    assert planned.for_task(square).as_dict()["demo_plan_steps"] == 15


def test_a_run_says_how_many_demos_succeeded(tmp_path, capsys):
    """Noise that breaks the expert shows in the run's log, not only in the cell's ``demos_used``."""
    results = tmp_path / "results"
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--tasks", "Assembly", "--preset", "smoke",
                 "--preset-option", "n_eval_episodes=1", "--preset-option", "n_demos=4",
                 "--preset-option", "demo_action_noise=0.3", "--results", str(results), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert ("h2r/CortexBench-Assembly-v0: 1 of 4 demos succeeded; the policy trains on those -- fewer than half: "
            "with demo_action_noise, the noise may be too large for the expert") in err
    (path,) = (results / "runs").glob("*.json")
    assert json.loads(path.read_text())["results"]["h2r/CortexBench-Assembly-v0"]["0"]["demos_used"] == 1


def test_r3m_and_cortexbench_presets_carry_their_papers_protocols():
    kitchen, hammer = h2r_envs.get_spec("h2r/Kitchen-Microwave-v0"), h2r_envs.get_spec("h2r/CortexBench-Hammer-v0")
    from h2r_eval.pipeline import RunRequest

    r3m = RunRequest(encoder="random-vit-tiny", suite="kitchen", policy="bc", preset=PRESETS["r3m"]).policy_config(kitchen)
    assert (r3m.hidden_sizes, r3m.history_window, r3m.batch_size, r3m.lr, r3m.steps) == ((256, 256), 1, 32, 1e-3, 20000)
    task = PRESETS["r3m"].for_task(kitchen)
    assert (task.n_demos, task.n_eval_episodes, task.evaluations, task.train_seeds) == (25, 50, 20, (0, 1, 2))
    cortex = RunRequest(encoder="random-vit-tiny", suite="cortexbench", policy="bc",
                        preset=PRESETS["cortexbench"]).policy_config(hammer)
    assert (cortex.epochs, cortex.steps, cortex.batch_size, cortex.history_window) == (100, None, 256, 3)
    assert PRESETS["cortexbench"].for_task(hammer).evaluations == 20
    # R3M's budget is optimiser steps: the fewest epochs with at least 20,000 (a last batch of one is skipped)
    assert r3m.epochs_for(1000) == 625 and r3m.epochs_for(993) == 646 and cortex.epochs_for(993) == 100
    assert "steps" not in cortex.as_dict() and r3m.as_dict()["steps"] == 20000, "BC run ids without steps stay"
    assert all("evaluations" not in PRESETS[p].as_dict() for p in ("paper", "quick", "smoke"))
    assert PRESETS["r3m"].as_dict()["evaluations"] == 20
    # evaluations in all, the final policy's included: R3M's 20 over 646 epochs of 31 steps (~1,000 steps apart)
    from h2r_eval.pipeline import periodic_every

    frames = [{"actions": [0] * 993}]
    every = periodic_every(PRESETS["r3m"].for_task(kitchen), r3m, frames)
    assert every == 33 and len(range(every, 646, every)) + 1 == 20
    assert periodic_every(PRESETS["cortexbench"].for_task(hammer), cortex, frames) == 5
    assert periodic_every(PRESETS["paper"].for_task(hammer), cortex, frames) is None


def test_periodic_evaluations_are_reported_beside_the_final_policys(tmp_path, capsys):
    from h2r_eval.report import BEST_NOTE

    results = tmp_path / "results"
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--tasks", "ButtonPress", "--preset", "smoke",
                 "--preset-option", "evaluations=2", "--option", "epochs=5", "--results", str(results),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    (path,) = (results / "runs").glob("*.json")
    cell = json.loads(path.read_text())["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert [c["epoch"] for c in cell["checkpoints"]] == [3], "every ceil(5 / 2) epochs, then the final policy"
    best = max(sum(e["success"] for e in eps) / 2 for eps in (cell["checkpoints"][0]["episodes"], cell["episodes"]))
    assert f"best of 2 evaluations {100 * best:.1f}" in out and BEST_NOTE in out
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--preset", "smoke", "--option", "steps=0"]) == 2
    assert "bc's steps must be a positive number of optimiser steps, got 0" in capsys.readouterr().err
