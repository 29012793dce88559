"""Scripted experts of the UR5e + LEAP hand replicas, as memoryless state feedback
(:mod:`h2r_envs.experts.feedback`, bound to the one arm by
:class:`h2r_envs.ur5gripper.expert.TabletopFeedback`; :class:`HandFeedback`).

Each step the expert reads the object, the hand's pose and its finger joints, and acts from that
alone -- no phases, no step counters, no waiting for the fingers to stop. A command's grip is a hand
posture (16 joint angles) that the hand's position servos track, approached at most
:data:`FINGER_STEP` a step: open (:data:`APPROACH`, a slightly curled open hand) or closed
(:data:`CLOSED`, a power grasp: the fingers curl round the object from one side and the thumb from
the other). The hand holds an object when it touches it with its fingers past :data:`FIRM` of the
way to closed; only then does it lift it.

* GraspChicken: down onto the chicken with the fingers across its body, close, carry it over the
  bowl, open.
* StandCup: down onto the lying cup across its axis (a little towards its rim), close, lift it off
  the table; turn the hand by the cup's current tilt (the smallest rotation that takes its axis
  upright), slowly, over where it is (kept within :data:`CUP_SET_LO` .. :data:`CUP_SET_HI`, in easy
  reach); lower it onto its base and open once it rests there or the wrist reaches the table
  (:data:`WRIST_CLEAR`); open on the spot, then draw the hand away from the cup and go home. A cup
  held along the wrong axis (knocked in the hand) is dropped and picked again.
* OpenBox: the straight fingers (:data:`FLAT`) come in under the shut lid's lip along a funnel lying
  on its side (the higher the fingertip, the further in front of the lip it stays: :data:`FUNNEL_IN`;
  over the lid it first rises and comes out in front), then follow the lid round its hinge,
  :data:`LEAD` ahead of it, until it falls open. Which it does is read from where the middle
  fingertip is in the lid's frame.
"""

from __future__ import annotations

import math
from typing import ClassVar

import mujoco
import numpy as np

from h2r_envs.experts.feedback import CLOSED as CLOSE
from h2r_envs.experts.feedback import FAST, HOVER, OPEN, SLOPE, SLOW, TURN_OK, Command
from h2r_envs.osc import from_rotvec, rotvec, rz, wrap, yaw
from h2r_envs.ur5gripper.expert import HINGE, TabletopFeedback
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
#: StandCup: held, the cup is turned at the height it was lifted to while tilted more than
#: :data:`CUP_TILTED` (rad), and lowered once within :data:`CUP_TURNED`; it is let go within
#: :data:`CUP_TURNED` of upright, its base within :data:`CUP_SET_DOWN` (m) of the table. Let go and
#: within :data:`CUP_TILTED`, it counts as stood up.
CUP_TURNED, CUP_TILTED, CUP_SET_DOWN = 0.15, 0.3, 0.006
#: StandCup: lying, the cup is lifted this high (m above the table) before the hand turns it.
CUP_LIFTED = 0.10
#: StandCup: the share of a full-speed turn the hand turns the cup at (a fast turn flings it about).
CUP_TURN_SPEED = 0.3
#: StandCup: where the cup is turned and set down (world x, y; m): the region it starts in, in easy reach.
CUP_SET_LO, CUP_SET_HI = np.array([-0.10, -0.11]), np.array([0.03, 0.11])
#: StandCup: the turned hand can lower the cup no further once the arm's wrist is this near (m) the
#: table; it lets go there if the cup's base is within :data:`CUP_DROP` (m) of the table.
WRIST_CLEAR, CUP_DROP = 0.01, 0.05
#: StandCup: held well, the cup's axis lies along the hand's width (the palm's y; at least this cosine);
#: held otherwise (knocked in the hand) no turn of the wrist stands it up: it is dropped and picked again.
CUP_ACROSS = 0.7
WRIST_GEOMS = ("robot0_forearm_col", "robot0_wrist1_col", "robot0_wrist2_col", "robot0_wrist3_col")
#: OpenBox: the lip's distance (m) from the lid's hinge (:data:`h2r_envs.ur5gripper.expert.HINGE`: the
#: CloseBox box, with a lip), from ``box.xml``.
LIP = 0.21
#: OpenBox: how far (m) below the lid the fingertip lifts it; how far in front of the lip it goes
#: while above its height; how far ahead of the lid (rad) it follows it.
UNDER_LIP, FRONT, LEAD = 0.012, 0.06, 0.3
#: OpenBox: the fingertip comes in under the lip along a funnel lying on its side: this far (m) in front
#: of the lip per m it is above its height under it; over the lid it first rises this high (m) above it.
FUNNEL_IN, RISE = 4.0, 0.04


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


