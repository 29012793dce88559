"""Memoryless state-feedback experts: each arm's action is a function of the current simulator state alone.

No step counters, no phase variables, no "both arms ready" conjunctions: every step, each arm reads
where the objects and its own hand are, works out which part of its task the state is in (holding
the object? is it over its goal? is the goal free yet?) and acts towards it. So the expert labels any
state -- one off its own path, one a cloned policy reached -- with the action that carries on from
there (what corrective demos need: DART noise on the executed actions, DAgger), and the labels of
nearby states are nearby, which is what makes them imitable.

The pieces an arm's rule is built from (:class:`StateFeedback`):

* :meth:`~StateFeedback.approach` -- a *funnel* down to a grasp point: the hand's height above the
  point is proportional to its horizontal error (clipped to :data:`HOVER`), so a misaligned hand rises
  while it corrects instead of descending onto the object; the gripper closes once the hand is at the
  point, and keeps closing while the fingers are already shut and the hand is within a looser
  tolerance (the state's own hysteresis: no chatter, no memory).
* :meth:`~StateFeedback.carry` -- holding the object, the hand moves so that the *object* reaches a
  goal: lifted straight up first when low and far from it, then over it at the carrying height, then
  down the same kind of funnel; it opens once the object is over the goal at its resting height.
* :meth:`~StateFeedback.retreat` -- done with its part: straight up, then back to where the arm
  starts every episode, open.

Actions come from :func:`h2r_envs.osc.pose_action` (position error / 2 cm, rotation error / 0.2 rad)
scaled by a speed that falls near the object. What the rules read of a robot (its hand's pose, what
it holds, how closed its fingers are, where it starts) comes through a few hooks that each robot's
family binds to its env: the dual-arm replicas (:mod:`h2r_envs.bimanual.feedback`), the single
UR5e + Robotiq (:mod:`h2r_envs.ur5gripper.expert`) and the UR5e + LEAP hand
(:mod:`h2r_envs.ur5leap.expert`, GraspChicken). A family sets its own tolerances and funnel slope
(:attr:`StateFeedback.funnel_slope`, :attr:`~StateFeedback.close_at`, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.osc import pose_action, rotvec, rz, wrap, yaw

OPEN, CLOSED = -1.0, 1.0
#: Height (m) above the table at which held objects travel.
CARRY_Z = 0.18
#: The funnel's most height (m) above a grasp or drop point, and its default slope (height per m of
#: horizontal error).
HOVER, SLOPE = 0.10, 4.0
#: Horizontal error (m) under which the funnel's height is zero.
FUNNEL_FLOOR = 0.003
#: A hand closes within this (m) of its grasp point, horizontally and vertically ...
CLOSE_AT = 0.006
#: ... and keeps closing, with its fingers shut, within this (m).
KEEP_CLOSED = 0.015
#: Rotation error (rad) under which a hand may close.
TURN_OK = 0.12
#: An object is released within this (m) of its goal, horizontally and vertically.
RELEASE_AT = 0.008
#: Fingers closed more than this (share of their travel, beyond any preshape) count as shut: a hand
#: closing on its object then keeps closing within :data:`KEEP_CLOSED`.
SHUT = 0.15
#: How far (share of their range) the fingers may be from a preshape before they are moved to it.
PRESHAPE_SLACK = 0.05
#: What a gentle release opens the fingers to (share of their range from open).
GENTLE = 0.35
#: Action scale far from (travelling) and near (within :data:`HOVER`) the target.
FAST, SLOW = 0.6, 0.4


def level(r: np.ndarray) -> np.ndarray:
    """The rotation nearest ``r`` whose z axis points straight down (an arm's home pose, tilted a few
    degrees, made exact so that grasps are vertical)."""
    x = np.array([r[0, 0], r[1, 0], 0.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, -1.0])
    return np.stack([x, np.cross(z, x), z], axis=1)


@dataclass
class Command:
    """One arm's command of one step: where its end-effector site goes and the gripper."""

    target: np.ndarray
    rot: np.ndarray
    grip: float
    speed: float = FAST
    turn_speed: float = 1.0
    """Scale of the rotation part of the action (a slow tilt when pouring)."""


