"""Scripted experts of the UR5e + Robotiq replicas, as memoryless state feedback (:mod:`h2r_envs.experts.feedback`).

Every step the expert reads where the cubes, the bowl, the box and its lid are and where its hand is,
and acts from that alone -- no phases, no step counters: PickCube and Stack take the cube down a
steep funnel (lined up over it before the hand descends), close on it and lift it once the fingers
have closed (not as soon as both pads touch), carry it over its goal and let go there, and go home
once it is over the goal and let go (a dropped cube is simply picked again); CloseBox does the same with the cube in the box, then, once
the cube is in the bowl, closes the lid from the lid's angle and the hand's side of it (get above and
behind the lid's edge, come down behind it, push it past upright, hold over it while it falls shut).
The hand keeps its home heading: the Robotiq opens to 85 mm, wider than a cube's diagonal (57 mm),
and closing squares a turned cube up between the fingers, so no turn has to be learnt from the yaw.
"""

from __future__ import annotations

import math

import numpy as np

from h2r_envs.experts.feedback import CLOSED, SLOW, Command, StateFeedback
from h2r_envs.ur5gripper.tasks import BOWL_INNER

#: Where a cube's centre goes over the bowl before it is let go (m above the table): 6 mm above the rim.
BOWL_DROP_Z = 0.06
#: The Robotiq's fingers close on a 4 cm cube at a closure of 0.55: the hand lifts past this.
GRIPPED = 0.5
#: A cube dropped onto the other one is let go this far (m) above resting on it.
STACK_GAP = 0.003
#: CloseBox: the lid's hinge relative to the box's origin, and the lid's length from the hinge to its
#: edge (m), from ``box.xml``.
HINGE = np.array([0.096, 0.0, 0.063])
LID_LENGTH = 0.192
#: Past this hinge angle (rad) towards shut the lid falls under its own weight (upright is pi / 2).
LID_FALLS = math.pi / 2 - 0.05
#: CloseBox's lid targets relative to the hinge: behind the lid, fingers just below its edge (along the
#: box's +x, up); through its upright position towards the robot; over the shut lid's middle.
BEHIND = np.array([0.10, 0.0, 0.15])
PUSH = np.array([-0.06, 0.0, 0.13])
PRESS = np.array([-0.10, 0.0, 0.05])
#: Clearance (m) the hand keeps above the open lid's edge while it goes over to behind it.
OVER_EDGE = 0.05


class TabletopFeedback(StateFeedback):
    """The UR5e + Robotiq bound to the state-feedback rules: one arm, the task's cubes and fixtures."""

    # 1: the phase machinery (waypoints, gripper timing by finger stillness); 2: funnel slope 4, lifted as
    # soon as both pads touched; 3: slope 4, lifted once the fingers had closed on the cube
    version = "4"
    arms = ("arm",)
    #: Lined up over the cube within about a centimetre before it comes down (the DP ceiling at ``quick``
    #: on PickCube: 6/25 with version 2, 10/25 with 3, 16/25 with this; docs/VALIDITY.md)
    funnel_slope = 15.0

    def eef(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        return self.env.eef_pose()

    def home_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        return self.env.home_pose()

    def pos(self, name: str) -> np.ndarray:
        return self._rs.cube_pos(name)

    def holds(self, arm: str, name: str) -> bool:
        return bool(self._rs.grasped(name))

    def closure(self, arm: str) -> float:
        return float(self.env.finger_closure())

    def let_go_over(self, name: str, goal: np.ndarray, radius: float) -> bool:
        """``name`` is within ``radius`` of ``goal`` horizontally and not held: let go over its goal (resting
        there or falling into it; the goals lie outside the regions the objects start in)."""
        c = self.pos(name)
        return float(np.linalg.norm(c[:2] - goal[:2])) < radius and not self.holds("arm", name)

    def pick_and_place(self, name: str, goal: np.ndarray, radius: float) -> Command | None:
        """Take ``name`` to ``goal`` (its centre there, then let go); ``None`` once it is let go over it.
        The hand lifts once the fingers have closed on the cube (:data:`GRIPPED`), not as soon as both
        pads touch it: until then it stays at the cube, closing (away from the goal: over it, it opens)."""
        if self.let_go_over(name, goal, radius):
            return None
        if self.holds("arm", name):
            far = float(np.linalg.norm(self.pos(name)[:2] - goal[:2])) > radius  # (over the goal it opens)
            if far and self.closure("arm") < GRIPPED:
                return Command(self.pos(name), self._r_now("arm", self.eef("arm")[1]), CLOSED, SLOW)
            return self.carry("arm", name, goal)
        return self.approach("arm", self.pos(name), self._r0["arm"])

    def bowl_goal(self, drop_z: float = BOWL_DROP_Z) -> np.ndarray:
        """Over the bowl's middle, ``drop_z`` above the table: where an object's origin is let go."""
        bowl = self._rs.fixture_pose("bowl")[0]
        return np.array([bowl[0], bowl[1], self._table_z + drop_z])


class PickCubeExpert(TabletopFeedback):
    """PickCube: pick the cube, carry it over the bowl's middle, let go."""

    def command(self, arm: str) -> Command:
        goal = self.bowl_goal()
        return self.pick_and_place("cube", goal, BOWL_INNER - 0.01) or self.retreat(arm)


class StackExpert(TabletopFeedback):
    """Stack: pick the blue cube, carry it onto the yellow one, let go."""

    def command(self, arm: str) -> Command:
        blue, yellow = self._rs.task.cube("blue"), self._rs.task.cube("yellow")
        goal = self.pos("yellow") + [0.0, 0.0, yellow.half + blue.half + STACK_GAP]
        return self.pick_and_place("blue", goal, yellow.half) or self.retreat(arm)


class CloseBoxExpert(TabletopFeedback):
    """CloseBox: the cube out of the box into the bowl, then the lid closed (see the module docstring)."""

    carry_z = 0.30  # over the open lid's top edge (0.25 m above the table)

    def command(self, arm: str) -> Command:
        return self.pick_and_place("cube", self.bowl_goal(), BOWL_INNER - 0.01) or self.close_lid()

    def close_lid(self) -> Command:
        box, box_rot = self._rs.fixture_pose("box")
        hinge = box + box_rot @ HINGE
        down = self._r0["arm"]
        q = self._rs.hinge_angle()
        if q < LID_FALLS:  # falling shut (or shut): hold over its middle
            return Command(hinge + box_rot @ PRESS, down, CLOSED)
        hand = self.hand("arm")
        normal = box_rot @ [math.sin(q), 0.0, math.cos(q)]  # out of the lid's top face: behind it while open
        edge = hinge + box_rot @ [-LID_LENGTH * math.cos(q), 0.0, LID_LENGTH * math.sin(q)]
        behind = hinge + box_rot @ BEHIND
        if float((hand - hinge) @ normal) > 0.0:  # behind the lid: down behind it, then push it over
            if hand[2] > behind[2] + 0.03:
                return Command(behind, down, CLOSED)
            return Command(hinge + box_rot @ PUSH, down, CLOSED, speed=0.5)
        if hand[2] < edge[2] + OVER_EDGE - 0.02:  # in front of it and low: straight up first
            return Command(np.array([hand[0], hand[1], edge[2] + OVER_EDGE]), down, CLOSED)
        return Command(behind + [0.0, 0.0, edge[2] + OVER_EDGE - behind[2]], down, CLOSED)
