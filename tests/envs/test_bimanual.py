"""The dual-arm replicas: registration, the scenes' physics, start regions, the rubric read from the simulator."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from h2r_envs.bimanual.scene import TABLE_OFFSET
from h2r_envs.dualfranka.tasks import PARTICLES, SCALE_TOP
from h2r_envs.specs import suite_specs

FRANKA = [s.env_id for s in suite_specs("dualfranka")]
UR5E = [s.env_id for s in suite_specs("dualur5e")]
IDS = FRANKA + UR5E


def test_the_five_tasks_are_registered_with_a_front_and_two_wrist_cameras():
    assert FRANKA == ["h2r/DualFranka-PlaceToy-v0", "h2r/DualFranka-WeighSauce-v0", "h2r/DualFranka-SweepRubbish-v0"]
    assert UR5E == ["h2r/DualUR5e-PlaceBowl-v0", "h2r/DualUR5e-StackBlocks-v0"]
    for spec in [*suite_specs("dualfranka"), *suite_specs("dualur5e")]:
        assert spec.cameras == ("front", "left_wrist", "right_wrist") and spec.default_cameras == ("front",)
        assert spec.preset_overrides["paper"]["cameras"] == spec.cameras
        assert spec.preset_overrides["paper"]["n_demos"] == 300


@pytest.mark.parametrize("env_id", IDS)
def test_the_scene_steps_a_second_of_random_two_arm_actions_without_warnings(env_id):
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=3)
    robots = env.unwrapped.robosuite_env.robots
    assert len(robots) == 2 and env.action_space.shape == (14,)
    expected = "Robotiq85Gripper" if "UR5e" in env_id else "PandaGripper"
    assert {type(r.gripper["right"]).__name__ for r in robots} == {expected}
    rng = np.random.default_rng(3)
    for _ in range(20):  # 1 s at 20 Hz
        *_, info = env.step(rng.uniform(-1, 1, 14).astype(np.float32))
    assert info["physics_warnings"] == 0
    env.close()


def test_each_half_of_the_action_moves_its_own_arm():
    env = gym.make(UR5E[1], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    start = {arm: u.eef_pose(arm)[0] for arm in ("right", "left")}
    action = np.zeros(14, np.float32)
    action[2] = 1.0  # the right arm's +z
    for _ in range(5):
        env.step(action)
    assert u.eef_pose("right")[0][2] - start["right"][2] > 0.05
    assert abs(u.eef_pose("left")[0][2] - start["left"][2]) < 0.01
    assert start["right"][1] < 0 < start["left"][1], "right is robosuite's robot0, at -y"
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_parts_start_inside_their_regions_and_move_with_the_seed(env_id):
    env = gym.make(env_id, obs_mode="state")
    u = env.unwrapped
    rs, task = u.robosuite_env, u.task_spec.params
    starts = []
    for seed in range(4):
        env.reset(seed=seed)
        for p in task.parts:
            if p.start_in is not None:
                continue
            x_lo, x_hi, y_lo, y_hi = p.region
            rel = rs.part_pos(p.name) - TABLE_OFFSET
            assert x_lo - 1e-6 <= rel[0] <= x_hi + 1e-6 and y_lo - 1e-6 <= rel[1] <= y_hi + 1e-6, (p.name, rel)
            assert abs(rel[2] - p.rest_z) < 2e-3, f"{p.name} rests on the table"
        starts.append(u.privileged_state()[:6].copy())
    assert len({tuple(np.round(s, 6)) for s in starts}) == len(starts)
    env.close()


def _put(env, name: str, pos) -> None:
    rs = env.unwrapped.robosuite_env
    rs.sim.data.set_joint_qpos(rs.parts[name].joints[0], np.concatenate([pos, [1.0, 0.0, 0.0, 0.0]]))
    rs.sim.data.set_joint_qvel(rs.parts[name].joints[0], np.zeros(6))
    rs.sim.forward()


def test_place_bowl_is_read_from_the_two_bowls():
    env = gym.make(UR5E[0], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    blue = u.robosuite_env.part_pos("blue_bowl")
    assert not u.evaluate_state()["is_success"]
    _put(env, "green_bowl", blue + [0.01, 0.0, 0.006])
    assert u.evaluate_state()["is_success"]
    _put(env, "green_bowl", blue + [0.0, 0.0, 0.08])  # above it is not on it
    assert not u.evaluate_state()["is_success"]


def test_stack_blocks_needs_the_tower_in_order():
    env = gym.make(UR5E[1], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    red = u.robosuite_env.part_pos("red")
    _put(env, "yellow", red + [0.0, 0.0, 0.0475])
    _put(env, "blue", red + [0.0, 0.0, 0.0475 + 0.0425])
    info = u.evaluate_state()
    assert info["is_success"] and info["subgoals"]["yellow_on_red"] and info["subgoals"]["blue_on_yellow"]
    _put(env, "blue", red + [0.0, 0.0, 0.045])  # blue on red, yellow on blue: the wrong order
    _put(env, "yellow", red + [0.0, 0.0, 0.045 + 0.0425])
    assert not u.evaluate_state()["is_success"]


def test_place_toy_counts_the_toy_in_the_blue_box_only():
    env = gym.make(FRANKA[0], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    assert not u.evaluate_state()["is_success"], "it starts in the pink box"
    _put(env, "toy", rs.part_pos("blue_box") + [0.0, 0.0, 0.03])
    assert u.evaluate_state()["is_success"]


def test_the_scale_reads_what_rests_on_it_and_the_sauce_must_be_in_the_cup():
    env = gym.make(FRANKA[1], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    scale, cup_body = rs.part_pos("scale"), rs.part_body["cup"]
    cup_grams = float(rs.sim.model.body_subtreemass[cup_body]) * 1000
    assert u.evaluate_state()["scale_grams"] == 0.0
    _put(env, "cup", scale + [0.0, 0.0, SCALE_TOP])
    still = np.zeros(14, np.float32)
    for _ in range(10):
        *_, info = env.step(still)
    assert info["subgoals"]["cup_on_scale"] and not info["is_success"]
    assert info["scale_grams"] == pytest.approx(cup_grams, rel=0.05), "the touch sensor weighs the cup"
    cup = rs.part_pos("cup")
    for i in range(PARTICLES):
        _put(env, f"sauce{i}", cup + [0.012 * (i % 3 - 1), 0.012 * (i // 3 - 1), 0.015 + 0.016 * (i // 3)])
    for _ in range(10):
        *_, info = env.step(still)
    assert info["is_success"] and info["subgoals"]["poured"]
    assert info["scale_grams"] > cup_grams + 5, "the sauce adds to the reading"


def test_sweep_rubbish_needs_every_piece_on_the_dustpans_floor():
    env = gym.make(FRANKA[2], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    pan = u.robosuite_env.part_pos("dustpan")
    for i in range(3):
        _put(env, f"rubbish{i}", pan + [0.03 * (i - 1), 0.0, 0.011])
    assert u.evaluate_state()["subgoals"]["swept"] and u.evaluate_state()["is_success"]
    _put(env, "rubbish2", pan + [0.0, 0.09, 0.009])  # in front of the pan, on the table
    assert not u.evaluate_state()["is_success"]


def test_the_paper_preset_shows_the_policy_all_three_cameras_and_quick_the_front_one():
    from h2r_eval.presets import PRESETS

    spec = suite_specs("dualur5e")[0]
    assert PRESETS["paper"].for_task(spec).cameras == ("front", "left_wrist", "right_wrist")
    assert PRESETS["quick"].for_task(spec).cameras is None  # the task's default camera, front
    assert "cameras" not in PRESETS["quick"].for_task(spec).as_dict(), "run ids of presets without it stay put"
    assert PRESETS["paper"].for_task(spec).as_dict()["cameras"] == ("front", "left_wrist", "right_wrist")
