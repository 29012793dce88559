"""The UR5e + Robotiq replicas: registration, the scene's physics, start regions, the rubric read from the simulator."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from h2r_base.errors import ConfigError
from h2r_envs.specs import suite_specs
from h2r_envs.ur5gripper.scene import TABLE_OFFSET
from h2r_envs.ur5gripper.tasks import BOWL_RIM

IDS = [s.env_id for s in suite_specs("ur5gripper")]


def test_the_three_tasks_are_registered_with_one_third_person_camera():
    assert IDS == ["h2r/UR5Gripper-PickCube-v0", "h2r/UR5Gripper-Stack-v0", "h2r/UR5Gripper-CloseBox-v0"]
    for spec in suite_specs("ur5gripper"):
        assert spec.cameras == ("front", "wrist") and spec.default_cameras == ("front",)
        assert "picked_up" in spec.subgoals


@pytest.mark.parametrize("env_id", IDS)
def test_the_scene_steps_a_second_of_random_arm_actions_without_warnings(env_id):
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=3)
    assert type(env.unwrapped.robosuite_env.robots[0].gripper["right"]).__name__ == "Robotiq85Gripper"
    rng = np.random.default_rng(3)
    for _ in range(20):  # 1 s at 20 Hz
        *_, info = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
    assert info["physics_warnings"] == 0
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_objects_start_inside_their_regions_and_move_with_the_seed(env_id):
    env = gym.make(env_id, obs_mode="state")
    u = env.unwrapped
    rs, task = u.robosuite_env, u.task_spec.params
    starts = []
    for seed in range(6):
        env.reset(seed=seed)
        for name, (x_lo, x_hi, y_lo, y_hi) in task.fixtures.items():
            rel = rs.fixture_pose(name)[0] - TABLE_OFFSET
            assert x_lo <= rel[0] <= x_hi and y_lo <= rel[1] <= y_hi, (name, rel)
        for cube in task.cubes:
            p = rs.cube_pos(cube.name)
            if "box" in task.fixtures:  # inside the box, on its bottom
                assert np.linalg.norm(p[:2] - rs.fixture_pose("box")[0][:2]) < 0.03
            else:
                x_lo, x_hi, y_lo, y_hi = cube.region
                rel = p - TABLE_OFFSET
                assert x_lo <= rel[0] <= x_hi and y_lo <= rel[1] <= y_hi
                assert abs(rel[2] - cube.half) < 2e-3, "the cube rests on the table"
        starts.append(u.privileged_state()[:3].copy())
    assert len({tuple(np.round(s, 6)) for s in starts}) == len(starts)
    env.close()


@pytest.mark.parametrize("env_id", ["h2r/UR5Gripper-CloseBox-v0", "h2r/UR5Gripper-Stack-v0"])
def test_the_state_is_the_task_frame_named_piece_by_piece(env_id):
    env = gym.make(env_id, obs_mode="state")
    obs, _ = env.reset(seed=2)
    u = env.unwrapped
    rs, task = u.robosuite_env, u.task_spec.params
    state, layout = u.privileged_state(), u.state_layout()
    assert sum(n for _, n in layout) == len(state) == env.observation_space.shape[0]
    np.testing.assert_array_equal(obs, state)
    at, pieces = 0, {}
    for name, n in layout:
        pieces[name] = state[at:at + n]
        at += n
    eef, rot = u.eef_pose()
    np.testing.assert_allclose(pieces["eef_pos"], eef, atol=1e-6)
    np.testing.assert_allclose(pieces["eef_rot6"], np.concatenate([rot[:, 0], rot[:, 1]]), atol=1e-6)
    for c in task.cubes:
        np.testing.assert_allclose(pieces[f"to_{c.name}"], rs.cube_pos(c.name) - eef, atol=1e-6)
    for name in task.fixtures:
        np.testing.assert_allclose(pieces[f"to_{name}"], rs.fixture_pose(name)[0] - eef, atol=1e-6)
    assert not any("vel" in name or "quat" in name for name, _ in layout)
    env.close()


def test_the_leap_replicas_keep_the_proprio_state():
    # measured better there (docs/VALIDITY.md): the hand experts' phases end when the fingers stop moving
    env = gym.make("h2r/UR5Leap-GraspChicken-v0", obs_mode="state")
    obs, _ = env.reset(seed=2)
    u = env.unwrapped
    assert u.state_version == "1" and obs.shape == (79,) == env.observation_space.shape
    np.testing.assert_allclose(obs[-len(u._obs["robot0_proprio-state"]):], u._obs["robot0_proprio-state"], atol=1e-6)
    with pytest.raises(ConfigError, match="proprio-state"):
        u.state_layout()
    env.close()


def test_a_cube_turned_by_a_quarter_turn_has_the_same_state():
    env = gym.make("h2r/UR5Gripper-PickCube-v0", obs_mode="state")
    env.reset(seed=1)
    u = env.unwrapped
    rs = u.robosuite_env
    before = u.privileged_state()
    joint = rs.cubes["cube"].joints[0]
    qpos = np.array(rs.sim.data.get_joint_qpos(joint))
    w, x, y, z = qpos[3:]
    c = s = np.sqrt(0.5)  # quaternion of +90 degrees about the world's z, applied on the left
    qpos[3:] = [c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w]
    rs.sim.data.set_joint_qpos(joint, qpos)
    rs.sim.forward()
    after = u.privileged_state()
    yaw = dict(u.state_layout())
    assert yaw["cube.yaw4"] == 2
    np.testing.assert_allclose(after, before, atol=1e-5)
    env.close()


def _put(env, name: str, centre) -> None:
    rs = env.unwrapped.robosuite_env
    rs.sim.data.set_joint_qpos(rs.cubes[name].joints[0], np.concatenate([centre, [1.0, 0.0, 0.0, 0.0]]))
    rs.sim.forward()


def test_pick_cube_rubric_is_read_from_the_cube_and_the_bowl():
    env = gym.make(IDS[0], obs_mode="state")
    env.reset(seed=0)
    rs = env.unwrapped.robosuite_env
    assert not env.unwrapped.evaluate_state()["is_success"]
    bowl = rs.fixture_pose("bowl")[0]
    _put(env, "cube", bowl + [0.0, 0.0, 0.024])
    info = env.unwrapped.evaluate_state()
    assert info["is_success"] and info["subgoals"]["placed_in_bowl"]
    _put(env, "cube", bowl + [0.0, 0.0, BOWL_RIM + 0.05])  # above the bowl is not in it
    assert not env.unwrapped.evaluate_state()["is_success"]
    _put(env, "cube", bowl + [0.09, 0.0, 0.02])  # beside it
    assert not env.unwrapped.evaluate_state()["is_success"]


def test_stack_rubric_needs_the_blue_cube_resting_on_the_yellow_one():
    env = gym.make(IDS[1], obs_mode="state")
    env.reset(seed=0)
    rs = env.unwrapped.robosuite_env
    yellow = rs.cube_pos("yellow")
    _put(env, "blue", yellow + [0.005, 0.0, 0.045])
    info = env.unwrapped.evaluate_state()
    assert info["is_success"] and info["subgoals"]["stacked"]
    _put(env, "blue", yellow + [0.0, 0.0, 0.09])  # floating above it
    assert not env.unwrapped.evaluate_state()["is_success"]


def test_close_box_needs_the_cube_in_the_bowl_and_the_lid_shut():
    env = gym.make(IDS[2], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    _put(env, "cube", rs.fixture_pose("bowl")[0] + [0.0, 0.0, 0.024])
    info = u.evaluate_state()
    assert info["subgoals"]["placed_in_bowl"] and not info["subgoals"]["lid_closed"] and not info["is_success"]
    rs.sim.data.qpos[rs.hinge_qpos] = 0.05
    rs.sim.forward()
    info = u.evaluate_state()
    assert info["subgoals"]["lid_closed"] and info["is_success"]
    _put(env, "cube", rs.fixture_pose("box")[0] + [0.0, 0.0, 0.03])  # shut with the cube still inside
    assert not u.evaluate_state()["is_success"]


def test_the_open_lid_stays_open_and_falls_shut_once_past_upright():
    env = gym.make(IDS[2], obs_mode="state")
    env.reset(seed=1)
    rs = env.unwrapped.robosuite_env
    still = np.zeros(7, np.float32)
    for _ in range(20):
        env.step(still)
    assert rs.hinge_angle() > 1.7, "the lid rests against its stop"
    rs.sim.data.qpos[rs.hinge_qpos] = 1.4  # pushed 10 degrees past upright
    for _ in range(30):
        *_, info = env.step(still)
    assert rs.hinge_angle() < 0.1 and info["subgoals"]["lid_closed"]


def test_lighting_shifts_the_frames_and_never_the_task():
    frames, states = {}, {}
    for mode in ("default", "disturbed", "randomized"):
        env = gym.make(IDS[0], image_size=48, lighting=mode)
        obs, _ = env.reset(seed=2)
        frames[mode], states[mode] = obs["pixels"]["front"].astype(int), env.unwrapped.privileged_state()
        if mode == "randomized":
            other, _ = env.reset(seed=5)
            assert not np.array_equal(other["pixels"]["front"], obs["pixels"]["front"])
        env.close()
    assert frames["disturbed"].mean() < frames["default"].mean()
    assert not np.array_equal(frames["randomized"], frames["default"])
    np.testing.assert_array_equal(states["default"], states["disturbed"])
    np.testing.assert_array_equal(states["default"], states["randomized"])
