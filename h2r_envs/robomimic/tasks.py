"""Robomimic's Lift, MoveCan and Square on robosuite 1.5.1 (declarations only).

Each task names the robosuite env behind it, how to find its object in robosuite's model (the body
whose height the subgoals measure, the geoms a grasp must touch) and its subgoal rubric, computed
from an :class:`ObjectReadout` of the current step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from h2r_envs.specs import TaskSpec, register_task

CAMERAS = ("agentview", "robot0_eye_in_hand", "frontview", "birdview", "sideview", "robot0_robotview")
#: robosuite's model files the Panda tasks load (arena, robot, gripper, mount, objects, textures).
ASSETS = tuple(f"robosuite:models/assets/{p}" for p in (
    "arenas", "robots/panda", "grippers/panda_gripper.xml", "grippers/meshes/panda_gripper", "bases", "objects",
    "textures"))
#: The paper's protocol for Robomimic: BC 200 epochs, 200 rollouts (its numbers are multiples of
#: 0.5%), robomimic's 200 proficient-human demos per task and its 84x84 frames; on a CPU (``quick``)
#: frames stay at robomimic's 84 and the encoder sees 112. ``quick``'s demos, epochs and rollouts
#: come from the oracle-state calibration in docs/VALIDITY.md: with 15 demos and 100 epochs (~250
#: optimiser steps on Lift) the ceiling lifts the cube 6/12; with 50 demos it lifts it 25/25 and
#: moves the can 18/25 at 1,000 epochs (Square stays at 8/25: not yet valid).
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {
    "paper": {"n_eval_episodes": 200, "n_demos": 200, "image_size": 84, "training": {"per-step": {"epochs": 200}}},
    "quick": {"image_size": 84, "encoder_input_size": 112, "n_demos": 50, "n_eval_episodes": 25,
              "training": {"per-step": {"epochs": 1000}}},
}


@dataclass(frozen=True)
class ObjectReadout:
    """What the subgoals of a step are computed from."""

    success: bool
    """robosuite's ``_check_success``."""
    grasped: bool
    """The gripper holds the task object (robosuite's ``_check_grasp``)."""
    z: float
    """The object's world height (m)."""
    height: float
    """The object's height above where it was placed at the start of the episode (m)."""


@dataclass(frozen=True)
class RobomimicTask:
    """The robosuite side of one task."""

    robosuite_env: str
    """robosuite env name (``PickPlaceCan``)."""
    object_body: Callable[[Any], int]
    """robosuite env -> body id of the task object."""
    object_geoms: Callable[[Any], Any]
    """robosuite env -> the geoms (or model) a grasp of the object must touch."""
    subgoals: Callable[[ObjectReadout, Any], dict[str, bool]]
    """The rubric of one step, from the readout and the robosuite env."""


def _declare(task: str, instruction: str, sim: RobomimicTask, subgoals: tuple[str, ...],
             cameras: tuple[str, ...] = CAMERAS) -> TaskSpec:
    return register_task(TaskSpec(
        env_id=f"h2r/Robomimic-{task}-v0",
        suite="robomimic",
        task=task,
        entry_point="h2r_envs.robomimic.env:RobomimicEnv",
        expert=f"h2r_envs.robomimic.expert:{task}Expert",
        simulator=f"robosuite 1.5.1 `{sim.robosuite_env}` (Panda, OSC pose)",
        cameras=cameras,
        default_cameras=("agentview", "robot0_eye_in_hand"),
        max_episode_steps=400,  # robomimic's rollout horizon
        instruction=instruction,
        subgoals=subgoals,
        assets=ASSETS,
        preset_overrides=PRESET_OVERRIDES,
        datasets=("robomimic",),
        tags=("sim", "robosuite", "benchmarking"),
        params=sim,
    ))


def _lift_subgoals(r: ObjectReadout, rs) -> dict[str, bool]:
    # the cube rests ~2 cm above the table; robosuite's success is 4 cm
    return {"grasped": r.grasped, "lifted": r.z - rs.table_offset[2] > 0.03}


def _movecan_subgoals(r: ObjectReadout, rs) -> dict[str, bool]:
    return {"grasped": r.grasped, "can_picked": r.grasped and r.height > 0.05}


def _square_subgoals(r: ObjectReadout, rs) -> dict[str, bool]:
    return {"grasped": r.grasped, "nut_lifted": r.grasped and r.height > 0.03, "nut_on_peg": r.success}


LIFT = _declare("Lift", "lift the cube", RobomimicTask(
    "Lift", object_body=lambda rs: rs.cube_body_id, object_geoms=lambda rs: rs.cube, subgoals=_lift_subgoals),
    ("grasped", "lifted"))
MOVE_CAN = _declare("MoveCan", "move the can into its bin", RobomimicTask(
    "PickPlaceCan", object_body=lambda rs: rs.obj_body_id["Can"],
    object_geoms=lambda rs: [g for o in rs.objects for g in o.contact_geoms], subgoals=_movecan_subgoals),
    ("grasped", "can_picked"), cameras=tuple(c for c in CAMERAS if c != "sideview"))  # PickPlace has no sideview
SQUARE = _declare("Square", "put the square nut onto the square peg", RobomimicTask(
    "NutAssemblySquare", object_body=lambda rs: rs.obj_body_id["SquareNut"],
    object_geoms=lambda rs: [g for n in rs.nuts for g in n.contact_geoms], subgoals=_square_subgoals),
    ("grasped", "nut_lifted", "nut_on_peg"))
