"""Scripted experts of the UR5e + LEAP hand replicas: arm waypoints through the OSC pose controller and
hand postures.

The arm follows a list of phases (:class:`PhaseExpert`: end-effector waypoints through the OSC pose
controller, each ended by a position tolerance, the hand coming to rest, or a step budget); each
phase's "grip" is a hand posture (16 joint angles) that the hand's position servos track. Not yet
memoryless, unlike the gripper replicas' experts (:mod:`h2r_envs.ur5gripper.expert`). Grasps are
power grasps from above: the palm over the object, the fingers curling round it from one side and
the thumb from the other (:data:`CLOSED`).
StandCup turns the hand 90 degrees about its closing axis once the cup is lifted, so that the cup
comes upright, base down; OpenBox lifts the lid's lip with the straight fingers from below and
follows the lid round its hinge until it is past upright.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.osc import from_rotvec, pose_action, rz, wrap, yaw
from h2r_envs.ur5leap.hand import OPEN_POSTURE, joint_targets

#: Hand postures (rad), joint order as :data:`h2r_envs.ur5leap.hand.JOINTS`.
APPROACH = np.array([0.2, 0.0, 0.1, 0.1] * 3 + [0.6, 0.0, 0.0, 0.0])
CLOSED = np.array([1.0, 0.0, 1.0, 0.7] * 3 + [1.1, 0.9, 0.6, 0.4])
FLAT = np.array([0.0, 0.0, 0.0, 0.0] * 3 + [0.0, 1.57, 0.0, 0.0])  # the thumb folded along the fingers
#: How high (m) above the table the arm carries an object.
CARRY_Z = 0.16
#: Action scale while travelling (approaching and carrying use less than full speed).
SPEED = 0.6
#: The hand has stopped when its joints move less than this (rad) per step.
GRIPPER_STILL = 0.002


@dataclass
class Phase:
    """One phase: where the site goes, the hand posture, when it is done."""

    target: Callable[[], np.ndarray]
    grip: np.ndarray
    done: Callable[[float], bool]
    """Position error (m) -> done."""
    min_steps: int = 0
    max_steps: int = 120
    speed: float = SPEED


class PhaseExpert(Expert):
    """The phase machinery: a subclass lists its phases in :meth:`phases`; each runs until its ``done``
    (after ``min_steps``) or ``max_steps``. Not memoryless (its phase and step count are kept between
    steps), so it cannot label states off its own path."""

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

    def cube(self, name: str) -> np.ndarray:
        return self._rs.cube_pos(name)

    def gripper_still(self) -> bool:
        q = np.array(self.env.agent_pos()[7:])  # the hand's joints
        still = self._last_grip is not None and float(np.abs(q - self._last_grip).max()) < GRIPPER_STILL
        self._last_grip = q
        return still

    def hand_action(self, grip) -> np.ndarray:
        raise NotImplementedError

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


class LeapExpert(PhaseExpert):
    """The gripper replicas' phases with hand postures; a subclass lists its phases."""

    #: Site height (m) above an object's origin when grasping it.
    grasp_dz = 0.07

    def reset(self, env) -> None:
        rs = env.unwrapped.robosuite_env
        g = rs.robots[0].part_controllers["right_gripper"]
        self._lo, self._hi = np.array(g.actuator_min), np.array(g.actuator_max)
        self._hand = rs.sim.model.body_name2id("gripper0_right_leap_hand")
        super().reset(env)

    def hand_x(self) -> np.ndarray:
        """The world direction the straight fingers point in."""
        return np.array(self._rs.sim.data.body_xmat[self._hand]).reshape(3, 3)[:, 0]

    def turn_fingers_to(self, heading: float) -> np.ndarray:
        """The gripper-down rotation with the fingers pointing along ``heading`` (rad, modulo pi)."""
        now = math.atan2(self.hand_x()[1], self.hand_x()[0])
        _, cur = self.env.eef_pose()
        return rz(wrap(heading - now, math.pi)) @ cur

    def hand_z(self) -> np.ndarray:
        """The world direction out of the palm."""
        return np.array(self._rs.sim.data.body_xmat[self._hand]).reshape(3, 3)[:, 2]

    def grasp_point(self, name: str) -> np.ndarray:
        """Where on the object the hand closes (its origin; a subclass may shift it)."""
        return self.cube(name)

    def grasp(self, name: str, heading, *, carry: bool = True) -> list[Phase]:
        """Above the object with the fingers along ``heading()``, down, close the hand, lift."""
        def above():
            if self._count == 0:
                self._rot = self.turn_fingers_to(heading())
            return self.grasp_point(name) + [0.0, 0.0, 0.20]

        def at():
            return self.grasp_point(name) + [0.0, 0.0, self.grasp_dz]

        phases = [Phase(above, APPROACH, lambda e: e < 0.01),
                  Phase(at, APPROACH, lambda e: e < 0.006, speed=0.4),
                  Phase(lambda: self._hold, CLOSED, lambda e: self.gripper_still(), min_steps=10, max_steps=40)]
        if carry:
            phases.append(Phase(lambda: np.array([*self._hold[:2], self._table_z + self.carry_z]), CLOSED,
                                lambda e: e < 0.02))
        return phases

    def hand_action(self, grip) -> np.ndarray:
        return joint_targets(grip, self._lo, self._hi)  # a phase's grip is a hand posture


