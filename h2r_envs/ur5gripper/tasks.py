"""Simulated replicas of the paper's UR5e + Robotiq 2F-85 tasks (declarations only).

Not the real set-ups: the tasks (what is grasped, where it goes, the rubric of the paper's sub-goal
table) follow the paper's real UR5 tasks; the scene is ours -- robosuite's ``UR5e`` with its default
``Robotiq85Gripper`` and OSC pose controller at a table, robosuite box primitives as cubes, our own
bowl and hinged box (``h2r_envs/assets/ur5gripper``). Objects start uniformly in per-task regions
(the paper's protocol: "objects initialised uniformly in predefined regions").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.specs import TaskSpec, register_task

CAMERAS = ("front", "wrist")
#: robosuite's model files the scenes load (arena, robot, gripper, mount, textures), then ours.
ASSETS = (*(f"robosuite:models/assets/{p}" for p in (
    "arenas", "robots/ur5e", "grippers/robotiq_gripper_85.xml", "grippers/meshes/robotiq_85_gripper", "bases",
    "textures")), "h2r_envs:assets/ur5gripper")
#: The paper's protocol for its UR5 gripper tasks: 30 demos, DP / ACT 300 epochs, 20 rollouts (we
#: run 50 for tighter intervals), one camera.
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {
    "paper": {"n_demos": 30, "n_eval_episodes": 50, "image_size": 128,
              "training": {"chunked": {"epochs": 300}}},
    "quick": {"n_demos": 30, "n_eval_episodes": 25, "image_size": 96, "encoder_input_size": 112},
    "smoke": {"max_episode_steps": 30},
}
#: Gripper-to-table clearance the rubric calls "picked up" (m above where the cube started).
PICKED_UP = 0.03
#: Inner radius of the bowl (m) and its rim above its base (m), from bowl.xml.
BOWL_INNER, BOWL_RIM = 0.068, 0.054
#: The lid counts as shut below this hinge angle (rad; it starts at 1.8).
LID_SHUT = 0.1

Region = tuple[float, float, float, float]
"""``(x_lo, x_hi, y_lo, y_hi)`` relative to the table's top centre (m), +x away from the robot."""


@dataclass(frozen=True)
class Cube:
    """One movable object of a task: a cube (robosuite's ``BoxObject``) or one of our MJCF objects."""

    name: str
    half: float
    """Half its side (m); for an MJCF object, the height of its origin above the table when it rests."""
    rgba: tuple[float, float, float]
    region: Region
    """Where it starts; a cube in the box starts at the box's centre instead, within ``region`` of it."""
    asset: str | None = None
    """An MJCF file under ``h2r_envs/assets`` (``ur5leap/chicken.xml``) with a free joint; ``None``: a cube."""
    lying: bool = False
    """Starts on its side: turned 90 degrees about the horizontal x axis before its yaw."""
    rest_upright: float | None = None
    """Height (m) of its origin above the table when it stands upright (for one that starts lying)."""
    yaw_order: int = 4
    """How many headings about its vertical axis look the same: its yaw enters the state as ``(sin, cos)``
    of this times the yaw (a cube 4; 0: it has none to show, its tilt carries its axis)."""


@dataclass(frozen=True)
class Readout:
    """What the rubric of a step is computed from."""

    cubes: dict[str, np.ndarray]
    """Cube centres (world, m)."""
    up: dict[str, np.ndarray]
    """Each movable object's local z axis in the world (its "up")."""
    lifted: dict[str, float]
    """How far (m) each cube is above where it started."""
    grasped: dict[str, bool]
    table_z: float
    """The table top's height (world, m)."""
    bowl: np.ndarray | None
    """The bowl's base centre (world), if the task has one."""
    lid_angle: float | None
    """The box lid's hinge angle (rad, 0 = shut), if the task has a box."""
    lid_touched: bool = False
    """The hand or gripper touches the box lid."""


@dataclass(frozen=True)
class TabletopTask:
    """The robosuite side of one task."""

    cubes: tuple[Cube, ...]
    fixtures: dict[str, Region]
    """Our MJCF fixtures (``bowl``, ``box``) and the region each starts in."""
    target: str
    """The cube the arm moves."""
    yaw_range: float
    """Cubes and fixtures are turned uniformly within +- this (rad)."""
    subgoals: Callable[[Readout, TabletopTask], dict[str, bool]]
    success: Callable[[Readout, TabletopTask], bool]
    asset_dir: str = "ur5gripper"
    """Where the fixtures' MJCF files are (under ``h2r_envs/assets``): ``<fixture>.xml``."""
    lid_open_at_start: bool = True
    """The box lid starts open (at its upper limit) or shut."""
    front_camera: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    """The ``front`` camera's (position, look-at point) relative to the table's top centre (m); ``None``:
    the scene's default."""
    hand_grasp: bool = False
    """A hand holds an object when it touches it and the object is off the table (robosuite's grasp
    check asks for both pads of a two-finger gripper)."""

    def cube(self, name: str) -> Cube:
        return next(c for c in self.cubes if c.name == name)


