"""A MuJoCo instability (a real one: velocities of 1e30, MuJoCo's mjWARN_BADQVEL) ends the episode as a
failure marked ``physics_error``, and the tables show the rate."""

from __future__ import annotations

import copy
import json

import gymnasium as gym
import numpy as np
import pytest

from h2r_envs.robosuite.adapter import raw_model_data
from h2r_eval.report import markdown_table
from h2r_eval.rollout import EpisodeRecord

DATA = {
    "h2r/CortexBench-ButtonPress-v0": ({}, lambda base: base._mw.data),
    "h2r/Robomimic-Lift-v0": ({}, lambda base: raw_model_data(base.robosuite_env)[1]),
    "h2r/RLBench-CloseBox-v0": ({"action_mode": "delta"}, lambda base: base._data),
}


@pytest.mark.parametrize("env_id", sorted(DATA))
def test_an_unstable_simulation_is_a_physics_error(env_id, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working directory
    options, mj_data = DATA[env_id]
    env = gym.make(env_id, obs_mode="state", **options)
    env.reset(seed=0)
    record = EpisodeRecord(0, ())
    hold = np.zeros(env.action_space.shape, np.float32)
    *_, terminated, truncated, info = env.step(hold)
    assert info["physics_warnings"] == 0 and not record.update(0.0, terminated, truncated, info, True)
    mj_data(env.unwrapped).qvel[:] = 1e30
    _, reward, terminated, truncated, info = env.step(hold)
    env.close()
    assert info["physics_warnings"] > 0
    assert record.update(reward, terminated, truncated, info, True), "the episode ends at the instability"
    assert record.data["physics_error"] and not record.data["success"]


def test_tables_show_the_physics_error_rate(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    from h2r_eval.cli import main

    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    assert main(["--encoder", "oracle-state", "--suite", "cortexbench", "--tasks", "ButtonPress", "--policy", "bc",
                 "--preset", "smoke", "--results", str(tmp_path / "results"), "--no-progress"]) == 0
    [path] = (tmp_path / "results" / "runs").glob("*.json")
    run = json.loads(path.read_text())
    assert "physics errors" not in markdown_table([run])
    broken = copy.deepcopy(run)
    broken["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]["episodes"][0]["physics_error"] = True
    assert "physics errors 1/2" in markdown_table([broken])
