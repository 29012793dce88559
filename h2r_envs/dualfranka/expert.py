"""Scripted experts of the dual-Franka replicas, as memoryless state feedback (:mod:`h2r_envs.bimanual.feedback`).

The Panda's fingers close along the world y axis when the gripper points down at the start. The toy
lies along y, so each arm turns its gripper a quarter turn (plus the toy's yaw) to close across it; the
cup is held by its wall and the bottle by its tab, both as they stand; for the sweep both hands turn a
quarter turn, so that their narrow sides face each other where the brush meets the dustpan.
"""

from __future__ import annotations

import math

import numpy as np

from h2r_envs.bimanual.feedback import CLOSED, FAST, OPEN, SLOW, Command, FeedbackExpert
from h2r_envs.dualfranka.tasks import (
    BOX_INNER,
    BOX_RIM,
    CUP_RIM,
    PAN_FLOOR,
    PARTICLES,
    RUBBISH,
    SCALE_TOP,
    TOY_HALF,
)
from h2r_envs.osc import from_rotvec, rz, wrap, yaw

#: Where each arm holds the toy: this far (m) from its centre along its length, the left arm at +y.
TOY_GRIP = 0.055

#: The toy's centre during the handover (relative to the table's top centre, m).
HANDOVER = np.array([-0.02, 0.0, 0.22])

#: WeighSauce: the cup is held by its wall on the y axis (its mid-radius, m), 2 cm below its rim.
CUP_WALL, CUP_GRIP_DOWN = 0.0425, 0.02

#: The bottle's tab centre relative to the bottle's origin (m), from ``bottle.xml``.
BOTTLE_TAB = np.array([0.0, -0.026, 0.11])

#: Where the gripper holds the bottle while pouring, relative to the cup's origin (m), and the tilt about

#: the world x axis (rad; negative: the mouth turns towards +y, over the cup).
POUR_AT, POUR_TILT = np.array([0.0, 0.03, 0.13]), -2.1

#: SweepRubbish: the dustpan's handle and the brush's handle centres relative to their origins (m), from

#: ``dustpan.xml`` and ``brush.xml``.
PAN_HANDLE, BRUSH_HANDLE = np.array([0.0, -0.053, 0.075]), np.array([0.0, 0.0, 0.08])

#: The sweep in the dustpan's frame: the brush head's centre from here ...
SWEEP_FROM = np.array([0.0, 0.23, 0.0])

#: ... along -y, its bottom 2.5 mm above the table (1.5 mm above the pan's floor), to over the floor.
SWEEP_TO = np.array([0.0, 0.035, 0.0025])

#: PlaceToy: the fingers come down on the toy (4 cm across) 6 cm apart, not the Panda's full 8 cm, so
#: that they clear the pink box's walls when the toy lies turned near one (a closure of 0.25).
TOY_PRESHAPE = 0.25
#: PlaceToy: the right hand waits for the handover this far above its grip point (m).
HANDOVER_WAIT = 0.12
#: The toy counts as at the handover within this (m) of it.
AT_HANDOVER = 0.03