class GraspChickenExpert(LeapExpert):
    """GraspChicken: fingers across the chicken's body, a power grasp, into the bowl, open."""

    carry_z = 0.22

    def phases(self) -> list[Phase]:
        rs = self._rs
        heading = lambda: yaw(rs.cube_rot("chicken")) + math.pi / 2  # across its body

        def over_bowl():
            return np.array([*rs.fixture_pose("bowl")[0][:2], self._table_z + self.carry_z])

        def in_bowl():
            return np.array([*rs.fixture_pose("bowl")[0][:2], self._table_z + 0.11])

        return [*self.grasp("chicken", heading),
                Phase(over_bowl, CLOSED, lambda e: e < 0.01),
                Phase(in_bowl, CLOSED, lambda e: e < 0.008, speed=0.4),
                Phase(lambda: self._hold, OPEN_POSTURE, lambda e: self.gripper_still(), min_steps=6, max_steps=30),
                Phase(over_bowl, OPEN_POSTURE, lambda e: e < 0.02)]


class StandCupExpert(LeapExpert):
    """StandCup: grasp the lying cup across its axis, lift, turn it base-down, set it on the table, open."""

    carry_z = 0.20
    grasp_dz = 0.02  # the cup's origin is its centre: the fingertips must reach below it
    #: How far (m) from the cup's middle towards its rim the hand closes, so that once the cup is
    #: turned upright its base hangs below the palm's edge.
    toward_rim = 0.03

    def grasp_point(self, name: str) -> np.ndarray:
        a = self._rs.cube_rot(name)[:, 2]
        return self.cube(name) + self.toward_rim * np.array([a[0], a[1], 0.0])

    def phases(self) -> list[Phase]:
        rs = self._rs

        def cup_axis():
            return rs.cube_rot("cup")[:, 2]  # base -> rim, horizontal while it lies

        def heading():  # fingers across the cup's axis
            a = cup_axis()
            return math.atan2(a[1], a[0]) + math.pi / 2

        def turn():  # turn about the fingers' closing line (the hand's x) so the cup's axis points up
            if self._count == 0:
                a = cup_axis()
                flat = np.array([a[0], a[1], 0.0]) / max(1e-6, math.hypot(a[0], a[1]))
                axis = np.cross(flat, [0.0, 0.0, 1.0])  # rotating about it takes the rim end up
                _, cur = self.env.eef_pose()
                self._rot = from_rotvec(axis * math.pi / 2) @ cur
            return self._hold

        def down():  # the cup's base onto the table
            c = self.cube("cup")
            return self.env.eef_pose()[0] + [0.0, 0.0, self._table_z + 0.052 - c[2]]

        def back_off():  # out of the palm's way, then up
            if self._count == 0:
                self._away = self._hold - self.hand_z() * 0.08
            return self._away

        return [*self.grasp("cup", heading),
                Phase(turn, CLOSED, lambda e: self._rot_err() < 0.05, min_steps=5, max_steps=80),
                Phase(down, CLOSED, lambda e: e < 0.006, speed=0.3, max_steps=60),
                Phase(lambda: self._hold, APPROACH, lambda e: self.gripper_still(), min_steps=6, max_steps=30),
                Phase(back_off, APPROACH, lambda e: e < 0.01, speed=0.4),
                Phase(lambda: self._away + [0.0, 0.0, 0.10], APPROACH, lambda e: e < 0.02)]

    def _rot_err(self) -> float:
        _, cur = self.env.eef_pose()
        return float(np.linalg.norm(pose_action(np.zeros(3), self._rot, 0.0, np.zeros(3), cur)[0][3:6]) * 0.2)


class OpenBoxExpert(LeapExpert):
    """OpenBox: straight fingers under the lid's lip, then round the hinge until the lid is past upright."""

    def phases(self) -> list[Phase]:
        rs = self._rs
        box, box_rot = rs.fixture_pose("box")
        back = box_rot[:, 0]  # from the front wall towards the hinge
        hinge = box + back * 0.096 + [0.0, 0.0, 0.063]
        heading = math.atan2(back[1], back[0])

        tip = rs.sim.model.site_name2id("gripper0_right_mf_tip")

        def tip_offset() -> np.ndarray:  # from the site to the middle finger's tip, in the world
            return np.array(rs.sim.data.site_xpos[tip]) - self.env.eef_pose()[0]

        def lip(q: float, under: float) -> np.ndarray:  # a point ``under`` below the lip at lid angle q
            r = 0.21
            p = hinge + back * (-r * math.cos(q)) + [0.0, 0.0, r * math.sin(q)]
            normal = back * (-math.sin(q)) - np.array([0.0, 0.0, math.cos(q)])  # away from the lid's top
            return p + normal * under

        def start():
            if self._count == 0:
                self._rot = self.turn_fingers_to(heading)
            return lip(0.0, 0.03) - back * 0.06 - tip_offset()

        def under_lip():
            return lip(0.0, 0.012) - tip_offset()

        def follow():  # stay under the lip, 0.3 rad ahead of the lid
            q = min(rs.hinge_angle() + 0.3, 2.0)
            return lip(q, 0.012) - tip_offset()

        return [Phase(lambda: start() + [0.0, 0.0, 0.12], FLAT, lambda e: e < 0.015),
                Phase(start, FLAT, lambda e: e < 0.008, speed=0.4),
                Phase(under_lip, FLAT, lambda e: e < 0.006, speed=0.4),
                Phase(follow, FLAT, lambda e: False, speed=0.5, max_steps=200)]
