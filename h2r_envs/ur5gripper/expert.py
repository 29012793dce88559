"""Scripted experts of the UR5e + Robotiq replicas: end-effector waypoints through the OSC pose controller.

Each task is a list of phases, each a target pose for the end-effector site read from the simulator
every step, a gripper command and the condition that ends it: above the cube, down to it, close
(until the fingers stop), lift, carry over the goal, lower, open (until the fingers stop), back up;
CloseBox then pushes the lid's top edge from behind past upright, where it falls shut. Actions come
from :func:`h2r_envs.osc.pose_action` (position error / 2 cm, rotation error / 0.2 rad), scaled by
:data:`SPEED` away from the object so that the motion is smooth. Grasp yaw is the cube's modulo
90 degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.osc import pose_action, rz, wrap, yaw

OPEN, CLOSED = -1.0, 1.0
#: Site height (m) above a cube's centre when grasping it (the Robotiq's pads sit below the site).
GRASP_DZ = 0.0
#: How high (m) above the table the arm carries a cube.
CARRY_Z = 0.16
#: Action scale while travelling (approaching and carrying use less than full speed).
SPEED = 0.6
#: The gripper has stopped when its joints move less than this (rad) per step.
GRIPPER_STILL = 0.002


@dataclass
class Phase:
    """One phase: where the site goes, the gripper command, when it is done."""

    target: Callable[[], np.ndarray]
    grip: float
    done: Callable[[float], bool]
    """Position error (m) -> done."""
    min_steps: int = 0
    max_steps: int = 120
    speed: float = SPEED


class TabletopExpert(Expert):
    """The shared phase machinery; a subclass lists its phases in :meth:`phases`."""

    version = "1"
    #: This task's carrying height (m above the table).
    carry_z = CARRY_Z

    def reset(self, env) -> None:
        super().reset(env)
        self._rs = self.env.robosuite_env
        self._table_z = float(self._rs.table_offset[2])
        _, self._r0 = self.env.eef_pose()
        self._rot = self._r0
        self._phases = self.phases()
        self._i, self._count = 0, 0
        self._last_grip = None

    def phases(self) -> list[Phase]:
        raise NotImplementedError

    # --- helpers the phases use ---------------------------------------------------------------------
    def cube(self, name: str) -> np.ndarray:
        return self._rs.cube_pos(name)

    def grasp_rot(self, name: str) -> np.ndarray:
        """The down-pointing gripper turned to the cube's yaw modulo 90 degrees."""
        return rz(wrap(yaw(self._rs.cube_rot(name)) - yaw(self._r0), math.pi / 2)) @ self._r0

    def gripper_still(self) -> bool:
        q = np.array(self.env.agent_pos()[7:])  # the gripper's (or hand's) joints
        still = self._last_grip is not None and float(np.abs(q - self._last_grip).max()) < GRIPPER_STILL
        self._last_grip = q
        return still

    def pick(self, name: str) -> list[Phase]:
        """Above the cube, down to it, close until the fingers stop, lift to the carrying height."""
        def above():
            return self.cube(name) + [0.0, 0.0, 0.10]

        def at():
            return self.cube(name) + [0.0, 0.0, GRASP_DZ]

        def turn():
            self._rot = self.grasp_rot(name)
            return above()

        return [Phase(turn, OPEN, lambda e: e < 0.01),
                Phase(at, OPEN, lambda e: e < 0.005, speed=0.4),
                Phase(lambda: self._hold, CLOSED, lambda e: self.gripper_still(), min_steps=4, max_steps=40),
                Phase(lambda: np.array([*self._hold[:2], self._table_z + self.carry_z]), CLOSED, lambda e: e < 0.02)]

    def place(self, goal: Callable[[], np.ndarray], drop_z: float) -> list[Phase]:
        """Carry over ``goal()`` (xy), lower to ``drop_z`` above the table, open until still, back up."""
        def over():
            return np.array([*goal()[:2], self._table_z + self.carry_z])

        def down():
            return np.array([*goal()[:2], self._table_z + drop_z])

        return [Phase(over, CLOSED, lambda e: e < 0.01),
                Phase(down, CLOSED, lambda e: e < 0.006, speed=0.4),
                Phase(lambda: self._hold, OPEN, lambda e: self.gripper_still(), min_steps=4, max_steps=40),
                Phase(over, OPEN, lambda e: e < 0.02)]

    # --- the loop -------------------------------------------------------------------------------------
    def hand_action(self, grip) -> np.ndarray:
        """The end-effector part of the action for a phase's ``grip`` (the Robotiq: one command)."""
        return np.array([grip], np.float32)

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        pos, cur = self.env.eef_pose()
        if self._count == 0:
            self._hold = pos  # where the site was when the phase began (grip / release hold there)
        phase = self._phases[min(self._i, len(self._phases) - 1)]
        a, e, _ = pose_action(phase.target(), self._rot, 0.0, pos, cur)
        a[:3] *= phase.speed
        self._count += 1
        if self._i < len(self._phases) - 1 and (
                (phase.done(e) and self._count >= phase.min_steps) or self._count >= phase.max_steps):
            self._i, self._count = self._i + 1, 0
        return np.concatenate([a[:6], self.hand_action(phase.grip)]).astype(np.float32)


class PickCubeExpert(TabletopExpert):
    """PickCube: pick the cube, lower it into the bowl's middle, let go."""

    def phases(self) -> list[Phase]:
        return [*self.pick("cube"), *self.place(lambda: self._rs.fixture_pose("bowl")[0], 0.06)]


class StackExpert(TabletopExpert):
    """Stack: pick the blue cube, lower it onto the yellow one, let go."""

    def phases(self) -> list[Phase]:
        yellow = self._rs.task.cube("yellow")
        return [*self.pick("blue"), *self.place(lambda: self.cube("yellow"), 2 * yellow.half + 0.025)]


class CloseBoxExpert(TabletopExpert):
    """CloseBox: the cube out of the box into the bowl, then the lid's top edge pushed past upright."""

    carry_z = 0.30  # over the open lid's top edge (0.25 m above the table)

    def phases(self) -> list[Phase]:
        rs = self._rs
        box, box_rot = rs.fixture_pose("box")
        back = box_rot[:, 0]  # +x of the box: from the front wall towards the hinge
        hinge = box + back * 0.096 + [0.0, 0.0, 0.063]

        def behind():  # beyond the open lid's top edge, fingers just below it
            return hinge + back * 0.10 + [0.0, 0.0, 0.15]

        def high_behind():
            return behind() + [0.0, 0.0, 0.08]

        def push():  # towards the robot, through the lid's upright position
            return hinge - back * 0.06 + [0.0, 0.0, 0.13]

        def press():  # over the shut lid's middle
            return hinge - back * 0.10 + [0.0, 0.0, 0.05]

        return [*self.pick("cube"), *self.place(lambda: rs.fixture_pose("bowl")[0], 0.06),
                Phase(high_behind, CLOSED, lambda e: e < 0.015),
                Phase(behind, CLOSED, lambda e: e < 0.01),
                Phase(push, CLOSED, lambda e: e < 0.01, speed=0.5),
                Phase(press, CLOSED, lambda e: e < 0.01, max_steps=200)]