class PlaceToyExpert(FeedbackExpert):
    """PlaceToy as state feedback. Left: takes the toy by its +y end wherever it lies on the +y half and
    carries it to the handover point; lets go once the right hand holds it; goes home. Right: waits above
    the handover; takes the toy's -y end once it is there; once it holds the toy alone, puts it into the
    blue box; takes a toy lying on the -y half itself."""

    carry_z = 0.20

    def _end(self, side: float) -> np.ndarray:
        """The point 1 cm above the toy's axis, :data:`TOY_GRIP` from its centre towards ``side``."""
        return self.pos("toy") + self._rs.part_rot("toy")[:, 1] * side * TOY_GRIP + [0.0, 0.0, 0.01]

    def _across(self, arm: str) -> np.ndarray:
        """Fingers across the toy: a quarter turn from home, plus its yaw."""
        return self.turned(arm, wrap(yaw(self._rs.part_rot("toy")) + math.pi / 2, math.pi))

    def command(self, arm: str) -> Command:
        table = np.array(self._rs.table_offset, dtype=np.float64)
        toy, handover = self.pos("toy"), table + HANDOVER
        left, right = self.holds("left", "toy"), self.holds("right", "toy")
        in_box = (bool(np.all(np.abs(self.in_frame("blue_box", toy)[:2]) < BOX_INNER))
                  and toy[2] < table[2] + BOX_RIM and not (left or right))
        at_handover = float(np.linalg.norm(toy - handover)) < AT_HANDOVER
        if arm == "left":
            if in_box or right or (toy[1] < -0.05 and not left):
                return self.retreat("left")
            if left:
                return self.carry("left", "toy", handover, release=False)
            return self.approach("left", self._end(+1.0), self._across("left"), preshape=TOY_PRESHAPE)
        if in_box:
            return self.retreat("right")
        if right and not left:
            return self.carry("right", "toy", self.pos("blue_box") + [0.0, 0.0, 0.006 + TOY_HALF[2] + 0.01])
        if right:  # both hold it: keep still until the left lets go
            return self.hold("right", self.hand("right"), CLOSED)
        if (left and at_handover) or toy[1] < -0.05:
            return self.approach("right", self._end(-1.0), self._across("right"), preshape=TOY_PRESHAPE)
        wait = handover + [0.0, -TOY_GRIP, HANDOVER_WAIT]
        return Command(wait, self._across("right"), OPEN)


#: WeighSauce: the bottle is held here before the pour (its origin, relative to the table's top centre, m).
BOTTLE_WAIT = np.array([-0.03, -0.26, 0.10])
#: Inner half width and height (m) of the bottle, from ``bottle.xml``.
BOTTLE_INNER, BOTTLE_DEPTH = 0.027, 0.09
#: The left hand must be this far (m, horizontally) from the cup before the bottle comes over it.
POUR_CLEAR = 0.12


class WeighSauceExpert(FeedbackExpert):
    """WeighSauce as state feedback. Left: the cup onto the scale, then home. Right: the bottle up by its
    tab, held beside the scale until the cup stands on it and the left hand is clear; then over the cup,
    tilted while sauce is still in the bottle (read from the particles' positions), upright once it is
    empty."""

    carry_z = 0.22

    def _in_bottle(self) -> int:
        n = 0
        for i in range(PARTICLES):
            x, y, z = self.in_frame("bottle", self.pos(f"sauce{i}"))
            n += abs(x) < BOTTLE_INNER and abs(y) < BOTTLE_INNER and 0.0 < z < BOTTLE_DEPTH
        return n

    def command(self, arm: str) -> Command:
        table = np.array(self._rs.table_offset, dtype=np.float64)
        cup, scale = self.pos("cup"), self.pos("scale")
        on_scale = (bool(np.all(np.abs(self.in_frame("scale", cup)[:2]) < 0.05))
                    and abs(float(cup[2] - scale[2] - SCALE_TOP)) < 0.01 and not self.holds("left", "cup"))
        if arm == "left":
            if on_scale:
                return self.retreat("left")
            if self.holds("left", "cup"):
                return self.carry("left", "cup", scale + [0.0, 0.0, SCALE_TOP + 0.004])
            return self.approach("left", cup + [0.0, -CUP_WALL, CUP_RIM - CUP_GRIP_DOWN], self._r0["left"])
        tab = self.pos("bottle") + self._rs.part_rot("bottle") @ BOTTLE_TAB
        if not self.holds("right", "bottle"):
            return self.approach("right", tab, self._r0["right"])
        clear = float(np.linalg.norm(self.hand("left")[:2] - cup[:2])) > POUR_CLEAR
        if not (on_scale and clear):
            return self.carry("right", "bottle", table + BOTTLE_WAIT, release=False)
        pour = cup + POUR_AT
        there = float(np.linalg.norm(pour - self.hand("right"))) < 0.02
        if there and self._in_bottle():
            return Command(pour, from_rotvec(np.array([POUR_TILT, 0.0, 0.0])) @ self._r0["right"], CLOSED,
                           SLOW, turn_speed=0.15)
        return Command(pour, self._r0["right"], CLOSED, FAST, turn_speed=0.3)


