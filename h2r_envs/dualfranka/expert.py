"""Scripted experts of the dual-Franka replicas (the step machinery is :mod:`h2r_envs.bimanual.expert`).

The Panda's fingers close along the world y axis when the gripper points down at the start. The toy
lies along y, so each arm turns its gripper a quarter turn (plus the toy's yaw) to close across it; the
cup is held by its wall and the bottle by its tab, both as they stand; for the sweep both hands turn a
quarter turn, so that their narrow sides face each other where the brush meets the dustpan.
"""

from __future__ import annotations

import math

import numpy as np

from h2r_envs.bimanual.expert import CLOSED, OPEN, BimanualExpert, Move, Step, together
from h2r_envs.dualfranka.tasks import CUP_RIM, SCALE_TOP, TOY_HALF
from h2r_envs.osc import from_rotvec, wrap, yaw

#: Where each arm holds the toy: this far (m) from its centre along its length, the left arm at +y.
TOY_GRIP = 0.055
#: The toy's centre during the handover (relative to the table's top centre, m).
HANDOVER = np.array([-0.02, 0.0, 0.22])


class PlaceToyExpert(BimanualExpert):
    """Left: the toy out of the pink box by its left end, to the middle; right: takes its right end;
    left lets go and goes back; right puts the toy into the blue box."""

    carry_z = 0.20

    def steps(self) -> list[Step]:
        rs = self._rs
        table = rs.table_offset

        def end(side: float):  # the site 1 cm above the toy's axis (the fingertips clear the box's bottom)
            def at():
                r = rs.part_rot("toy")
                return self.pos("toy") + r[:, 1] * side * TOY_GRIP + [0.0, 0.0, 0.01]
            return at

        def across(arm: str):  # fingers across the toy: a quarter turn from the start, plus its yaw
            return lambda: self.turned(arm, wrap(yaw(rs.part_rot("toy")) + math.pi / 2, math.pi))

        handover = table + HANDOVER
        left_at_handover = handover + [0.0, TOY_GRIP, 0.0]
        wait_right = handover + [0.0, -TOY_GRIP, 0.12]
        return [*together(self.pick("left", end(+1.0), rot=across("left"), lift_to=0.22),
                          [Step({"right": Move(lambda: wait_right, OPEN, rot=across("right"))})]),
                Step({"left": Move(lambda: left_at_handover, CLOSED, lambda e: e < 0.006, speed=0.5)}),
                Step({"right": Move(lambda: end(-1.0)() + [0.0, 0.0, 0.06], OPEN)}),
                Step({"right": Move(end(-1.0), OPEN, lambda e: e < 0.005, speed=0.4)}),
                Step({"right": Move(None, CLOSED, lambda e: self.still("right"))}, min_steps=4, max_steps=40),
                Step({"left": Move(None, OPEN, lambda e: self.still("left"))}, min_steps=4, max_steps=40),
                Step({"left": Move(lambda: self.held("left") + [0.0, 0.04, 0.06], OPEN, lambda e: e < 0.02)}),
                *together([self.home("left")],
                          self.place("right", lambda: rs.part_pos("blue_box") + [0.0, -TOY_GRIP, 0.0],
                                     0.006 + TOY_HALF[2] + 0.02))]


#: WeighSauce: the cup is held by its wall on the y axis (its mid-radius, m), 2 cm below its rim.
CUP_WALL, CUP_GRIP_DOWN = 0.0425, 0.02
#: The bottle's tab centre relative to the bottle's origin (m), from ``bottle.xml``.
BOTTLE_TAB = np.array([0.0, -0.026, 0.11])
#: Where the gripper holds the bottle while pouring, relative to the cup's origin (m), and the tilt about
#: the world x axis (rad; negative: the mouth turns towards +y, over the cup).
POUR_AT, POUR_TILT = np.array([0.0, 0.03, 0.13]), -2.1


