"""CortexBench's MetaWorld tasks (declarations only): the paper's Assembly, ButtonPress, Hammer, and the
rest of CortexBench's MetaWorld list, BinPicking and DrawerOpen (``extended``: run when named, so a bare
``--suite cortexbench`` stays the paper's three).

Each task names its MetaWorld v3 env, the scripted MetaWorld policy its expert runs, and which
MetaWorld ``info`` entries become the boolean subgoals of the rubric (entry, threshold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from h2r_envs.specs import TaskSpec, register_task

CAMERAS = ("corner", "corner2", "corner3", "corner4", "topview", "gripperPOV", "behindGripper")

#: ``quick`` on CortexBench, calibrated by ``h2r-eval validate`` (docs/VALIDITY.md): BC's 100 epochs
#: over 15 short demos are ~500 optimiser steps, where the privileged-state ceiling hammers 12/25;
#: at 400 epochs (~1,900 steps) it hammers 24/25. Successful rollouts end by step 115 (the expert's
#: by ~90), so 200 steps instead of 500 lose no success and make a failing rollout 2.5x cheaper,
#: which pays for 50 evaluation episodes. ``paper`` keeps CortexBench's 25 rollouts of 500 steps.
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {"quick": {"n_eval_episodes": 50, "max_episode_steps": 200, "training": {"per-step": {"epochs": 400}}}}


@dataclass(frozen=True)
class MetaWorldTask:
    """The MetaWorld side of one task."""

    env_name: str
    """MetaWorld v3 env name (``assembly-v3``)."""
    policy: str
    """Class in ``metaworld.policies`` that the expert runs."""
    subgoals: tuple[tuple[str, str, float], ...]
    """``(subgoal, MetaWorld info entry, threshold)``: the subgoal is true when the entry >= threshold."""


def _declare(task: str, instruction: str, world: MetaWorldTask, *, extended: bool = False) -> TaskSpec:
    return register_task(TaskSpec(
        env_id=f"h2r/CortexBench-{task}-v0",
        suite="cortexbench",
        task=task,
        entry_point="h2r_envs.cortexbench.env:CortexBenchEnv",
        expert="h2r_envs.cortexbench.expert:MetaWorldExpert",
        simulator=f"MetaWorld `{world.env_name}`",
        cameras=CAMERAS,
        default_cameras=("corner2",),
        max_episode_steps=500,
        instruction=instruction,
        subgoals=tuple(name for name, _, _ in world.subgoals),
        assets=("metaworld:assets",),
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "metaworld", "benchmarking") + (("extended",) if extended else ()),
        extended=extended,
        params=world,
    ))


ASSEMBLY = _declare("Assembly", "put the ring onto the peg", MetaWorldTask(
    "assembly-v3", "SawyerAssemblyV3Policy", (("reached", "near_object", 0.99), ("grasped", "grasp_success", 0.5))))
BUTTON_PRESS = _declare("ButtonPress", "press the button down from the top", MetaWorldTask(
    "button-press-topdown-v3", "SawyerButtonPressTopdownV3Policy",
    (("reached", "near_object", 0.5), ("gripper_closed", "grasp_success", 0.5))))
HAMMER = _declare("Hammer", "hammer the nail into the wall", MetaWorldTask(
    "hammer-v3", "SawyerHammerV3Policy", (("reached", "near_object", 0.99), ("grasped", "grasp_success", 0.5))))
BIN_PICKING = _declare("BinPicking", "move the cube from one bin into the other", MetaWorldTask(
    "bin-picking-v3", "SawyerBinPickingV3Policy", (("reached", "near_object", 0.99), ("grasped", "grasp_success", 0.5))),
    extended=True)
DRAWER_OPEN = _declare("DrawerOpen", "pull the drawer open", MetaWorldTask(
    "drawer-open-v3", "SawyerDrawerOpenV3Policy", (("reached", "near_object", 0.5), ("half_open", "in_place_reward", 0.5))),
    extended=True)