#: SweepRubbish: the brush is behind a piece of rubbish when its head's centre is this far (m) beyond it
#: along the pan's axis (the head's half width 12 mm plus the rubbish's radius 9 mm, less 6 mm of contact).
BEHIND = 0.015
#: The brush head counts as down within this (m) of the sweep height.
DOWN = 0.01


class SweepRubbishExpert(FeedbackExpert):
    """SweepRubbish as state feedback. Right: takes the dustpan by its handle and holds it. Left: takes
    the brush by its handle; while the brush is not behind every piece of rubbish still outside the pan,
    it goes (lifted) to the start of the sweep behind them and comes down; between them and the start
    and down, it sweeps along the pan's axis onto its floor. A piece left behind sends it back to the
    start."""

    carry_z = 0.16

    def command(self, arm: str) -> Command:
        rs = self._rs
        pan_r = rs.part_rot("dustpan")
        if arm == "right":
            handle = self.pos("dustpan") + pan_r @ PAN_HANDLE
            rot = self.turned("right", yaw(pan_r) + math.pi / 2)
            if not self.holds("right", "dustpan"):
                return self.approach("right", handle, rot)
            # hold it where it is, flat on the table: where its handle is when the pan lies flat at its
            # position and heading (tipped by the brush, the hand turns it back instead of following it)
            on_table = np.array([*self.pos("dustpan")[:2], self._table_z]) + rz(yaw(pan_r)) @ PAN_HANDLE
            return Command(on_table, rot, CLOSED, SLOW)
        brush_r = rs.part_rot("brush")
        if not self.holds("left", "brush"):
            return self.approach("left", self.pos("brush") + brush_r @ BRUSH_HANDLE,
                                 self.turned("left", yaw(brush_r) + math.pi / 2))
        hand = self.hand("left")
        grip_offset = hand - self.pos("brush")  # the hand above the brush head's centre
        rot = self.turned("left", yaw(pan_r) + math.pi / 2)
        pan = self.pos("dustpan")
        head = self.in_frame("dustpan", self.pos("brush"))
        outside = [self.in_frame("dustpan", self.pos(f"rubbish{i}")) for i in range(RUBBISH)]
        outside = [p for p in outside if not (abs(p[0]) < PAN_FLOOR[0] and abs(p[1]) < PAN_FLOOR[1])]
        far = max([p[1] for p in outside], default=SWEEP_TO[1])
        start = np.array([SWEEP_FROM[0], max(SWEEP_FROM[1], far + 0.04), SWEEP_TO[2]])
        # behind every piece left outside the pan, and not beyond the start (a brush just picked up lies
        # further back: it is lifted and brought to the start first)
        behind = far + BEHIND < head[1] < start[1] + 0.02
        down = head[2] < SWEEP_TO[2] + DOWN
        if behind and down:  # sweep: along -y in the pan's frame, onto its floor
            return Command(pan + pan_r @ SWEEP_TO + grip_offset, rot, CLOSED, 0.3)
        if behind:  # come down behind the rubbish, straight down at the start
            return Command(pan + pan_r @ [start[0], head[1], start[2]] + grip_offset, rot, CLOSED, 0.4)
        lifted = pan + pan_r @ (start + [0.0, 0.0, 0.08]) + grip_offset
        if not down or float(np.linalg.norm(lifted[:2] - hand[:2])) < 0.01:
            return Command(lifted, rot, CLOSED, FAST)
        return Command(np.array([*hand[:2], lifted[2]]), rot, CLOSED, FAST)  # in front of a piece: lift first
