"""Registry-wide conformance: every h2r/ id (read from Gymnasium's registry) meets the env contract.

Gymnasium's and stable-baselines3's checkers, the info layout the task's spec declares, lazy pixels
with a true observation space, and the task's expert. A task added through the task seam -- by a
suite folder or an installed ``h2r.suites`` plugin -- is checked here with no other edit.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from h2r_envs import experts, get_spec
from h2r_envs.core import FlatDictObservation
from tests.conftest import h2r_ids, per_suite_params

IDS = h2r_ids()
#: The costly per-id tests (a full check_env, an expert episode, two renderers) run on the first id of
#: each suite by default and on every id in ``slow`` (``make test-all``).
COSTLY = per_suite_params(IDS)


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


@pytest.mark.parametrize("env_id", COSTLY)
def test_gymnasium_check_env_state(env_id):
    env = gym.make(env_id, obs_mode="state", render_mode="rgb_array", image_size=64)
    try:
        gym_check_env(env.unwrapped)
        assert env.unwrapped.render().shape == (64, 64, 3)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", COSTLY)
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


@pytest.mark.parametrize("env_id", IDS)
def test_info_is_the_declared_layout(env_id):
    spec = get_spec(env_id)
    env = gym.make(env_id, obs_mode="state")
    try:
        _, first = env.reset(seed=0)
        for info in (first, env.step(env.action_space.sample())[-1]):
            assert list(info["subgoals"]) == list(spec.subgoals)
            assert all(type(v) is bool for v in info["subgoals"].values()) and type(info["is_success"]) is bool
            assert info["task"] == spec.instruction and isinstance(info["physics_warnings"], int)
            assert all(np.isfinite(float(info[m.info_key])) for m in spec.metrics)
        assert env.spec.max_episode_steps == spec.max_episode_steps
        assert set(spec.default_cameras) <= set(env.unwrapped.available_cameras)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", COSTLY)
def test_lazy_pixels_keep_the_space_true_and_render_the_same_frames(env_id):
    lazy, eager = gym.make(env_id, image_size=48, lazy_pixels=True), gym.make(env_id, image_size=48)
    try:
        obs, _ = lazy.reset(seed=3)
        ref, _ = eager.reset(seed=3)
        assert set(obs) == {"agent_pos"} and lazy.observation_space.contains(obs)
        gym_check_env(lazy.unwrapped, skip_render_check=True)
        obs, _ = lazy.reset(seed=3)
        for cam, frame in lazy.unwrapped.render_pixels().items():
            np.testing.assert_array_equal(frame, ref["pixels"][cam])
        np.testing.assert_array_equal(obs["agent_pos"], ref["agent_pos"])
    finally:
        lazy.close()
        eager.close()


@pytest.mark.parametrize("seeds", [pytest.param((0,), id="seed0"), pytest.param((1, 2), id="seeds1-2", marks=pytest.mark.slow)])
@pytest.mark.parametrize("env_id", COSTLY)
def test_expert_solves_the_first_seeds(env_id, seeds):
    """Seed 0 of each suite's first id in the default suite, every id and seeds 1-2 in ``slow`` (``h2r-eval envs``
    measures 50 seeds)."""
    env = gym.make(env_id, obs_mode="state")
    expert = experts.make(env_id)
    try:
        for seed in seeds:
            steps = list(experts.run_expert(env, expert, seed))
            assert steps[-1].info["is_success"], f"expert failed on seed {seed}"
            reached = {k for s in steps for k, v in s.info["subgoals"].items() if v}
            assert reached, "some subgoal must be reached on the way to success"
            assert all(np.abs(s.action).max() <= 1.0 for s in steps), "expert actions stay in [-1, 1]"
    finally:
        env.close()


def test_sb3_ppo_trains_through_the_flat_wrapper(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure

    env = FlatDictObservation(gym.make(IDS[0], image_size=64))
    try:
        model = PPO("MultiInputPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu", verbose=0)
        model.set_logger(configure(str(tmp_path), []))  # SB3's default logger leaves a dir in /tmp per run
        before = [p.detach().clone() for p in model.policy.parameters()]
        model.learn(total_timesteps=256)
        assert model.num_timesteps == 256
        changed = any(not np.allclose(a.numpy(), b.detach().numpy()) for a, b in zip(before, model.policy.parameters()))
        assert changed, "PPO did not update the policy"
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert env.action_space.contains(action.astype(np.float32))
    finally:
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_every_declared_camera_renders(env_id):
    """Every camera the spec lists (not only the defaults) exists in the scene and draws a frame."""
    spec = get_spec(env_id)
    env = gym.make(env_id, cameras=spec.cameras, image_size=16)
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs["pixels"]) == set(spec.cameras)
        for cam, frame in obs["pixels"].items():
            assert frame.shape == (16, 16, 3) and frame.dtype == np.uint8, cam
            assert frame.std() > 0, f"{cam}: a blank frame"
    finally:
        env.close()
