"""The MetaWorld internals the CortexBench env reaches (h2r_envs/cortexbench/metaworld_adapter.py),
pinned to the locked version: an upgrade that moves one fails here, by name."""

from __future__ import annotations

from importlib.metadata import version

import numpy as np

from h2r_envs.cortexbench import metaworld_adapter as adapter

PINNED = "3.1.1"  # requirements.lock


def test_the_locked_metaworld_is_the_one_the_adapter_was_checked_on():
    assert version("metaworld") == PINNED, "re-check h2r_envs/cortexbench/metaworld_adapter.py, then update PINNED"


def test_placements_follow_the_seed_and_the_observation_shows_the_goal():
    from gymnasium.utils import seeding
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    mw = ALL_V3_ENVIRONMENTS["hammer-v3"](width=32, height=32)
    for name in ("_set_task_called", "_freeze_rand_vec", "_partially_observable", "_prev_obs"):
        assert hasattr(mw, name), name
    adapter.draw_placements_at_reset(mw)
    adapter.observe_the_goal(mw)
    starts = []
    for seed in (0, 1, 0):
        mw.np_random, _ = seeding.np_random(seed)
        mw.reset()
        obs = adapter.observation_now(mw)
        assert obs.shape == mw.sawyer_observation_space.shape  # the goal's 3 entries included
        np.testing.assert_array_equal(obs[:18], obs[18:36])  # the previous frame is this one
        starts.append(obs[4:7].copy())
    assert np.linalg.norm(starts[0] - starts[1]) > 1e-3, "another seed, another placement"
    np.testing.assert_array_equal(starts[0], starts[2])
    mw.close()
