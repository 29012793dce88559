"""Scripted experts of the UR5e + LEAP hand replicas.

GraspChicken's is memoryless state feedback (:mod:`h2r_envs.experts.feedback`, bound to the one arm
by :class:`h2r_envs.ur5gripper.expert.TabletopFeedback`; :class:`HandFeedback`): each step it reads
the chicken, the bowl, the hand's pose and its finger joints, and acts from that alone -- no phases,
no step counters, no waiting for the fingers to stop. A command's grip is a hand posture (16 joint
angles) that the hand's position servos track, approached at most :data:`FINGER_STEP` a step: open
(:data:`APPROACH`, a slightly curled open hand) or closed (:data:`CLOSED`, a power grasp: the fingers
curl round the object from one side and the thumb from the other). The hand holds the chicken when it
touches it with its fingers past :data:`FIRM` of the way to closed; only then does it lift it, carry
it over the bowl and open.

StandCup's and OpenBox's still follow a list of phases (:class:`PhaseExpert`: end-effector
waypoints, each ended by a position tolerance, the hand coming to rest, or a step budget; not
memoryless, so they cannot label states off their own path): StandCup turns the hand 90 degrees about
its closing axis once the cup is lifted, so that the cup comes upright, base down; OpenBox lifts the
lid's lip with the straight fingers from below and follows the lid round its hinge until it is past
upright.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.experts.feedback import CLOSED as CLOSE
from h2r_envs.experts.feedback import FAST, HOVER, OPEN, SLOPE, SLOW, TURN_OK, Command
from h2r_envs.osc import from_rotvec, pose_action, rotvec, rz, wrap, yaw
from h2r_envs.ur5gripper.expert import TabletopFeedback
from h2r_envs.ur5gripper.tasks import BOWL_INNER
from h2r_envs.ur5leap.hand import joint_targets

#: Hand postures (rad), joint order as :data:`h2r_envs.ur5leap.hand.JOINTS`.
APPROACH = np.array([0.2, 0.0, 0.1, 0.1] * 3 + [0.6, 0.0, 0.0, 0.0])
CLOSED = np.array([1.0, 0.0, 1.0, 0.7] * 3 + [1.1, 0.9, 0.6, 0.4])
FLAT = np.array([0.0, 0.0, 0.0, 0.0] * 3 + [0.0, 1.57, 0.0, 0.0])  # the thumb folded along the fingers
#: The fingers' flexion joints (index, middle, ring: mcp, pip, dip): how closed the hand is is read there.
FLEXION = np.array([i * 4 + j for i in range(3) for j in (0, 2, 3)])
#: The most (rad) a joint's target leads the joint.
FINGER_STEP = 0.25
#: The hand holds firmly once its flexion joints are this share of the way from open to closed.
FIRM = 0.85
#: GraspChicken: the chicken's origin over the bowl when it is let go (m above the table).
CHICKEN_DROP_Z = 0.056


def hand_references(env) -> tuple[np.ndarray, np.ndarray, int]:
    """The hand's joint-target ranges (low, high; rad) and its body's id in ``env``'s model."""
    rs = env.unwrapped.robosuite_env
    g = rs.robots[0].part_controllers["right_gripper"]
    return np.array(g.actuator_min), np.array(g.actuator_max), rs.sim.model.body_name2id("gripper0_right_leap_hand")


def hand_frame(rs, hand: int) -> np.ndarray:
    """The hand body's axes in the world (columns): x along the straight fingers, z out of the palm."""
    return np.array(rs.sim.data.body_xmat[hand]).reshape(3, 3)


