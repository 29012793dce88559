"""Scripted experts of the dual-UR5e replicas, as memoryless state feedback (:mod:`h2r_envs.bimanual.feedback`).

The Robotiq's fingers close along the world y axis when the gripper points down, so a bowl is held
by its wall at the point of its rim on the y axis through its centre, on its -y side.
"""

from __future__ import annotations

import numpy as np

from h2r_envs.bimanual.feedback import CARRY_Z, Command, FeedbackExpert
from h2r_envs.dualur5e.tasks import BLUE_HALF, BOWL_SLACK, RED_HALF, YELLOW_HALF

#: Wall mid-radius (m) and rim height (m) of the bowls (``scripts/make_bimanual_assets.py``).
BOWL_WALL = {"blue_bowl": 0.065, "green_bowl": 0.045}
BOWL_RIM = {"blue_bowl": 0.05, "green_bowl": 0.04}
#: The blue bowl goes here (relative to the table's top centre, m).
BOWL_GOAL = np.array([-0.02, 0.0])
#: Grip height below a bowl's rim (m).
RIM_GRIP = 0.02
#: Where the right arm holds the blue block until the tower is ready for it (relative to the table's top
#: centre), and how far (m, horizontally) the left hand must be from the red block first.
WAIT_AT = np.array([-0.02, -0.14, CARRY_Z])
WAIT_CLEAR = 0.12
#: The blue bowl counts as in the middle within this (m) of its goal; the left arm holds the green bowl
#: here until then (relative to the table's top centre).
BOWL_PLACED, BOWL_WAIT_AT = 0.02, np.array([-0.02, 0.16, CARRY_Z])
#: Where the green bowl's origin goes: its base on the blue bowl's (6 mm) plus 4 mm.
GREEN_ON_BLUE = 0.010
#: The left hand keeps its fingers barely open until it is this far (m) above the blue bowl's rim.
GENTLE_CLEAR = 0.03


class StackBlocksExpert(FeedbackExpert):
    """StackBlocks as state feedback: the left arm puts the yellow block on the red one and goes home; the
    right arm takes the blue block, waits with it beside the tower until the yellow block rests on the
    red one and the left hand is clear, then puts it on top. The hands keep their home heading: the
    Robotiq opens to 85 mm, wider than a block's diagonal (64 mm at most), and closing squares a turned
    block up between the fingers, so no turn has to be learnt from the block's yaw (a turn to the
    nearest face jumps by 90 degrees where the yaw crosses 45)."""

    def command(self, arm: str) -> Command:
        red, yellow, blue = self.pos("red"), self.pos("yellow"), self.pos("blue")
        yellow_goal = red + [0.0, 0.0, RED_HALF + YELLOW_HALF + 0.003]
        yellow_placed = (float(np.linalg.norm(yellow[:2] - red[:2])) < RED_HALF
                         and abs(float(yellow[2] - yellow_goal[2])) < 0.01 and not self.holds("left", "yellow"))
        if arm == "left":
            if yellow_placed:
                return self.retreat("left")
            if self.holds("left", "yellow"):
                return self.carry("left", "yellow", yellow_goal)
            return self.approach("left", yellow, self._r0["left"])
        if not self.holds("right", "blue"):
            return self.approach("right", blue, self._r0["right"])
        clear = float(np.linalg.norm(self.hand("left")[:2] - red[:2])) > WAIT_CLEAR
        if yellow_placed and clear:
            return self.carry("right", "blue", yellow + [0.0, 0.0, YELLOW_HALF + BLUE_HALF + 0.003])
        return self.carry("right", "blue", self._table_offset() + WAIT_AT, release=False)

    def _table_offset(self) -> np.ndarray:
        return np.array(self._rs.table_offset, dtype=np.float64)


class PlaceBowlExpert(FeedbackExpert):
    """PlaceBowl as state feedback: the right arm takes the blue bowl by its far (-y) wall to the middle,
    lets go and goes home; the left arm takes the green bowl by its -y wall, waits with it on its own
    side until the blue bowl rests in the middle and the right hand is clear, then lowers it into the
    blue one and opens only a little (a finger opening fully would push the blue bowl) until the hand
    is clear of the rims."""

    def command(self, arm: str) -> Command:
        table = np.array(self._rs.table_offset, dtype=np.float64)
        blue, green = self.pos("blue_bowl"), self.pos("green_bowl")
        goal = np.array([*(table[:2] + BOWL_GOAL), table[2] + 0.004])
        blue_placed = (float(np.linalg.norm(blue[:2] - goal[:2])) < BOWL_PLACED and blue[2] < table[2] + 0.01
                       and not self.holds("right", "blue_bowl"))
        if arm == "right":
            if blue_placed:
                return self.retreat("right")
            if self.holds("right", "blue_bowl"):
                return self.carry("right", "blue_bowl", goal)
            return self.approach("right", self._rim("blue_bowl"), self._r0["right"])
        green_in = (float(np.linalg.norm(green[:2] - blue[:2])) < BOWL_SLACK and -0.005 < green[2] - blue[2] < 0.02
                    and not self.holds("left", "green_bowl"))
        if green_in:
            rims = blue[2] + BOWL_RIM["blue_bowl"] + GENTLE_CLEAR
            return self.retreat("left", gentle_below=rims)
        if self.holds("left", "green_bowl"):
            clear = float(np.linalg.norm(self.hand("right")[:2] - blue[:2])) > WAIT_CLEAR
            if blue_placed and clear:
                return self.carry("left", "green_bowl", blue + [0.0, 0.0, GREEN_ON_BLUE], gentle=True)
            return self.carry("left", "green_bowl", table + BOWL_WAIT_AT, release=False)
        return self.approach("left", self._rim("green_bowl"), self._r0["left"])

    def _rim(self, name: str) -> np.ndarray:
        """The grip point on ``name``'s -y wall, :data:`RIM_GRIP` below its rim."""
        return self.pos(name) + [0.0, -BOWL_WALL[name], BOWL_RIM[name] - RIM_GRIP]