class StateFeedback(Expert):
    """The shared rules; a robot family binds the hooks, a task's subclass says per arm what to do in
    :meth:`command`."""

    labels_any_state = True
    #: The arms, in the order of their parts of the action.
    arms: tuple[str, ...] = ()
    carry_z = CARRY_Z
    #: The funnel's slope (height per m of horizontal error): steeper, the hand aligns over its point
    #: before it comes down.
    funnel_slope = SLOPE
    #: How near (m) its grasp point a hand closes, how near it keeps closing once its fingers are shut,
    #: and what closure counts as shut.
    close_at, keep_closed, shut = CLOSE_AT, KEEP_CLOSED, SHUT

    def reset(self, env) -> None:
        super().reset(env)
        self._rs = self.env.robosuite_env
        self._table_z = float(self._rs.table_offset[2])
        # constants of the robots (the same in every episode and at every step), so the expert may be
        # bound to an env in the middle of an episode and act as if it had run from the start
        self._home = {arm: self.home_pose(arm)[0] for arm in self.arms}
        self._r0 = {arm: level(self.home_pose(arm)[1]) for arm in self.arms}

    # --- the hooks: what the rules read of a robot -----------------------------------------------------
    def eef(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """``arm``'s end-effector site position and rotation matrix (world)."""
        raise NotImplementedError

    def home_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """Where every episode starts ``arm``'s end-effector site (position, rotation matrix)."""
        raise NotImplementedError

    def pos(self, name: str) -> np.ndarray:
        """Object ``name``'s origin (world)."""
        raise NotImplementedError

    def holds(self, arm: str, name: str) -> bool:
        raise NotImplementedError

    def closure(self, arm: str) -> float:
        """How closed ``arm``'s gripper is, 0 (fully open) to 1."""
        raise NotImplementedError

    def hand(self, arm: str) -> np.ndarray:
        return self.eef(arm)[0]

    # --- the rules -------------------------------------------------------------------------------------
    def _funnel(self, at: np.ndarray, hand: np.ndarray, top: float = HOVER) -> np.ndarray:
        """The target on the way down to ``at`` from ``hand`` (or what it holds): above it by the horizontal
        error times :attr:`funnel_slope`, at most ``top``."""
        xy = float(np.linalg.norm(at[:2] - hand[:2]))
        return at + [0.0, 0.0, float(np.clip((xy - FUNNEL_FLOOR) * self.funnel_slope, 0.0, top))]

    def approach(self, arm: str, at: np.ndarray, rot: np.ndarray, *, preshape: float = 0.0) -> Command:
        """Down the funnel to the grasp point ``at``; close there (see the module docstring). With
        ``preshape`` (a closure, share of the fingers' range) the open fingers are brought to that
        closure on the way (narrower, to clear the walls around the object), not opened fully."""
        hand, cur = self.eef(arm)
        err = at - hand
        xy, dz = float(np.linalg.norm(err[:2])), abs(float(err[2]))
        turn = float(np.linalg.norm(rotvec(rot @ cur.T)))
        closure = self.closure(arm)
        tol = self.keep_closed if closure > preshape + self.shut else self.close_at
        if xy < tol and dz < tol and turn < TURN_OK:
            grip = CLOSED
        elif not preshape:
            grip = OPEN
        else:  # to the preshape and held there
            grip = OPEN if closure > preshape + PRESHAPE_SLACK else CLOSED if closure < preshape - PRESHAPE_SLACK else 0.0
        speed = SLOW if xy < HOVER else FAST
        return Command(self._funnel(at, hand), rot, grip, speed)

    def carry(self, arm: str, name: str, goal: np.ndarray, *, release: bool = True, gentle: bool = False) -> Command:
        """Holding ``name``: move it so that its origin reaches ``goal`` (up, over, down); open there
        (``release=False``: hold it there; ``gentle``: open only a little, see :meth:`release_grip`)."""
        hand, cur = self.eef(arm)
        obj = self.pos(name)
        offset = hand - obj  # where the hand is relative to what it holds
        err = goal - obj
        xy = float(np.linalg.norm(err[:2]))
        travel = max(self._table_z + self.carry_z, goal[2] + HOVER)
        rot = self._r_now(arm, cur)
        if xy > 0.05 and obj[2] < travel - 0.05:
            # low and far from the goal: straight up first (dragging it would knock the others over)
            return Command(np.array([*obj[:2], travel]) + offset, rot, CLOSED, FAST)
        down = self._funnel(goal, obj, top=travel - goal[2])
        grip = CLOSED
        if release and xy < RELEASE_AT and abs(float(err[2])) < RELEASE_AT:
            grip = self.release_grip(arm) if gentle else OPEN
        return Command(down + offset, rot, grip, SLOW if xy < HOVER else FAST)

    def _r_now(self, arm: str, cur: np.ndarray) -> np.ndarray:
        """Holding something: keep the hand pointing down at its current heading."""
        return rz(wrap(yaw(cur) - yaw(self._r0[arm]), 2 * np.pi)) @ self._r0[arm]

    def release_grip(self, arm: str) -> float:
        """Open a little: open while the fingers are closed more than :data:`GENTLE`, then hold them (``0``)."""
        return OPEN if self.closure(arm) > GENTLE else 0.0

    def retreat(self, arm: str, *, gentle_below: float | None = None) -> Command:
        """Up to the carrying height, then home; open (below ``gentle_below``, a height: only a little, see
        :meth:`release_grip`)."""
        hand = self.hand(arm)
        carry = self._table_z + self.carry_z
        home = self._home[arm]
        grip = self.release_grip(arm) if gentle_below is not None and hand[2] < gentle_below else OPEN
        if hand[2] < min(carry, float(home[2])) - 0.03 and float(np.linalg.norm(home[:2] - hand[:2])) > 0.05:
            return Command(np.array([*hand[:2], carry]), self._r0[arm], grip, FAST)
        return Command(home, self._r0[arm], grip, FAST)

    def turned(self, arm: str, angle: float) -> np.ndarray:
        """``arm``'s down-pointing gripper turned by ``angle`` about the vertical from its home heading."""
        return rz(angle) @ self._r0[arm]

    def hold(self, arm: str, where: np.ndarray, grip: float) -> Command:
        """Wait at ``where`` (the hand's position), pointing down at the current heading."""
        _, cur = self.eef(arm)
        return Command(where, self._r_now(arm, cur), grip, FAST)

    def command(self, arm: str) -> Command:
        raise NotImplementedError

    def hand_action(self, arm: str, grip: float) -> np.ndarray:
        """The gripper's part of ``arm``'s action for a command's ``grip`` (a two-finger gripper: the one
        number itself)."""
        return np.array([grip])

    # --- the loop -----------------------------------------------------------------------------------
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        parts = []
        for arm in self.arms:
            c = self.command(arm)
            pos, cur = self.eef(arm)
            a, _, _ = pose_action(c.target, c.rot, 0.0, pos, cur)
            a[:3] *= c.speed
            a[3:6] *= c.turn_speed
            parts.append(np.concatenate([a[:6], self.hand_action(arm, c.grip)]))
        return np.concatenate(parts).astype(np.float32)
