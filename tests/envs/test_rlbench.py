"""The RLBench re-makes: our MJCF models, both action modes, success read from the hinge, keyframes."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_envs import experts
from h2r_envs.rlbench.env import WORKSPACE, decode_keyframe, encode_keyframe
from h2r_envs.rlbench.expert import keyframe_indices
from h2r_envs.specs import suite_specs

IDS = [s.env_id for s in suite_specs("rlbench")]


def test_the_three_tasks_are_registered_with_rlbench_cameras():
    assert IDS == ["h2r/RLBench-CloseBox-v0", "h2r/RLBench-CloseLaptopLid-v0", "h2r/RLBench-ToiletSeatDown-v0"]
    for spec in suite_specs("rlbench"):
        assert spec.cameras == ("front", "wrist", "left_shoulder", "right_shoulder", "overhead")
        assert spec.default_cameras == ("front",)


@pytest.mark.parametrize("env_id", IDS)
def test_the_scene_steps_a_second_of_random_arm_actions_without_warnings(env_id):
    env = gym.make(env_id, action_mode="delta", obs_mode="state")
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(20):  # 1 s at 20 Hz
        *_, info = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
    assert info["physics_warnings"] == 0
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_delta_mode_passes_gymnasiums_checker(env_id):
    env = gym.make(env_id, action_mode="delta", image_size=32)
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_bad_options_are_refused():
    with pytest.raises(UnknownNameError, match="action_mode"):
        gym.make(IDS[0], action_mode="joint")
    with pytest.raises(ConfigError, match="keyframe_steps"):
        gym.make(IDS[0], keyframe_steps=0)


def test_keyframe_actions_round_trip_and_clip_to_the_workspace():
    centre, half = WORKSPACE
    rot = decode_keyframe(np.zeros(7))[1]
    for pos, yaw in (([0.1, -0.2, 0.95], 0.3), ([-0.25, 0.3, 1.2], -0.39)):
        c, s = math.cos(yaw), math.sin(yaw)
        r = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ rot
        p, r2, grip = decode_keyframe(encode_keyframe(np.array(pos), r, 1.0))
        assert np.allclose(p, pos, atol=1e-6) and np.allclose(r2, r, atol=1e-6) and grip == 1.0
    far = encode_keyframe(centre + 3 * half, rot, -1.0)
    assert far.max() <= 1.0 and far[6] == -1.0


@pytest.mark.parametrize("env_id", IDS)
def test_success_and_subgoals_are_read_from_the_hinge(env_id):
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    spec, part = u.task_spec, u.task_spec.params.part
    assert not u.evaluate_state()["is_success"]
    for moved, half, closed in ((0.0, False, False), (0.6 * spec.params.success_delta, True, False),
                                (spec.params.success_delta + 0.02, True, True)):
        rs.sim.data.qpos[rs.hinge_qpos] = rs.hinge_open - moved
        rs.sim.forward()
        info = u.evaluate_state()
        assert info["subgoals"][f"{part}_half_closed"] is half and info["is_success"] is closed
        assert info["subgoals"]["closed"] is closed
        assert info["hinge_angle"] == pytest.approx(rs.hinge_open - moved)
    env.close()


def test_reset_draws_the_object_pose_from_the_seed_within_rlbench_like_ranges():
    env = gym.make(IDS[0], obs_mode="state")
    t = env.unwrapped.task_spec.params
    poses = []
    for seed in (0, 1, 0):
        env.reset(seed=seed)
        pos, yaw = env.unwrapped.robosuite_env.object_pose
        poses.append((tuple(pos), yaw))
        assert abs(yaw) <= t.yaw_range
        assert abs(pos[1] - t.center[1]) <= t.xy_range[1] + 1e-9
        assert env.unwrapped.robosuite_env.hinge_angle() == pytest.approx(2.75), "every episode starts open"
    assert poses[0] == poses[2] and poses[0] != poses[1]
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_dense_expert_closes_and_its_keyframes_are_found_again(env_id):
    env = gym.make(env_id, obs_mode="state", action_mode="delta")
    expert = experts.make(env_id)
    eef, grip = [], []
    for step in experts.run_expert(env, expert, 1):
        eef.append(env.unwrapped.eef_pose()[0])
        grip.append(step.action[6])
    assert step.info["is_success"] and step.info["subgoals"][f"{env.unwrapped.task_spec.params.part}_touched"]
    keys = keyframe_indices(np.array(eef), np.array(grip))
    # the expert pauses at each of its keyframes; the dense episode ends on success, often before the last ones
    assert 3 <= len(keys) <= len(expert.waypoints) + 2
    assert keys == sorted(set(keys)) and keys[-1] == len(eef) - 1
    env.close()


def test_keyframe_episodes_are_short_and_truncate_at_the_horizon():
    env = gym.make(IDS[1], obs_mode="state")
    env.reset(seed=0)
    hold = encode_keyframe(*env.unwrapped.eef_pose(), 1.0)
    for i in range(1, 26):
        *_, truncated, info = env.step(hold)
        assert info["keyframe_steps"] <= 100
        if truncated:
            break
    assert i == 25, "keyframe mode ends after 25 keyframe actions"
    env.close()
