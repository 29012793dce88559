"""CloseBox, CloseLaptopLid and ToiletSeatDown: RLBench's tasks re-made in MuJoCo (declarations only).

These are **re-makes**, not RLBench: RLBench runs on CoppeliaSim, which the package registries do not
serve. What carries over are RLBench's facts -- the task, its success condition (RLBench's
``JointCondition``: the hinge has moved more than a threshold from where the episode started), the
object's yaw range (``base_rotation_bounds``), the five cameras -- and the two action modes. The
objects are our own MJCF models of primitives (``h2r_envs/assets/rlbench``, see its README); the
arm is robosuite's Panda with its OSC pose controller. Numbers do not transfer to RLBench's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from h2r_envs.specs import DemoDensity, TaskSpec, register_task

#: RLBench's cameras, ours by the same names (``wrist`` is robosuite's eye-in-hand camera).
CAMERAS = ("front", "wrist", "left_shoulder", "right_shoulder", "overhead")
ACTION_MODES = ("keyframe", "delta")
#: The most keyframe actions an episode may take (RLBench's keyframe demos of these tasks have 4-12).
KEYFRAME_HORIZON = 25
#: Control steps (20 Hz) a delta-mode episode may take.
DELTA_HORIZON = 400
ASSETS = ("h2r_envs:assets/rlbench",) + tuple(f"robosuite:models/assets/{p}" for p in (
    "arenas", "robots/panda", "grippers/panda_gripper.xml", "grippers/meshes/panda_gripper", "bases", "textures"))
#: The paper's RLBench protocol: Diffusion Policy on sparse keyframe demos, 128x128 frames.
#: The paper trains on keyframes (``sparse``, the env's default action mode); ``dense`` records and acts
#: at every control step.
DEMO_DENSITIES = {"sparse": DemoDensity({"action_mode": "keyframe"}, "sparse demos (keyframes)"),
                  "dense": DemoDensity({"action_mode": "delta"}, "dense demos (delta actions)")}
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {
    "paper": {"n_eval_episodes": 20, "image_size": 128},  # DP 800 epochs: h2r_eval/presets.py
    # (quick's DP trains 40 epochs here: h2r_eval/presets.py)
    "quick": {"n_demos": 30, "n_eval_episodes": 25, "image_size": 96, "encoder_input_size": 112},
    # the dense expert needs ~170 control steps (keyframe episodes stop at KEYFRAME_HORIZON anyway)
    "smoke": {"max_episode_steps": 200},
}


@dataclass(frozen=True)
class HingedTask:
    """One articulated object on the table and the rubric of closing it."""

    asset: str
    """MJCF file under ``h2r_envs/assets/rlbench``."""
    part: str
    """The moving part (``lid``, ``screen``, ``seat``): subgoal names are built from it."""
    part_body: str
    """The MJCF body of the moving part."""
    success_delta: float
    """RLBench's ``JointCondition`` threshold (rad): success once the hinge moved this far from its start."""
    center: tuple[float, float]
    """Where the object's origin sits relative to the table's centre (m, x away from the robot)."""
    xy_range: tuple[float, float]
    """Uniform placement noise around ``center`` (+- m)."""
    yaw_range: float
    """Uniform yaw around the vertical (+- rad), RLBench's ``base_rotation_bounds``."""
    tab_radius: float
    """Distance of the part's push tab from the hinge axis (m), read by the expert."""


def _declare(task: str, instruction: str, sim: HingedTask) -> TaskSpec:
    part = sim.part
    return register_task(TaskSpec(
        env_id=f"h2r/RLBench-{task}-v0",
        suite="rlbench",
        task=task,
        entry_point="h2r_envs.rlbench.env:RLBenchEnv",
        expert="h2r_envs.rlbench.expert:HingeCloseExpert",
        simulator="MuJoCo re-make of RLBench on robosuite 1.5.1 (Panda, OSC pose; not CoppeliaSim)",
        cameras=CAMERAS,
        default_cameras=("front",),
        max_episode_steps=DELTA_HORIZON,  # keyframe mode truncates itself at KEYFRAME_HORIZON
        instruction=instruction,
        subgoals=(f"{part}_touched", f"{part}_half_closed", "closed"),
        assets=ASSETS,
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "robosuite", "rlbench", "remake"),
        demo_densities=DEMO_DENSITIES,
        params=sim,
    ))


CLOSE_BOX = _declare("CloseBox", "close box", HingedTask(
    "box.xml", "lid", "lid", success_delta=2.6, center=(-0.08, 0.0), xy_range=(0.05, 0.15), yaw_range=math.pi / 8,
    tab_radius=0.13))
CLOSE_LAPTOP_LID = _declare("CloseLaptopLid", "close laptop lid", HingedTask(
    "laptop.xml", "screen", "screen", success_delta=1.79, center=(-0.08, 0.0), xy_range=(0.05, 0.15), yaw_range=math.pi / 8,
    tab_radius=0.14))
TOILET_SEAT_DOWN = _declare("ToiletSeatDown", "toilet seat down", HingedTask(
    "toilet.xml", "seat", "seat", success_delta=1.7, center=(-0.1, 0.0), xy_range=(0.05, 0.15), yaw_range=math.pi / 8,
    tab_radius=0.19))
