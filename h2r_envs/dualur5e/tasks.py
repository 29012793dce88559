"""Simulated replicas of the paper's dual-arm UR5e tasks (declarations only).

Not the real set-ups: the tasks (what is moved, where it goes) follow the paper's two dual-UR5e
tasks; the scene is ours -- two robosuite ``UR5e`` arms with their default ``Robotiq85Gripper``\\ s
and OSC pose controllers side by side at a table (robosuite's ``parallel`` two-arm layout), robosuite
box primitives as blocks, our own bowls (``h2r_envs/assets/bimanual``). Objects start uniformly in
per-task regions. The paper ran these tasks with a UVA policy, which this harness does not have
(its ``uva_backbone`` table stays unsupported); they run with DP and ACT here.
"""

from __future__ import annotations

import math

from h2r_envs.bimanual.layout import LIFTED, BimanualTask, Part, Readout, declare, inside
from h2r_envs.specs import TaskSpec

SIMULATOR = "robosuite 1.5.1 two `UR5e` + `Robotiq85Gripper` (OSC pose, parallel layout), our tabletop scene"
ASSETS = (*(f"robosuite:models/assets/{p}" for p in (
    "arenas", "robots/ur5e", "grippers/robotiq_gripper_85.xml", "grippers/meshes/robotiq_85_gripper", "bases",
    "textures")), "h2r_envs:assets/bimanual")
#: The green bowl (outer radius 0.048) rests in the blue one (inner radius 0.062) within this of its centre.
BOWL_SLACK = 0.03
#: Block half sides (m): red, the base, is the largest.
RED_HALF, YELLOW_HALF, BLUE_HALF = 0.025, 0.0225, 0.02

RED, YELLOW, BLUE = (0.8, 0.12, 0.1), (0.95, 0.8, 0.1), (0.1, 0.25, 0.85)


def _lifted(r: Readout, name: str) -> bool:
    return r.held(name) and r.lifted[name] > LIFTED


def _bowl_placed(r: Readout) -> bool:
    return inside(r, "green_bowl", "blue_bowl", BOWL_SLACK, 0.02) and not r.held("blue_bowl")


def _on(r: Readout, top: str, base: str, top_half: float, base_half: float) -> bool:
    d = r.pos[top] - r.pos[base]
    return (float(abs(d[0])) < base_half and float(abs(d[1])) < base_half and abs(d[2] - top_half - base_half) < 0.01
            and not r.held(top))


def _tower(r: Readout) -> bool:
    return (_on(r, "yellow", "red", YELLOW_HALF, RED_HALF) and _on(r, "blue", "yellow", BLUE_HALF, YELLOW_HALF)
            and r.pos["red"][2] - r.table_z < RED_HALF + 0.005)


def _declare(task: str, instruction: str, sim: BimanualTask, subgoals: tuple[str, ...], steps: int) -> TaskSpec:
    return declare("DualUR5e", "DualUR5eEnv", SIMULATOR, ASSETS, ("ur5",), task, instruction, sim, subgoals, steps)


PLACE_BOWL = _declare("PlaceBowl", "place the green bowl on the blue bowl", BimanualTask(
    parts=(Part("blue_bowl", (-0.06, 0.04, -0.30, -0.20), asset="bimanual/blue_bowl.xml", symmetry=0),
           Part("green_bowl", (-0.06, 0.04, 0.20, 0.30), asset="bimanual/green_bowl.xml", symmetry=0)),
    subgoals=lambda r: {"blue_bowl_centred": abs(float(r.pos["blue_bowl"][1])) < 0.05 and not r.held("blue_bowl"),
                        "green_bowl_picked_up": _lifted(r, "green_bowl"), "bowl_placed": _bowl_placed(r)},
    success=_bowl_placed),
    ("blue_bowl_centred", "green_bowl_picked_up", "bowl_placed"), 400)
STACK_BLOCKS = _declare("StackBlocks", "stack the red, yellow and blue blocks into one tower in that order", BimanualTask(
    parts=(Part("red", (-0.06, 0.04, -0.05, 0.05), size=(RED_HALF,) * 3, rgba=RED, yaw_range=math.pi / 4,
                rest_z=RED_HALF),
           Part("yellow", (-0.08, 0.06, 0.18, 0.30), size=(YELLOW_HALF,) * 3, rgba=YELLOW, yaw_range=math.pi / 4,
                rest_z=YELLOW_HALF),
           Part("blue", (-0.08, 0.06, -0.30, -0.18), size=(BLUE_HALF,) * 3, rgba=BLUE, yaw_range=math.pi / 4,
                rest_z=BLUE_HALF)),
    subgoals=lambda r: {"yellow_on_red": _on(r, "yellow", "red", YELLOW_HALF, RED_HALF),
                        "blue_on_yellow": _on(r, "blue", "yellow", BLUE_HALF, YELLOW_HALF), "tower": _tower(r)},
    success=_tower),
    ("yellow_on_red", "blue_on_yellow", "tower"), 400)