class WeighSauceExpert(BimanualExpert):
    """Left: the cup onto the scale, then back; right (meanwhile): the bottle up by its tab; then the right
    arm holds the bottle over the cup, tilts it until the sauce has run out, and turns it back."""

    carry_z = 0.22

    def steps(self) -> list[Step]:
        rs = self._rs
        cup_grip = lambda: self.pos("cup") + [0.0, -CUP_WALL, CUP_RIM - CUP_GRIP_DOWN]
        tab = lambda: self.pos("bottle") + rs.part_rot("bottle") @ BOTTLE_TAB
        on_scale = lambda: self.pos("scale") + [0.0, -CUP_WALL, 0.0]
        pour = lambda: self.pos("cup") + POUR_AT
        tilted = lambda: from_rotvec(np.array([POUR_TILT, 0.0, 0.0])) @ self._r0["right"]
        return [*together(self.pick("left", cup_grip), self.pick("right", tab, lift_to=0.25)),
                *self.place("left", on_scale, SCALE_TOP + CUP_RIM - CUP_GRIP_DOWN + 0.004),
                self.home("left"),
                Step({"right": Move(pour, CLOSED, lambda e: e < 0.01)}),
                Step({"right": Move(pour, CLOSED, lambda e: e < 0.02, rot=tilted, turn_speed=0.15)}, min_steps=40),
                Step({"right": Move(pour, CLOSED, lambda e: e < 0.02, rot=lambda: self._r0["right"], turn_speed=0.3)})]


#: SweepRubbish: the dustpan's handle and the brush's handle centres relative to their origins (m), from
#: ``dustpan.xml`` and ``brush.xml``.
PAN_HANDLE, BRUSH_HANDLE = np.array([0.0, -0.053, 0.075]), np.array([0.0, 0.0, 0.08])
#: The sweep in the dustpan's frame: the brush head's centre from here ...
SWEEP_FROM = np.array([0.0, 0.23, 0.0])
#: ... along -y, its bottom 2.5 mm above the table (1.5 mm above the pan's floor), to over the floor.
SWEEP_TO = np.array([0.0, 0.035, 0.0025])


class SweepRubbishExpert(BimanualExpert):
    """Right: takes the dustpan by its handle and holds it; left (meanwhile): the brush by its handle, behind
    the rubbish, then sweeps along the pan's axis onto its floor, and lifts the brush. The two hands' narrow
    sides face each other (fingers closing along x), so that they pass close without touching."""

    carry_z = 0.16

    def steps(self) -> list[Step]:
        rs = self._rs
        handle = lambda: self.pos("dustpan") + rs.part_rot("dustpan") @ PAN_HANDLE
        brush = lambda: self.pos("brush") + rs.part_rot("brush") @ BRUSH_HANDLE
        # fingers closing along x (a quarter turn): the hands' narrow sides face each other
        pan_rot = lambda: self.turned("left", yaw(rs.part_rot("dustpan")) + math.pi / 2)
        brush_rot = lambda: self.turned("left", yaw(rs.part_rot("brush")) + math.pi / 2)
        handle_rot = lambda: self.turned("right", yaw(rs.part_rot("dustpan")) + math.pi / 2)

        self._hand_above_head = None

        def head_at(point: np.ndarray):  # the left site that puts the brush head's centre at ``point`` (pan frame)
            def at():
                if self._hand_above_head is None:  # measured once, with the brush lifted in the hand
                    self._hand_above_head = float(self.env.eef_pose("left")[0][2] - self.pos("brush")[2])
                return self.pos("dustpan") + rs.part_rot("dustpan") @ point + [0.0, 0.0, self._hand_above_head]
            return at

        start = head_at(SWEEP_FROM + [0.0, 0.0, SWEEP_TO[2]])
        return [*together(self.grasp("right", handle, rot=handle_rot), self.pick("left", brush, rot=brush_rot)),
                Step({"left": Move(lambda: start() + [0.0, 0.0, 0.08], CLOSED, rot=pan_rot)}),
                Step({"left": Move(start, CLOSED, lambda e: e < 0.005, speed=0.4)}),
                Step({"left": Move(head_at(SWEEP_TO), CLOSED, lambda e: e < 0.006, speed=0.3)}),
                Step({"left": Move(lambda: head_at(SWEEP_TO)() + [0.0, 0.0, 0.08], CLOSED)})]
