"""Simulated replicas of the paper's UR5e + LEAP hand tasks (declarations only).

Not the real set-ups: the tasks and the rubric of the paper's sub-goal table follow the paper's real
UR5 + LEAP tasks; the hand is our 16-DoF MJCF from the LEAP hand's published kinematics
(``h2r_envs/assets/leap_hand``), on robosuite's ``UR5e`` with its OSC pose controller, in the
tabletop scene of the UR5 gripper replicas; the chicken, the cup and the box are our MJCF
(``h2r_envs/assets/ur5leap``). Objects start uniformly in per-task regions.
"""

from __future__ import annotations

import math
from typing import Any

from h2r_envs.specs import TaskSpec, register_task
from h2r_envs.ur5gripper.tasks import Cube, Readout, TabletopTask, in_bowl, lid_angle, picked_up

CAMERAS = ("front",)  # the real set-up's one third-person camera (the UR5e's wrist camera looks into the hand)
ASSETS = (*(f"robosuite:models/assets/{p}" for p in ("arenas", "robots/ur5e", "bases", "textures")),
          "h2r_envs:assets/leap_hand", "h2r_envs:assets/ur5leap", "h2r_envs:assets/ur5gripper/bowl.xml")
#: The paper's protocol for its LEAP tasks: 50 demos, DP / ACT 3,000 epochs, 20 rollouts (we run 50).
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {
    "paper": {"n_demos": 50, "n_eval_episodes": 50, "image_size": 128,
              "training": {"chunked": {"epochs": 3000}}},
    # (quick's ACT trains 60 epochs here: a calibration of one policy, in h2r_eval/presets.py)
    "quick": {"n_demos": 30, "n_eval_episodes": 25, "image_size": 96, "encoder_input_size": 112},
    "smoke": {"max_episode_steps": 30},
}
#: The cup counts as upright within this angle of vertical (rad).
UPRIGHT = math.radians(15)
#: The lid counts as open past this hinge angle (rad; upright is pi/2, its stop 1.8).
LID_OPEN = 1.5


def _upright(r: Readout, t: TabletopTask) -> bool:
    cup = t.cube(t.target)
    resting = r.cubes[t.target][2] - r.table_z - cup.rest_upright < 0.01
    return float(r.up[t.target][2]) > math.cos(UPRIGHT) and resting and not r.grasped[t.target]


def _declare(task: str, instruction: str, sim: TabletopTask, subgoals: tuple[str, ...], steps: int) -> TaskSpec:
    return register_task(TaskSpec(
        env_id=f"h2r/UR5Leap-{task}-v0",
        suite="ur5leap",
        task=task,
        entry_point="h2r_envs.ur5leap.env:UR5LeapEnv",
        expert=f"h2r_envs.ur5leap.expert:{task}Expert",
        simulator="robosuite 1.5.1 `UR5e` (OSC pose) + our 16-DoF LEAP hand MJCF, our tabletop scene",
        cameras=CAMERAS,
        default_cameras=("front",),
        max_episode_steps=steps,
        instruction=instruction,
        subgoals=subgoals,
        assets=ASSETS,
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "robosuite", "real-replica", "ur5", "dexterous"),
        params=sim,
    ))


GRASP_CHICKEN = _declare("GraspChicken", "put the toy chicken into the bowl", TabletopTask(
    cubes=(Cube("chicken", 0.001, (0.96, 0.82, 0.18), (-0.12, 0.02, -0.22, -0.08), asset="ur5leap/chicken.xml", yaw_order=1),),
    fixtures={"bowl": (-0.10, 0.02, 0.10, 0.20)}, target="chicken", yaw_range=math.pi / 6,
    subgoals=lambda r, t: {"picked_up": picked_up(r, t), "placed_in_bowl": in_bowl(r, t.target)},
    success=lambda r, t: in_bowl(r, t.target), hand_grasp=True),
    ("picked_up", "placed_in_bowl"), 250)
STAND_CUP = _declare("StandCup", "stand the fallen cup upright", TabletopTask(
    cubes=(Cube("cup", 0.038, (0.2, 0.55, 0.85), (-0.10, 0.04, -0.12, 0.12), asset="ur5leap/cup.xml", lying=True,
                rest_upright=0.046, yaw_order=0),),
    fixtures={}, target="cup", yaw_range=math.pi / 6,
    subgoals=lambda r, t: {"picked_up": picked_up(r, t), "upright": _upright(r, t)}, success=_upright,
    hand_grasp=True),
    ("picked_up", "upright"), 250)
OPEN_BOX = _declare("OpenBox", "open the box", TabletopTask(
    cubes=(), fixtures={"box": (0.12, 0.19, -0.08, 0.04)}, target="", yaw_range=math.pi / 12,
    subgoals=lambda r, t: {"contact_location_reached": r.lid_touched, "lid_open": lid_angle(r) > LID_OPEN},
    success=lambda r, t: lid_angle(r) > LID_OPEN, asset_dir="ur5leap", lid_open_at_start=False, hand_grasp=True,
    front_camera=((0.42, 0.42, 0.45), (0.04, -0.04, 0.04))),
    ("contact_location_reached", "lid_open"), 250)