class StandCupExpert(HandFeedback):
    """StandCup: grasp the lying cup across its axis, lift it, turn it upright, set it on its base, open
    (see the module docstring)."""

    carry_z = 0.20
    grasp_dz = 0.02  # the cup's origin is its centre: the fingertips must reach below it
    #: How far (m) from the cup's middle towards its rim the hand closes, so that once the cup is turned
    #: upright its base hangs below the palm's edge.
    toward_rim = 0.03

    def reset(self, env) -> None:
        super().reset(env)
        m = self._rs.sim.model
        self._table_geom = m.geom_name2id("table_collision")
        self._wrist = [m.geom_name2id(g) for g in WRIST_GEOMS]

    def wrist_clearance(self) -> float:
        """The distance (m; at most 5 cm) between the table and the nearest of the arm's wrist links."""
        m, d = self._rs.sim.model._model, self._rs.sim.data._data
        return min(mujoco.mj_geomDistance(m, d, self._table_geom, g, 0.05, None) for g in self._wrist)

    def holds(self, arm: str, name: str) -> bool:
        """Closed on the cup, touching it or with it off the table (a contact that flickers while the
        fingers grip does not let it go)."""
        lifted = self.pos(name)[2] > self._table_z + self._rs.task.cube(name).half + 0.02
        return self.closure(arm) > FIRM and (bool(self._rs.touches(name)) or lifted)

    def command(self, arm: str) -> Command:
        cup, axis = self.pos("cup"), self._rs.cube_rot("cup")[:, 2]  # base -> rim
        tilt = math.acos(float(np.clip(axis[2], -1.0, 1.0)))
        rest = self._table_z + self._rs.task.cube("cup").rest_upright
        hand, cur = self.eef(arm)
        if not self.holds(arm, "cup"):
            if tilt < CUP_TILTED:  # stood up and let go
                return self.leave(cup, rest)
            flat = np.array([axis[0], axis[1], 0.0])
            flat /= max(1e-6, float(np.linalg.norm(flat)))
            across = self.fingers_along(math.atan2(flat[1], flat[0]) + math.pi / 2)  # it lies at yaw -90 +- 45 deg
            return self.grasp("cup", cup + self.toward_rim * flat, across)
        if abs(float(self.hand_axes()[:, 1] @ axis)) < CUP_ACROSS:  # not across the hand: drop it, pick it again
            return Command(hand, cur, OPEN, SLOW)
        up = upright_turn(axis) @ cur
        travel = self._table_z + self.carry_z
        if tilt > CUP_TILTED:
            if cup[2] < self._table_z + CUP_LIFTED and tilt > math.pi / 4:  # off the table first, then turn
                return Command(np.array([hand[0], hand[1], travel]), cur, CLOSE, FAST)
            over = np.array([*np.clip(hand[:2], CUP_SET_LO, CUP_SET_HI), max(hand[2], travel)])
            return Command(over, up, CLOSE, FAST, turn_speed=CUP_TURN_SPEED)
        spot = np.clip(cup[:2], CUP_SET_LO, CUP_SET_HI)
        target = self._funnel(np.array([*spot, rest - 0.004]), cup, top=travel - rest)
        if tilt > CUP_TURNED and cup[2] - rest > 0.03:
            target[2] = max(target[2], cup[2])  # still turning: no lower
        base = cup[2] - rest
        down = base < CUP_SET_DOWN or (base < CUP_DROP and self.wrist_clearance() < WRIST_CLEAR)
        over = float(np.linalg.norm(cup[:2] - spot)) < 0.02
        grip = OPEN if down and over and tilt < CUP_TURNED else CLOSE
        return Command(target + (hand - cup), up, grip, SLOW, turn_speed=CUP_TURN_SPEED)

    def leave(self, cup: np.ndarray, rest: float) -> Command:
        """Let go of the stood cup: open on the spot, then draw the hand away from it (the turned palm
        faces it), then home."""
        hand, cur = self.eef("arm")
        if float(np.linalg.norm(hand[:2] - cup[:2])) < 0.10 and hand[2] < rest + 0.12:
            if self.closure("arm") > 0.3:
                return Command(hand, cur, OPEN, SLOW)
            away = hand[:2] - cup[:2]
            away /= max(1e-6, float(np.linalg.norm(away)))
            return Command(hand + [0.05 * away[0], 0.05 * away[1], 0.01], cur, OPEN, SLOW)
        return self.retreat("arm")


