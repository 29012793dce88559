"""Simulated replicas of the paper's dual-arm Franka tasks (declarations only).

Not the real set-ups: the tasks (what each arm does, the rubric of the paper's sub-goal table)
follow the paper's three dual-Franka tasks; the scene is ours -- two robosuite ``Panda`` arms with
their grippers and OSC pose controllers side by side at a table (robosuite's ``parallel`` two-arm
layout), robosuite box primitives for the toy and the rubbish, our own boxes, dustpan, brush, scale,
cup and bottle (``h2r_envs/assets/bimanual``). Objects start uniformly in per-task regions.
"""

from __future__ import annotations

import math

from h2r_envs.bimanual.layout import LIFTED, BimanualTask, Part, Readout, declare, inside_box
from h2r_envs.specs import TaskSpec

SIMULATOR = "robosuite 1.5.1 two `Panda` + `PandaGripper` (OSC pose, parallel layout), our tabletop scene"
ASSETS = (*(f"robosuite:models/assets/{p}" for p in (
    "arenas", "robots/panda", "grippers/panda_gripper.xml", "grippers/meshes/panda_gripper", "bases",
    "textures")), "h2r_envs:assets/bimanual")
#: The toy: a bar (half sizes, m) lying across the table's centre line, so that each arm can hold one end.
TOY_HALF = (0.02, 0.08, 0.02)
#: Inner half sizes (m) and rim height of the open boxes (``scripts/make_bimanual_assets.py``).
BOX_INNER, BOX_RIM = (0.074, 0.104), 0.07


def _toy_subgoals(r: Readout) -> dict[str, bool]:
    return {"toy_grasped": r.grasped["left"]["toy"] and r.lifted["toy"] > LIFTED,
            "handover_done": r.grasped["right"]["toy"] and not r.grasped["left"]["toy"] and r.lifted["toy"] > LIFTED,
            "placed_in_box": inside_box(r, "toy", "blue_box", BOX_INNER, BOX_RIM)}


def _declare(task: str, instruction: str, sim: BimanualTask, subgoals: tuple[str, ...], steps: int) -> TaskSpec:
    return declare("DualFranka", "DualFrankaEnv", SIMULATOR, ASSETS, ("franka",), task, instruction, sim, subgoals, steps)


PINK, BLUE, ORANGE = (0.95, 0.55, 0.7), (0.2, 0.35, 0.9), (0.95, 0.5, 0.1)

PLACE_TOY = _declare("PlaceToy", "take the toy from the pink box, hand it over and put it into the blue box", BimanualTask(
    parts=(Part("pink_box", (-0.06, 0.02, 0.26, 0.32), asset="bimanual/pink_box.xml", fixed=True,
                yaw_range=math.pi / 24),
           Part("blue_box", (-0.06, 0.02, -0.32, -0.26), asset="bimanual/blue_box.xml", fixed=True,
                yaw_range=math.pi / 24),
           Part("toy", (-0.015, 0.015, -0.01, 0.01), size=TOY_HALF, rgba=ORANGE, yaw_range=math.pi / 18,
                rest_z=0.006 + TOY_HALF[2], start_in="pink_box")),
    subgoals=_toy_subgoals, success=lambda r: inside_box(r, "toy", "blue_box", BOX_INNER, BOX_RIM)),
    ("toy_grasped", "handover_done", "placed_in_box"), 400)

#: WeighSauce: sauce particles (spheres, radius in m) and how many must end in the cup.
PARTICLES, PARTICLE_RADIUS, POURED = 8, 0.007, 5
#: The cup's inner radius and rim (m), the scale platform's top above its origin (m).
CUP_INNER, CUP_RIM, SCALE_TOP = 0.04, 0.07, 0.034
#: SweepRubbish: crumpled-paper rubbish (spheres, radius in m: a brush rolls them along, where it tips
#: small blocks over and rides up on them); the dustpan's floor (half sizes, m) and its top.
RUBBISH, RUBBISH_RADIUS, PAN_FLOOR, PAN_FLOOR_TOP = 3, 0.009, (0.057, 0.05), 0.001


