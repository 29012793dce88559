"""The Franka Kitchen suite: success is gymnasium-robotics' own fact, a seed fixes (and varies) the start,
and the experts finish from off their own path (that their action is a function of the state:
tests/envs/test_feedback_experts.py)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from h2r_envs import experts
from h2r_envs.kitchen.env import INIT_NOISE, _kitchen_module
from h2r_envs.specs import suite_specs

IDS = [s.env_id for s in suite_specs("kitchen")]


@pytest.mark.parametrize("env_id", IDS)
def test_success_is_the_kitchen_envs_own_fact(env_id):
    km = _kitchen_module()
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    element, idx = u.element, km.OBS_ELEMENT_INDICES[u.element]

    def theirs() -> bool:
        achieved = {element: u.data.qpos[idx].copy()}
        return u._kitchen.compute_reward(achieved, {element: km.OBS_ELEMENT_GOALS[element]}, {}) > 0

    assert not u.evaluate_state()["is_success"] and not theirs()
    for frac, expected in ((0.5, None), (1.0, True)):  # half way: whichever the kitchen env says
        start = u.start_qpos[idx]
        u.data.qpos[idx] = start + frac * (km.OBS_ELEMENT_GOALS[element] - start)
        mujoco.mj_forward(u.model, u.data)
        assert u.evaluate_state()["is_success"] == theirs()
        if expected is not None:
            assert theirs() is expected
    env.close()


def test_a_seed_fixes_and_varies_the_start():
    env = gym.make(IDS[0], obs_mode="state")
    starts = [env.reset(seed=s)[0] for s in (0, 0, 1)]
    np.testing.assert_array_equal(starts[0], starts[1])
    arm = np.abs(starts[0][:7] - starts[2][:7])
    assert arm.max() > 0.01 and arm.max() <= 2 * INIT_NOISE
    np.testing.assert_array_equal(starts[0][9:23], starts[2][9:23]), "the kitchen itself starts closed"
    env.close()


def _perturbed(env_id: str, seed: int) -> bool:
    """The expert's episode with 10 steps of random arm motion (the fingers as the expert says) at a step
    drawn from ``seed``; its success within 1.5x the episode limit."""
    steps = int(1.5 * gym.spec(env_id).max_episode_steps)
    env = gym.make(env_id, obs_mode="state", max_episode_steps=steps)
    expert = experts.make(env_id)
    rng = np.random.default_rng([seed, 7])
    obs, info = env.reset(seed=seed)
    expert.reset(env)
    at = int(rng.integers(5, 40))
    for t in range(steps):
        a = expert(obs, info)
        if at <= t < at + 10:
            a[:7] = rng.uniform(-1.0, 1.0, 7)
        obs, _, _, _, info = env.step(a)
        if info["is_success"]:
            break
    env.close()
    return bool(info["is_success"])


@pytest.mark.parametrize("env_id", [pytest.param(e, marks=() if e == IDS[0] else pytest.mark.slow) for e in IDS])
def test_the_expert_finishes_from_off_its_path(env_id):
    outcomes = [_perturbed(env_id, seed) for seed in range(2 if env_id == IDS[0] else 10)]
    assert np.mean(outcomes) >= 0.75, outcomes  # measured: 20 of 20 on every task