def upright_turn(a: np.ndarray) -> np.ndarray:
    """The smallest rotation that takes the unit vector ``a`` to the vertical."""
    axis = np.cross(a, [0.0, 0.0, 1.0])
    s = float(np.linalg.norm(axis))
    if s < 1e-9:
        return np.eye(3)
    return from_rotvec(axis / s * math.atan2(s, float(a[2])))


class OpenBoxExpert(HandFeedback):
    """OpenBox: the straight fingers under the lid's lip, then round its hinge until it falls open (see
    the module docstring)."""

    # 1: phases; 2: memoryless, in under the lip only from a box in front of and below it (DP at quick,
    # oracle-state: 2/25, against 10/25 with the phases); 3: a funnel lying on its side, in under the lip
    version = "3"
    postures: ClassVar[dict[float, np.ndarray]] = {OPEN: FLAT, CLOSE: FLAT}

    def reset(self, env) -> None:
        super().reset(env)
        self._tip = self._rs.sim.model.site_name2id("gripper0_right_mf_tip")

    def command(self, arm: str) -> Command:
        box, box_rot = self._rs.fixture_pose("box")
        back = box_rot[:, 0]  # from the front wall towards the hinge
        hinge = box + box_rot @ HINGE
        rot = self.fingers_along(math.atan2(back[1], back[0]), 2 * math.pi)
        q = self._rs.hinge_angle()
        if q > math.pi / 2 + 0.1:  # past upright: it falls open
            return self.retreat(arm)
        hand, _ = self.eef(arm)
        tip = np.array(self._rs.sim.data.site_xpos[self._tip])
        to_tip = tip - hand

        def lid_frame(angle: float) -> tuple[np.ndarray, np.ndarray]:  # along the lid from the hinge; out of its top
            c, s = math.cos(angle), math.sin(angle)
            return np.array([-back[0] * c, -back[1] * c, s]), np.array([back[0] * s, back[1] * s, c])

        along, up = lid_frame(q)
        r, n = float((tip - hinge) @ along), float((tip - hinge) @ up)
        side = abs(float((tip - hinge) @ np.cross(back, [0.0, 0.0, 1.0])))
        lifting = q > 0.03 and abs(r - LIP) < 0.03 and -0.05 < n < 0.0  # (it may lag the lid a little)
        under = LIP - 0.02 < r < LIP + 0.015 and -0.035 < n < -0.002
        if (lifting or under) and side < 0.05:  # lift it round its hinge, LEAD ahead of it
            a, u = lid_frame(min(q + LEAD, 2.0))
            return Command(hinge + a * LIP - u * UNDER_LIP - to_tip, rot, OPEN, 0.5)
        shut_along, shut_up = lid_frame(0.0)
        r, n = float((tip - hinge) @ shut_along), float((tip - hinge) @ shut_up)
        if r < LIP + 0.015 and n > -0.004:  # over the lid or level with its lip: up and out in front of it
            goal_r, goal_n = LIP + FRONT, RISE
        else:  # in front of the lip or below it: a funnel lying on its side, in under it
            goal_r, goal_n = LIP + float(np.clip(FUNNEL_IN * (n + UNDER_LIP), 0.0, FRONT)), -UNDER_LIP
        goal = hinge + shut_along * goal_r + shut_up * goal_n
        near = float(np.linalg.norm(goal - tip)) < HOVER
        return Command(goal - to_tip, rot, OPEN, SLOW if near else FAST)