def _in_frame(r: Readout, name: str, base: str):
    """``name``'s origin in ``base``'s frame (x, y, z)."""
    d = r.pos[name] - r.pos[base]
    c, s = math.cos(-r.yaw[base]), math.sin(-r.yaw[base])
    return c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]


def _cup_on_scale(r: Readout) -> bool:
    x, y, z = _in_frame(r, "cup", "scale")
    return abs(x) < 0.05 and abs(y) < 0.05 and abs(z - SCALE_TOP) < 0.01 and not r.held("cup")


def _poured(r: Readout) -> int:
    n = 0
    for i in range(PARTICLES):
        d = r.pos[f"sauce{i}"] - r.pos["cup"]
        n += float(math.hypot(d[0], d[1])) < CUP_INNER and 0.0 < d[2] < CUP_RIM
    return n


def _sauce_subgoals(r: Readout) -> dict[str, bool]:
    return {"cup_on_scale": _cup_on_scale(r), "bottle_lifted": r.grasped["right"]["bottle"] and r.lifted["bottle"] > LIFTED,
            "poured": _poured(r) >= POURED}


def _in_pan(r: Readout, name: str) -> bool:
    x, y, z = _in_frame(r, name, "dustpan")
    return abs(x) < PAN_FLOOR[0] and abs(y) < PAN_FLOOR[1] and PAN_FLOOR_TOP < z < PAN_FLOOR_TOP + 3 * RUBBISH_RADIUS


def _swept(r: Readout) -> bool:
    return all(_in_pan(r, f"rubbish{i}") for i in range(RUBBISH))


def _sweep_subgoals(r: Readout) -> dict[str, bool]:
    return {"dustpan_held": r.grasped["right"]["dustpan"], "brush_grasped": r.grasped["left"]["brush"],
            "swept": _swept(r)}


#: Particle ``i`` starts at grid point ``i`` of the 3 x 3 grid (spacing 16 mm) on the bottle's bottom, its
#: centre left out.
_GRID = [(dx, dy) for dx in (-0.016, 0.0, 0.016) for dy in (-0.016, 0.0, 0.016) if (dx, dy) != (0.0, 0.0)]
RED_SAUCE, PAPER = (0.7, 0.08, 0.05), (0.92, 0.9, 0.82)

WEIGH_SAUCE = _declare("WeighSauce", "put the cup on the scale and pour the sauce into it", BimanualTask(
    parts=(Part("scale", (-0.04, 0.0, -0.03, 0.03), asset="bimanual/scale.xml", fixed=True, touch_site="pad"),
           Part("cup", (-0.06, 0.02, 0.22, 0.30), asset="bimanual/cup.xml", symmetry=0),
           Part("bottle", (-0.06, 0.0, -0.30, -0.22), asset="bimanual/bottle.xml", yaw_range=math.pi / 36, symmetry=4),
           *(Part(f"sauce{i}", (dx, dx, dy, dy), size=(PARTICLE_RADIUS,) * 3, ball=True, rgba=RED_SAUCE,
                  rest_z=0.005 + PARTICLE_RADIUS, start_in="bottle") for i, (dx, dy) in enumerate(_GRID))),
    subgoals=_sauce_subgoals, success=lambda r: _cup_on_scale(r) and _poured(r) >= POURED),
    ("cup_on_scale", "bottle_lifted", "poured"), 450)
SWEEP_RUBBISH = _declare("SweepRubbish", "hold the dustpan and sweep the rubbish into it with the brush", BimanualTask(
    parts=(Part("dustpan", (-0.06, -0.02, -0.10, -0.06), asset="bimanual/dustpan.xml", yaw_range=math.pi / 36),
           Part("brush", (-0.06, 0.0, 0.26, 0.32), asset="bimanual/brush.xml", yaw_range=math.pi / 36),
           *(Part(f"rubbish{i}", (x - 0.006, x + 0.006, 0.11, 0.19), size=(RUBBISH_RADIUS,) * 3, ball=True,
                  rgba=PAPER, rest_z=RUBBISH_RADIUS, start_in="dustpan", rolling=0.002)
             for i, x in enumerate((-0.025, 0.0, 0.025)))),
    subgoals=_sweep_subgoals, success=_swept),
    ("dustpan_held", "brush_grasped", "swept"), 300)
