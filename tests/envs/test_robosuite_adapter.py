"""The robosuite internals the adapter reaches, pinned to the locked version: an upgrade that moves
one fails here, by name, instead of deep in a rollout."""

from __future__ import annotations

import mujoco
import numpy as np

from h2r_envs.robosuite import adapter

PINNED = "1.5.1"  # requirements.lock


def test_the_locked_robosuite_is_the_one_the_adapter_was_checked_on():
    adapter.quiet_robosuite()
    import robosuite

    assert robosuite.__version__ == PINNED, (f"robosuite {robosuite.__version__}: re-check every name in "
                                             "h2r_envs/robosuite/adapter.py against it, then update PINNED")


def test_the_task_hooks_the_scenes_rely_on_exist():
    adapter.quiet_robosuite()
    from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
    from robosuite.environments.manipulation.two_arm_env import TwoArmEnv

    for base in (ManipulationEnv, TwoArmEnv):
        for hook in ("_load_model", "_setup_references", "_check_success", "_check_grasp", "_get_observations"):
            assert callable(getattr(base, hook, None)), f"{base.__name__}.{hook}"
        # SceneHooks overrides the first three: its own sit before robosuite's in the MRO
        scene = type("Scene", (adapter.SceneHooks, base), {})
        assert scene._load_model is adapter.SceneHooks._load_model
        assert scene._check_success is adapter.SceneHooks._check_success


def test_every_adapter_call_on_a_real_env():
    from h2r_envs.robomimic.robosuite_setup import make_robosuite

    rs = make_robosuite("Lift")
    try:
        obs = adapter.soft_reset(rs, 0)
        model, data = adapter.raw_model_data(rs)
        assert isinstance(model, mujoco.MjModel) and isinstance(data, mujoco.MjData)
        fresh = adapter.observations(rs)
        np.testing.assert_array_equal(fresh["robot0_eef_pos"], obs["robot0_eef_pos"])
        assert adapter.check_success(rs) is False
        assert adapter.check_grasp(rs, rs.robots[0].gripper["right"], rs.cube) is False
        assert all(not np.any(g.current_action) for g in rs.robots[0].gripper.values())
        assert adapter.mujoco_warnings(data) == 0
        # the same seed gives the same robosuite reset (its joint noise is drawn from the seeded generator)
        again = adapter.soft_reset(rs, 0)
        np.testing.assert_array_equal(again["robot0_joint_pos"], obs["robot0_joint_pos"])
    finally:
        rs.close()