def lid_angle(r: Readout) -> float:
    """The lid's hinge angle of a task that has a lid."""
    if r.lid_angle is None:
        raise ValueError("this task has no lid")
    return r.lid_angle


def in_bowl(r: Readout, name: str) -> bool:
    """The cube rests inside the bowl's wall and below its rim, not held."""
    c = r.cubes[name]
    if r.bowl is None:
        raise ValueError("this task has no bowl")
    return (float(np.linalg.norm(c[:2] - r.bowl[:2])) < BOWL_INNER - 0.01 and c[2] - r.bowl[2] < BOWL_RIM
            and not r.grasped[name])


def picked_up(r: Readout, t: TabletopTask) -> bool:
    """The target is held :data:`PICKED_UP` above where it started (the rubric's "pick up")."""
    return r.grasped[t.target] and r.lifted[t.target] > PICKED_UP


def _pick_cube_subgoals(r: Readout, t: TabletopTask) -> dict[str, bool]:
    return {"picked_up": picked_up(r, t), "placed_in_bowl": in_bowl(r, t.target)}


def _stacked(r: Readout, t: TabletopTask) -> bool:
    top, base = t.cubes[0], t.cubes[1]
    d = r.cubes[top.name] - r.cubes[base.name]
    return (float(np.linalg.norm(d[:2])) < base.half and abs(d[2] - top.half - base.half) < 0.01
            and not r.grasped[top.name])


def _stack_subgoals(r: Readout, t: TabletopTask) -> dict[str, bool]:
    return {"picked_up": picked_up(r, t), "stacked": _stacked(r, t)}


def _close_box_subgoals(r: Readout, t: TabletopTask) -> dict[str, bool]:
    return {"picked_up": picked_up(r, t), "placed_in_bowl": in_bowl(r, t.target), "lid_closed": lid_angle(r) < LID_SHUT}


def _declare(task: str, instruction: str, sim: TabletopTask, subgoals: tuple[str, ...]) -> TaskSpec:
    return register_task(TaskSpec(
        env_id=f"h2r/UR5Gripper-{task}-v0",
        suite="ur5gripper",
        task=task,
        entry_point="h2r_envs.ur5gripper.env:UR5GripperEnv",
        expert=f"h2r_envs.ur5gripper.expert:{task}Expert",
        simulator="robosuite 1.5.1 `UR5e` + `Robotiq85Gripper` (OSC pose), our tabletop scene",
        cameras=CAMERAS,
        default_cameras=("front",),
        max_episode_steps=400 if task == "CloseBox" else 200,
        instruction=instruction,
        subgoals=subgoals,
        assets=ASSETS,
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "robosuite", "real-replica", "ur5"),
        params=sim,
    ))


RED, BLUE, YELLOW, GREEN = (0.8, 0.12, 0.1), (0.1, 0.25, 0.85), (0.95, 0.8, 0.1), (0.15, 0.6, 0.2)

PICK_CUBE = _declare("PickCube", "put the cube into the bowl", TabletopTask(
    cubes=(Cube("cube", 0.02, RED, (-0.12, 0.02, -0.22, -0.06)),),
    fixtures={"bowl": (-0.10, 0.04, 0.08, 0.20)}, target="cube", yaw_range=math.pi / 4,
    subgoals=_pick_cube_subgoals, success=lambda r, t: in_bowl(r, t.target)),
    ("picked_up", "placed_in_bowl"))
STACK = _declare("Stack", "stack the blue cube on the yellow cube", TabletopTask(
    cubes=(Cube("blue", 0.02, BLUE, (-0.12, 0.02, -0.22, -0.06)), Cube("yellow", 0.025, YELLOW, (-0.10, 0.04, 0.06, 0.20))),
    fixtures={}, target="blue", yaw_range=math.pi / 4, subgoals=_stack_subgoals, success=_stacked),
    ("picked_up", "stacked"))
CLOSE_BOX = _declare("CloseBox", "take the cube out of the box, put it into the bowl and close the box", TabletopTask(
    cubes=(Cube("cube", 0.02, GREEN, (-0.015, 0.015, -0.015, 0.015)),),
    fixtures={"box": (-0.14, -0.06, -0.20, -0.12), "bowl": (-0.12, 0.0, 0.10, 0.20)}, target="cube",
    yaw_range=math.pi / 12, subgoals=_close_box_subgoals,
    success=lambda r, t: in_bowl(r, t.target) and lid_angle(r) < LID_SHUT),
    ("picked_up", "placed_in_bowl", "lid_closed"))
