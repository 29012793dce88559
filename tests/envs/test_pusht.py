"""PushT behind the contract: action mapping, coverage, subgoals and lighting (its expert: the conformance test)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

ENV = "h2r/PushT-PushT-v0"


def test_layout_and_action_mapping():
    env = gym.make(ENV)
    obs, info = env.reset(seed=0)
    assert obs["pixels"]["top"].shape == (96, 96, 3) and obs["agent_pos"].shape == (2,)
    assert 0 <= info["coverage"] <= 1 and set(info["subgoals"]) == {"coverage_50", "coverage_90"}
    for _ in range(15):  # action (0.5, -0.5) targets workspace (384, 128)
        obs, *_ = env.step(np.array([0.5, -0.5], np.float32))
    np.testing.assert_allclose(obs["agent_pos"], [384, 128], atol=3)
    assert env.spec.max_episode_steps == 300
    env.close()


def test_lighting_changes_colours_not_the_task():
    a, b = gym.make(ENV), gym.make(ENV, lighting="disturbed")
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    np.testing.assert_array_equal(a.unwrapped.privileged_state(), b.unwrapped.privileged_state())
    assert ob["pixels"]["top"].mean() < oa["pixels"]["top"].mean()
