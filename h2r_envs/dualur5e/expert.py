"""Scripted experts of the dual-UR5e replicas (the step machinery is :mod:`h2r_envs.bimanual.expert`).

The Robotiq's fingers close along the world y axis when the gripper points down, so a bowl is held
by its wall at the point of its rim on the y axis through its centre, on its -y side.
"""

from __future__ import annotations

import numpy as np

from h2r_envs.bimanual.expert import BimanualExpert, Step, together
from h2r_envs.dualur5e.tasks import BLUE_HALF, RED_HALF, YELLOW_HALF

#: Wall mid-radius (m) and rim height (m) of the bowls (``scripts/make_bimanual_assets.py``).
BOWL_WALL = {"blue_bowl": 0.065, "green_bowl": 0.045}
BOWL_RIM = {"blue_bowl": 0.05, "green_bowl": 0.04}
#: The blue bowl goes here (relative to the table's top centre, m).
BOWL_GOAL = np.array([-0.02, 0.0])
#: Grip height below a bowl's rim (m).
RIM_GRIP = 0.02


class PlaceBowlExpert(BimanualExpert):
    """The right arm brings the blue bowl to the middle and goes back while the left lifts the green bowl;
    then the left puts the green bowl into the blue one."""

    def steps(self) -> list[Step]:
        table = self._rs.table_offset

        def rim(name: str, side: float):
            offset = np.array([0.0, side * BOWL_WALL[name], BOWL_RIM[name] - RIM_GRIP])
            return lambda: self.pos(name) + offset

        goal = np.array([*(table[:2] + BOWL_GOAL), table[2]])
        # the right hand holds the blue bowl on its far (-y) side, clear of the left hand and the green bowl
        blue_grip, green_grip = rim("blue_bowl", -1.0), rim("green_bowl", -1.0)
        blue_offset = np.array([0.0, -BOWL_WALL["blue_bowl"], 0.0])
        green_offset = np.array([0.0, -BOWL_WALL["green_bowl"], 0.0])
        # the green bowl's base ends on the blue bowl's (6 mm): its grip point that high, plus 5 mm
        green_drop = 0.006 + BOWL_RIM["green_bowl"] - RIM_GRIP + 0.005
        right = [*self.pick("right", blue_grip),
                 *self.place("right", lambda: goal + blue_offset, BOWL_RIM["blue_bowl"] - RIM_GRIP + 0.004),
                 self.home("right")]
        return [*together(right, self.pick("left", green_grip)),
                *self.place("left", lambda: self.pos("blue_bowl") + green_offset, green_drop, release_steps=4),
                self.home("left")]


class StackBlocksExpert(BimanualExpert):
    """Both arms pick their block at once; the left puts the yellow one on the red one and goes back, then
    the right puts the blue one on top."""

    def steps(self) -> list[Step]:
        return [*together(self.pick("left", lambda: self.pos("yellow"), rot=lambda: self.grasp_rot("left", "yellow")),
                          self.pick("right", lambda: self.pos("blue"), rot=lambda: self.grasp_rot("right", "blue"))),
                *self.place("left", lambda: self.pos("red"), 2 * RED_HALF + YELLOW_HALF + 0.01),
                self.home("left"),
                *self.place("right", lambda: self.pos("yellow"), 2 * RED_HALF + 2 * YELLOW_HALF + BLUE_HALF + 0.01),
                self.home("right")]
