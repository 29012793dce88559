"""The Franka Kitchen suite: R3M's five kitchen tasks (declarations only).

Each task is one element of gymnasium-robotics' ``FrankaKitchen-v1`` (``tasks_to_complete=[element]``),
scored by that env's own fact: the element's joints within ``BONUS_THRESH`` (0.3) of their goal.
R3M's names: ``kitchen_sdoor_open`` (SlideCabinet), ``kitchen_micro_open`` (Microwave),
``kitchen_ldoor_open`` (HingeCabinet), ``kitchen_light_on`` (LightSwitch), ``kitchen_knob1_on``
(BottomBurner: the bottom-left burner's knob).
"""

from __future__ import annotations

from dataclasses import dataclass

from h2r_envs.specs import TaskSpec, register_task

CAMERAS = ("default", "left", "right")

#: ``quick`` on the kitchen: BC on ``oracle-state`` at the generic ``quick`` (15 demos, 100 epochs,
#: ~300-600 optimiser steps) opens 0-42% of 12; at 30 demos and 400 epochs (2,000-4,800 steps) 0-83%
#: (docs/VALIDITY.md). 25 evaluation episodes (the demos are short: 39-101 steps).
PRESET_OVERRIDES = {"quick": {"n_demos": 30, "n_eval_episodes": 25, "training": {"per-step": {"epochs": 400}}}}


@dataclass(frozen=True)
class KitchenTask:
    """The kitchen side of one task."""

    element: str
    """gymnasium-robotics' task name (``"slide cabinet"``): its joints and goal define success."""
    handle: str
    """The model's site on the part the hand moves (``slide_site``)."""
    joint: str
    """The joint that element's goal moves most (``slide_cabinet``)."""


def _declare(task: str, instruction: str, kitchen: KitchenTask) -> TaskSpec:
    return register_task(TaskSpec(
        env_id=f"h2r/Kitchen-{task}-v0",
        suite="kitchen",
        task=task,
        entry_point="h2r_envs.kitchen.env:KitchenEnv",
        expert=f"h2r_envs.kitchen.expert:{task}Expert",
        simulator=f"gymnasium-robotics 1.4.2 `FrankaKitchen-v1`, element `{kitchen.element}`",
        cameras=CAMERAS,
        default_cameras=("default",),
        max_episode_steps=200,
        instruction=instruction,
        subgoals=("reached", "moving"),
        assets=("gymnasium_robotics:envs/assets/kitchen_franka",),
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "gymnasium-robotics", "benchmarking"),
        params=kitchen,
    ))


SLIDE_CABINET = _declare("SlideCabinet", "slide the cabinet door open",
                         KitchenTask("slide cabinet", "slide_site", "slide_cabinet"))
MICROWAVE = _declare("Microwave", "open the microwave", KitchenTask("microwave", "microhandle_site", "microwave"))
HINGE_CABINET = _declare("HingeCabinet", "open the hinged cabinet door",
                         KitchenTask("hinge cabinet", "hinge_site2", "right_hinge_cabinet"))
LIGHT_SWITCH = _declare("LightSwitch", "switch the light on", KitchenTask("light switch", "light_site", "light_switch"))
BOTTOM_BURNER = _declare("BottomBurner", "turn the bottom-left burner's knob",
                         KitchenTask("bottom burner", "knob2_site", "knob_Joint_2"))
