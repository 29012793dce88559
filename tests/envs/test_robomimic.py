"""Robomimic suite: robomimic's settings, the experts, seeding, and importing robomimic HDF5 files."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import gymnasium as gym
import h5py
import numpy as np
import pytest

import h2r_envs
from h2r_base.errors import ConfigError
from h2r_envs.experts import make as make_expert
from h2r_envs.experts import run_expert
from h2r_envs.robomimic.robosuite_setup import ROBOSUITE_KWARGS, check_env_args, env_args

LIFT = "h2r/Robomimic-Lift-v0"


def _rollout_file(tmp_path, n_demos=3, steps=30, *, foreign_paths=True):
    """A robomimic-layout file from short real expert rollouts (robosuite's own state format)."""
    from h2r_eval.importers.robomimic import write_robomimic

    env = gym.make(LIFT, obs_mode="state")
    base, expert = env.unwrapped, make_expert(LIFT)
    rs = base.robosuite_env
    episodes = []
    for seed in range(n_demos):
        obs, info = env.reset(seed=seed)
        expert.reset(env)
        xml = rs.sim.model.get_xml()
        if foreign_paths:  # as if recorded on another machine: absolute mesh paths that do not exist here
            import robosuite

            xml = xml.replace(robosuite.__path__[0], "/home/someone/elsewhere/robosuite")
        states, actions, rewards = [], [], []
        for _ in range(steps if seed < n_demos - 1 else 80):  # the last demo runs to success
            states.append(base.flat_state())
            a = expert.act(obs, info)
            obs, _r, _, _, info = env.step(a)
            actions.append(a)
            rewards.append(float(info["is_success"]))
            if info["is_success"]:
                break
        episodes.append({"model_file": xml, "states": np.array(states), "actions": np.array(actions),
                         "rewards": np.array(rewards), "dones": np.array(rewards) > 0,
                         "obs": {"robot0_eef_pos": np.zeros((len(actions), 3))}})
    env.close()
    return write_robomimic(tmp_path / "lift.hdf5", LIFT, episodes), episodes


def test_settings_match_robomimics_dataset_env_args():
    args = env_args("Lift")
    kw = args["env_kwargs"]
    assert args["env_name"] == "Lift" and kw["robots"] == "Panda" and kw["control_freq"] == 20
    assert kw["camera_names"] == ["agentview", "robot0_eye_in_hand"] and kw["camera_heights"] == 84
    assert kw["reward_shaping"] is False
    arm = kw["controller_configs"]["body_parts"]["right"]
    assert arm["type"] == "OSC_POSE" and arm["kp"] == 150 and arm["output_max"] == [0.05, 0.05, 0.05, 0.5, 0.5, 0.5]
    check_env_args(args, "Lift")
    # robomimic's pre-1.5 files carry the arm controller directly, with "damping" for the ratio
    legacy = {"env_name": "PickPlaceCan", "env_kwargs": {**ROBOSUITE_KWARGS, "robots": ["Panda"], "controller_configs": {
        "type": "OSC_POSE", "kp": 150, "damping": 1, "impedance_mode": "fixed", "uncouple_pos_ori": True,
        "output_max": [0.05, 0.05, 0.05, 0.5, 0.5, 0.5], "output_min": [-0.05, -0.05, -0.05, -0.5, -0.5, -0.5]}}}
    check_env_args(legacy, "MoveCan")
    with pytest.raises(ConfigError, match="PickPlaceCan"):
        check_env_args(legacy, "Square")
    with pytest.raises(ConfigError, match="robots"):
        check_env_args({**legacy, "env_kwargs": {**legacy["env_kwargs"], "robots": ["Sawyer"]}}, "MoveCan")


def test_reset_seed_alone_fixes_the_episode_and_leaves_global_numpy_alone():
    env = gym.make(LIFT, obs_mode="state")
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    a = env.reset(seed=7)[0]
    env.step(np.zeros(7, np.float32))
    env.reset(seed=3)
    b = env.reset(seed=7)[0]
    assert np.array_equal(a, b)
    assert not np.array_equal(a, env.reset(seed=8)[0])
    assert np.array_equal(np.random.get_state()[1], before), "robosuite's global draws must not leak"
    env.close()


@pytest.mark.parametrize("task", ["Lift", "MoveCan", "Square"])
def test_expert_passes_every_subgoal_on_the_way(task):
    env_id = f"h2r/Robomimic-{task}-v0"
    env = gym.make(env_id, obs_mode="state")
    steps = list(run_expert(env, make_expert(env_id), 0))
    env.close()
    seen = {k for s in steps for k, v in s.info["subgoals"].items() if v}
    assert steps[-1].info["is_success"] and seen == set(h2r_envs.get_spec(env_id).subgoals), seen


def test_import_rerenders_tracks_states_and_keeps_success(tmp_path):
    from h2r_eval.data import DemoStore
    from h2r_eval.importers import importer

    path, episodes = _rollout_file(tmp_path)
    store = DemoStore(tmp_path / "store")
    demo_set, reports = importer("robomimic").import_file(path, LIFT, store=store, progress=False)
    assert [r.name for r in reports] == ["demo_0", "demo_1", "demo_2"]
    for seed, (report, ep) in enumerate(zip(reports, episodes)):
        got = demo_set.episode(seed)
        assert got.pixels["agentview"].shape == (len(ep["actions"]), 84, 84, 3)
        assert got.pixels["robot0_eye_in_hand"].dtype == np.uint8 and got.pixels["agentview"].std() > 5
        assert report.max_drift < 1e-4, f"{report.name} drifts {report.max_drift}"
        np.testing.assert_array_equal(got.success, ep["rewards"] > 0)
        np.testing.assert_array_equal(got.actions, ep["actions"].astype(np.float32))
    assert reports[-1].success and not reports[0].success
    # the re-rendered first frame is the frame our env renders at that state (the model rebuilt from
    # the file's XML differs in a few pixels of the gripper's visual sites)
    env = gym.make(LIFT)
    obs, _ = env.reset(seed=0)
    env.close()
    same = demo_set.episode(0).pixels["agentview"][0] == obs["pixels"]["agentview"]
    assert same.mean() > 0.99


def test_import_into_another_task_or_a_bad_file_exits_2(tmp_path):
    path, _ = _rollout_file(tmp_path, n_demos=1, steps=3)
    cmd = [sys.executable, "-m", "h2r_eval.cli", "demos", "import", "robomimic", str(path), "--env",
           "h2r/Robomimic-Square-v0", "--no-progress"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 2 and "Lift" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    with h5py.File(tmp_path / "other.hdf5", "w") as f:
        f.create_group("data").attrs["env_args"] = json.dumps({"env_name": "Lift", "env_kwargs": {"robots": "UR5e"}})
    cmd[6] = str(tmp_path / "other.hdf5")
    cmd[8] = LIFT
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 2 and "UR5e" in out.stderr
    # a truncated download: one line naming the file, exit 2, the demo store untouched
    data = path.read_bytes()
    truncated = tmp_path / "truncated.hdf5"
    truncated.write_bytes(data[: len(data) // 2])
    cmd[6] = str(truncated)
    home = tmp_path / "home"
    out = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "H2R_HOME": str(home)})
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and str(truncated) in lines[0], out.stderr
    assert not (home / "demos").exists() or not any((home / "demos").rglob("*.npz"))


def test_frames_are_robosuites_camera_observations_upright():
    """Our fast renderer shows what robosuite's own camera observations show, turned upright."""
    from h2r_envs.robomimic.robosuite_setup import make_robosuite
    from h2r_envs.robosuite.adapter import observations

    env = gym.make(LIFT)
    obs, _ = env.reset(seed=0)
    peer = make_robosuite("Lift", has_offscreen_renderer=True, use_camera_obs=True, hard_reset=True)
    peer.reset()
    peer.sim.set_state_from_flattened(env.unwrapped.flat_state())
    peer.sim.forward()
    theirs = observations(peer)
    for cam in ("agentview", "robot0_eye_in_hand"):
        ours, ref = obs["pixels"][cam].astype(int), theirs[f"{cam}_image"].astype(int)
        upright = np.abs(ref[::-1] - ours).mean()
        assert upright < 4 < np.abs(ref - ours).mean(), f"{cam}: {upright}"  # only anti-aliasing / shadows differ
    env.close()
    peer.close()


def test_bc_smoke_run_through_the_harness(tmp_path):
    from h2r_eval.data import DemoStore
    from h2r_eval.features import FeatureCache
    from h2r_eval.pipeline import RunRequest, run
    from h2r_eval.presets import PRESETS

    record = run(RunRequest(encoder="random-vit-tiny", suite="robomimic", policy="bc", preset=PRESETS["smoke"],
                            tasks=["Lift"], results_dir=tmp_path, demo_store=DemoStore(tmp_path / "demos"),
                            feature_cache=FeatureCache(tmp_path / "features"), progress=False))
    cell = record.data["results"][LIFT]["0"]
    assert len(cell["episodes"]) == 2 and set(cell["episodes"][0]["subgoals"]) == {"grasped", "lifted"}
    assert record.data["config"]["cameras"][LIFT] == ["agentview", "robot0_eye_in_hand"]
    assert record.data["counters"]["frames_encoded"] > 0
    paper = RunRequest(encoder="random-vit-tiny", suite="robomimic", policy="bc", preset=PRESETS["paper"])
    lift, hammer = h2r_envs.get_spec(LIFT), h2r_envs.get_spec("h2r/CortexBench-Hammer-v0")
    assert paper.policy_config(lift).epochs == 200 and PRESETS["paper"].for_task(lift).n_eval_episodes == 200
    assert paper.policy_config(hammer).epochs == 100 and PRESETS["paper"].for_task(hammer).n_eval_episodes == 25
    assert PRESETS["quick"].for_task(lift).image_size == 84 and PRESETS["quick"].for_task(hammer).image_size == 112


def test_train_and_evaluate_on_an_imported_file(tmp_path, capsys):
    """``--demos robomimic:PATH``: the run trains on the file's demos, and its result file says so."""
    from h2r_base.storage import file_sha256
    from h2r_eval.cli import main

    (tmp_path / "fail").mkdir()
    (tmp_path / "ok").mkdir()
    failing, _ = _rollout_file(tmp_path / "fail", n_demos=3, steps=4)  # only demo_2 runs to success
    path, _ = _rollout_file(tmp_path / "ok", n_demos=2, steps=4)  # demo_1 runs to success
    results = tmp_path / "results"
    args = ["--encoder", "random-vit-tiny", "--suite", "robomimic", "--tasks", "Lift", "--preset", "smoke",
            "--results", str(results), "--no-progress", "--demos"]
    # the smoke preset takes the first 2 demos: in this file both fail -- a clear error, nothing run
    assert main([*args, f"robomimic:{failing}"]) == 2
    assert "none of the demos succeeded" in capsys.readouterr().err
    assert not list(results.rglob("*.json"))

    assert main([*args, f"robomimic:{path}"]) == 0
    printed = capsys.readouterr().out
    (run_file,) = (results / "runs").glob("*.json")
    data = json.loads(run_file.read_text())
    sha = file_sha256(path)
    assert data["config"]["demo_source"] == {LIFT: f"robomimic:{sha}"}
    assert data["fingerprints"]["demo_source"][LIFT] == {"format": "robomimic", "sha256": sha, "demos": 2,
                                                        "path": str(path)}
    assert data["config"]["demo_seeds"][LIFT] == [0, 1] and data["counters"]["expert_steps"] == 0
    cell = data["results"][LIFT]["0"]
    assert cell["demos_used"] == 1 and [e["seed"] for e in cell["episodes"]] == [100000, 100001]
    assert f"demos robomimic:{sha[:8]}" in printed, "the table names the demo source"
    # an expert-demo run of the same task is another run (another id, another leaderboard row)
    from h2r_eval.pipeline import Run, RunRequest
    from h2r_eval.presets import PRESETS

    expert = Run(RunRequest(encoder="random-vit-tiny", suite="robomimic", policy="bc", preset=PRESETS["smoke"],
                            tasks=["Lift"], results_dir=results))
    assert expert.record.id != data["run_id"] and "demo_source" not in expert.record.data["config"]

    # bad sources: one line each, exit 2
    for demos, needle in [(f"robomimic:{tmp_path / 'missing.hdf5'}", "no such file"),
                          ("lerobot:x", "unknown import format 'lerobot'"), ("robomimic", "FORMAT:PATH")]:
        assert main([*args, demos]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err
    whole_suite = [a for a in args if a not in ("--tasks", "Lift")]
    assert main([*whole_suite, f"robomimic:{path}"]) == 2
    assert "choose it with --tasks" in capsys.readouterr().err
    square = [("Square" if a == "Lift" else a) for a in args]
    assert main([*square, f"robomimic:{path}"]) == 2
    assert "Lift" in capsys.readouterr().err
