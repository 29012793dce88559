"""Registry-wide conformance: every h2r/ id passes Gymnasium's and stable-baselines3's checkers."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from h2r_envs.core import FlatDictObservation
from tests.conftest import h2r_ids

IDS = h2r_ids()


def test_registry_has_the_cortexbench_tasks():
    assert {"h2r/CortexBench-Assembly-v0", "h2r/CortexBench-ButtonPress-v0", "h2r/CortexBench-Hammer-v0"} <= set(IDS)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_pixels(env_id):
    env = gym.make(env_id, image_size=64)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            gym_check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_state(env_id):
    env = gym.make(env_id, obs_mode="state", render_mode="rgb_array", image_size=64)
    try:
        gym_check_env(env.unwrapped)
        assert env.unwrapped.render().shape == (64, 64, 3)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_flat_dict_warnings_are_errors(env_id):
    env = FlatDictObservation(gym.make(env_id, image_size=64))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            sb3_check_env(env, warn=True)
        obs, _ = env.reset(seed=0)
        assert set(obs) == {f"pixels/{c}" for c in env.unwrapped.cameras} | {"agent_pos"}
    finally:
        env.close()


def test_sb3_ppo_trains_through_the_flat_wrapper():
    from stable_baselines3 import PPO

    env = FlatDictObservation(gym.make(IDS[0], image_size=64))
    try:
        model = PPO("MultiInputPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu", verbose=0)
        before = [p.detach().clone() for p in model.policy.parameters()]
        model.learn(total_timesteps=256)
        assert model.num_timesteps == 256
        changed = any(not np.allclose(a.numpy(), b.detach().numpy()) for a, b in zip(before, model.policy.parameters()))
        assert changed, "PPO did not update the policy"
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert env.action_space.contains(action.astype(np.float32))
    finally:
        env.close()
