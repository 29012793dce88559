"""The UR5e + LEAP hand replicas: the hand model, its mounting, the 22-D action, the rubric read from the simulator."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from h2r_envs.specs import suite_specs
from h2r_envs.ur5gripper.scene import TABLE_OFFSET
from h2r_envs.ur5leap.hand import JOINTS, OPEN_POSTURE, asset_path, joint_targets

IDS = [s.env_id for s in suite_specs("ur5leap")]
#: The LEAP hand's joint ranges (rad) as its public description gives them (the table in the asset README).
PUBLISHED = {"mcp": (-0.314, 2.23), "rot": (-1.047, 1.047), "pip": (-0.506, 1.885), "dip": (-0.366, 2.042),
             "th_cmc": (-0.349, 2.094), "th_axl": (-0.349, 2.094), "th_mcp": (-0.47, 2.443), "th_ipl": (-1.34, 1.88)}


def test_the_three_tasks_are_registered_with_one_third_person_camera():
    assert IDS == ["h2r/UR5Leap-GraspChicken-v0", "h2r/UR5Leap-StandCup-v0", "h2r/UR5Leap-OpenBox-v0"]
    for spec in suite_specs("ur5leap"):
        assert spec.cameras == ("front",)
    assert suite_specs("ur5leap")[2].subgoals == ("contact_location_reached", "lid_open")


def test_the_hand_has_sixteen_joints_with_the_published_ranges_and_one_actuator_each():
    model = mujoco.MjModel.from_xml_path(asset_path())
    assert model.njnt == 16 and model.nu == 16 and len(JOINTS) == 16
    for name in JOINTS:
        j = model.joint(name)
        lo, hi = PUBLISHED[name] if name.startswith("th_") else PUBLISHED[name.split("_")[1]]
        assert tuple(np.round(j.range, 3)) == (lo, hi), name
        act = model.actuator(f"{name}_act")
        assert tuple(np.round(act.ctrlrange, 3)) == (lo, hi) and model.actuator_trnid[act.id, 0] == j.id
    # fingers 45 mm apart
    ys = [model.body(f"{f}_base").pos[1] for f in ("if", "mf", "rf")]
    assert np.allclose(np.diff(ys), -0.045)


def test_posture_targets_map_onto_each_joint_range():
    lo, hi = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    assert np.allclose(joint_targets(np.array([0.0, 2.0]), lo, hi), [0.0, 1.0])
    assert np.allclose(joint_targets(np.array([-5.0, 0.5]), lo, hi), [-1.0, -0.5])


def test_the_hand_on_the_ur5e_starts_open_without_self_contact():
    env = gym.make(IDS[0], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    assert type(rs.robots[0].gripper["right"]).__name__ == "LeapHand"
    assert env.action_space.shape == (22,) and u.agent_pos().shape == (23,)
    assert np.allclose(u.agent_pos()[7:], OPEN_POSTURE, atol=1e-6)
    model = rs.sim.model
    hand = set(rs.robots[0].gripper["right"].contact_geoms)
    arm = set(rs.robots[0].robot_model.contact_geoms)
    for c in rs.sim.data.contact[: rs.sim.data.ncon]:
        names = {model.geom_id2name(c.geom1), model.geom_id2name(c.geom2)}
        assert not (names <= hand | arm), f"self-contact at the open posture: {names}"
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_the_scene_steps_a_second_of_random_actions_without_warnings(env_id):
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        *_, info = env.step(rng.uniform(-1, 1, 22).astype(np.float32))
    assert info["physics_warnings"] == 0
    env.close()


def _put(env, name: str, centre, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    rs = env.unwrapped.robosuite_env
    rs.sim.data.set_joint_qpos(rs.cubes[name].joints[0], np.concatenate([centre, quat]))
    rs.sim.forward()


def test_the_chicken_counts_in_the_bowl_only_inside_it():
    env = gym.make(IDS[0], obs_mode="state")
    env.reset(seed=0)
    rs = env.unwrapped.robosuite_env
    bowl = rs.fixture_pose("bowl")[0]
    _put(env, "chicken", bowl + [0.0, 0.0, 0.005])
    assert env.unwrapped.evaluate_state()["is_success"]
    _put(env, "chicken", bowl + [0.12, 0.0, 0.0])
    assert not env.unwrapped.evaluate_state()["is_success"]


def test_the_cup_starts_lying_and_counts_upright_only_base_down():
    env = gym.make(IDS[1], obs_mode="state")
    env.reset(seed=0)
    rs = env.unwrapped.robosuite_env
    assert abs(rs.cube_rot("cup")[2, 2]) < 0.05, "lying on its side"
    assert not env.unwrapped.evaluate_state()["is_success"]
    at = rs.cube_pos("cup") * [1, 1, 0] + [0.0, 0.0, TABLE_OFFSET[2] + 0.046]
    _put(env, "cup", at)
    info = env.unwrapped.evaluate_state()
    assert info["is_success"] and info["subgoals"]["upright"]
    _put(env, "cup", at, quat=(0.0, 1.0, 0.0, 0.0))  # upside down
    assert not env.unwrapped.evaluate_state()["is_success"]


def test_the_box_starts_shut_and_counts_open_past_upright():
    env = gym.make(IDS[2], obs_mode="state")
    env.reset(seed=0)
    u = env.unwrapped
    rs = u.robosuite_env
    assert abs(rs.hinge_angle()) < 1e-6 and not u.evaluate_state()["is_success"]
    rs.sim.data.qpos[rs.hinge_qpos] = 1.2
    rs.sim.forward()
    assert not u.evaluate_state()["is_success"]
    rs.sim.data.qpos[rs.hinge_qpos] = 1.7
    rs.sim.forward()
    info = u.evaluate_state()
    assert info["is_success"] and info["subgoals"]["lid_open"]