class HandFeedback(TabletopFeedback):
    """The UR5e + LEAP hand bound to the state-feedback rules; a subclass says what to do in :meth:`command`."""

    version = "2"  # 1: phases (waypoints, each grasp ended when the fingers stopped moving)
    funnel_slope = SLOPE
    #: Site height (m) above an object's origin when grasping it.
    grasp_dz = 0.07
    #: The hand closes nearer its grasp point than a gripper (its knuckles flick a small object away
    #: otherwise); the fingers push the object about while they close, so it keeps closing within a
    #: wider distance, once they have begun to.
    close_at, keep_closed, shut = 0.003, 0.08, 0.05
    #: The posture of each grip command.
    postures: ClassVar[dict[float, np.ndarray]] = {OPEN: APPROACH, CLOSE: CLOSED}

    def reset(self, env) -> None:
        self._lo, self._hi, self._hand = hand_references(env)
        super().reset(env)
        # the hand keeps the home pose's few degrees of tilt: the grasps were tuned with it (levelled,
        # the ring finger's knuckle flicks the chicken away as the hand closes)
        self._r0 = {"arm": self.home_pose("arm")[1]}
        # where the straight fingers point, in the end-effector site's frame: a constant of the hand
        # (rounded, so that an expert bound at any step reads the same bits)
        _, cur = self.eef("arm")
        self._fingers = np.round(cur.T @ self.hand_axes()[:, 0], 9)

    def hand_axes(self) -> np.ndarray:
        """The hand body's axes in the world: x along the straight fingers, z out of the palm."""
        return hand_frame(self._rs, self._hand)

    def holds(self, arm: str, name: str) -> bool:
        """The hand touches ``name`` with its fingers closed."""
        return bool(self._rs.touches(name)) and self.closure(arm) > FIRM

    def closure(self, arm: str) -> float:
        q = np.asarray(self.env.agent_pos()[7:])[FLEXION]
        return float(np.mean((q - APPROACH[FLEXION]) / (CLOSED[FLEXION] - APPROACH[FLEXION])))

    def hand_action(self, arm: str, grip: float) -> np.ndarray:
        """The grip's posture, approached at most :data:`FINGER_STEP` a step from where the joints are (a
        jump to the closed posture swings the fingers fast enough to flick the chicken away)."""
        q = np.asarray(self.env.agent_pos()[7:])
        return joint_targets(q + np.clip(self.postures[grip] - q, -FINGER_STEP, FINGER_STEP), self._lo, self._hi)

    def fingers_along(self, heading: float, period: float = math.pi, centre: float = 0.0) -> np.ndarray:
        """The palm-down rotation whose fingers point along ``heading`` (rad, modulo ``period``): turned from
        the home pose's fingers by the angle within ``period / 2`` of ``centre`` -- a task puts ``centre``
        in the middle of its objects' headings, so that the turn never jumps by ``period`` within them."""
        r0 = self._r0["arm"]
        f = r0 @ self._fingers
        return rz(wrap(heading - math.atan2(f[1], f[0]) - centre, period) + centre) @ r0

    def grasp(self, name: str, at: np.ndarray, rot: np.ndarray) -> Command:
        """Down the funnel onto ``at`` (the object's grasp point) with the hand at ``rot``, close there. The
        fingers push the object about as they close: once they have begun to (a closure past
        :attr:`shut`) they go on closing while it is within :attr:`keep_closed`, the hand staying where
        it is; closed on nothing, they open."""
        hand, cur = self.eef("arm")
        point = at + [0.0, 0.0, self.grasp_dz]
        err = point - hand
        xy, dz = float(np.linalg.norm(err[:2])), abs(float(err[2]))
        closure = self.closure("arm")
        if closure > FIRM and not self._rs.touches(name):  # closed on nothing: open, then again
            return Command(self._funnel(point, hand), rot, OPEN, SLOW)
        if closure > self.shut and xy < self.keep_closed and dz < self.keep_closed:
            return Command(hand, rot, CLOSE, SLOW)  # where it is: following the object would push it on
        turn = float(np.linalg.norm(rotvec(rot @ cur.T)))
        if xy < self.close_at and dz < self.close_at and turn < TURN_OK:
            return Command(point, rot, CLOSE, SLOW)
        return Command(self._funnel(point, hand), rot, OPEN, SLOW if xy < HOVER else FAST)


class GraspChickenExpert(HandFeedback):
    """GraspChicken: the fingers across the chicken's body, a power grasp, into the bowl, open."""

    carry_z = 0.22

    def command(self, arm: str) -> Command:
        goal = self.bowl_goal(CHICKEN_DROP_Z)
        if self.let_go_over("chicken", goal, BOWL_INNER - 0.01):  # (or opening there)
            return self.retreat(arm)
        if self.holds(arm, "chicken"):
            return self.carry(arm, "chicken", goal)
        across = yaw(self._rs.cube_rot("chicken")) + math.pi / 2  # it starts within 30 degrees of yaw 0
        return self.grasp("chicken", self.pos("chicken"), self.fingers_along(across, centre=-math.pi / 2))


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
        self._lo, self._hi, self._hand = hand_references(env)
        super().reset(env)

    def hand_x(self) -> np.ndarray:
        """The world direction the straight fingers point in."""
        return hand_frame(self._rs, self._hand)[:, 0]

    def turn_fingers_to(self, heading: float) -> np.ndarray:
        """The gripper-down rotation with the fingers pointing along ``heading`` (rad, modulo pi)."""
        now = math.atan2(self.hand_x()[1], self.hand_x()[0])
        _, cur = self.env.eef_pose()
        return rz(wrap(heading - now, math.pi)) @ cur

    def hand_z(self) -> np.ndarray:
        """The world direction out of the palm."""
        return hand_frame(self._rs, self._hand)[:, 2]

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
