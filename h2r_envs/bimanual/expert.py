"""Scripted experts of the dual-arm replicas: both end-effectors driven through waypoints together.

A task is a list of :class:`Step`\\ s; each gives every arm a :class:`Move` (a target pose for its
end-effector site, read from the simulator every step, a gripper command and the condition that ends
it) or leaves it holding still. A step ends when every moving arm's condition holds, so the arms
coordinate at step boundaries (the left arm lets go of the toy only once the right one has closed
on it). Actions come from :func:`h2r_envs.osc.pose_action` (position error / 2 cm, rotation error /
0.2 rad) per arm, scaled by the move's speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.bimanual.layout import ARMS
from h2r_envs.experts.base import Expert
from h2r_envs.osc import pose_action, rz, wrap, yaw

OPEN, CLOSED = -1.0, 1.0
#: How high (m) above the table the arms carry things.
CARRY_Z = 0.18
#: Action scale while travelling.
SPEED = 0.6
#: A move is done only with its end-effector within this of its orientation (rad).
TURN_DONE = 0.1
#: A gripper has stopped when its joints move less than this (rad) per step.
GRIPPER_STILL = 0.002


@dataclass
class Move:
    """One arm's part of a step: go to ``target()`` with the gripper at ``grip`` until ``done``."""

    target: Callable[[], np.ndarray] | None
    """``None``: stay where the arm was when the step began."""
    grip: float
    """The gripper command: ``OPEN``, ``CLOSED``, or ``0`` (the fingers stay where they are)."""
    done: Callable[[float], bool] = lambda e: e < 0.01
    """Position error (m) -> done (the rotation must also be within :data:`TURN_DONE`)."""
    speed: float = SPEED
    rot: Callable[[], np.ndarray] | None = None
    """The end-effector orientation to turn to, read when the step begins (``None``: keep the last one)."""
    turn_speed: float = 1.0
    """Scale of the rotation part of the action (a slow tilt when pouring)."""


@dataclass
class Step:
    """Both arms' moves (an arm not named holds its pose and grip) and the step's length limits."""

    moves: dict[str, Move]
    min_steps: int = 0
    max_steps: int = 150


def level(r: np.ndarray) -> np.ndarray:
    """The rotation nearest ``r`` whose z axis points straight down (an arm's start pose, tilted a few
    degrees, made exact so that grasps are vertical)."""
    x = np.array([r[0, 0], r[1, 0], 0.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, -1.0])
    return np.stack([x, np.cross(z, x), z], axis=1)


def together(*sequences: list[Step]) -> list[Step]:
    """Steps of different arms run side by side: step ``k`` holds every sequence's ``k``-th moves and ends
    when all of them are done (a shorter sequence's arm holds still after its last step)."""
    out = []
    for k in range(max(len(s) for s in sequences)):
        steps = [s[k] for s in sequences if k < len(s)]
        moves = {arm: m for st in steps for arm, m in st.moves.items()}
        out.append(Step(moves, max(st.min_steps for st in steps), max(st.max_steps for st in steps)))
    return out


class BimanualExpert(Expert):
    """The shared step machinery; a subclass lists its steps in :meth:`steps`."""

    version = "1"
    carry_z = CARRY_Z

    def reset(self, env) -> None:
        super().reset(env)
        self._rs = self.env.robosuite_env
        self._table_z = float(self._rs.table_offset[2])
        self._start = {arm: self.env.eef_pose(arm)[0] for arm in ARMS}
        self._r0 = {arm: level(self.env.eef_pose(arm)[1]) for arm in ARMS}
        self._rot = dict(self._r0)
        self._grip = {arm: OPEN for arm in ARMS}
        self._last_q = {arm: None for arm in ARMS}
        self._last_pos = dict(self._start)
        self._moved: dict[str, list] = {arm: [] for arm in ARMS}
        self._steps = self.steps()
        self._i, self._count = 0, 0

    def steps(self) -> list[Step]:
        raise NotImplementedError

    # --- helpers the steps use ----------------------------------------------------------------------
    def pos(self, name: str) -> np.ndarray:
        return self._rs.part_pos(name)

    def grasp_rot(self, arm: str, name: str, period: float = math.pi / 2) -> np.ndarray:
        """``arm``'s down-pointing gripper turned to the part's yaw modulo ``period``."""
        r0 = self._r0[arm]
        return rz(wrap(yaw(self._rs.part_rot(name)) - yaw(r0), period)) @ r0

    def turned(self, arm: str, angle: float) -> np.ndarray:
        """``arm``'s down-pointing gripper turned by ``angle`` about the vertical from its start."""
        return rz(angle) @ self._r0[arm]

    def still(self, arm: str) -> bool:
        """``arm``'s gripper joints stopped moving since the last call."""
        q = self.env.gripper_qpos(arm)
        last, self._last_q[arm] = self._last_q[arm], q
        return last is not None and float(np.abs(q - last).max()) < GRIPPER_STILL

    def stalled(self, arm: str) -> bool:
        """``arm``'s end-effector moved less than 0.5 mm in each of the last 5 steps (what it carries rests on
        something short of the target)."""
        moved = self._moved[arm]
        return len(moved) >= 5 and max(moved[-5:]) < 5e-4

    def held(self, arm: str) -> np.ndarray:
        """Where ``arm``'s site was when the current step began."""
        return self._hold[arm]

    def grasp(self, arm: str, at: Callable[[], np.ndarray], rot: Callable[[], np.ndarray] | None = None) -> list[Step]:
        """Above ``at()``, down to it, close until the fingers stop."""
        return [Step({arm: Move(lambda: at() + [0.0, 0.0, 0.10], OPEN, rot=rot)}),
                Step({arm: Move(at, OPEN, lambda e: e < 0.005, speed=0.4)}),
                Step({arm: Move(None, CLOSED, lambda e: self.still(arm))}, min_steps=4, max_steps=40)]

    def pick(self, arm: str, at: Callable[[], np.ndarray], rot: Callable[[], np.ndarray] | None = None,
             lift_to: float | None = None) -> list[Step]:
        """:meth:`grasp`, then lift (to ``lift_to`` above the table; default :attr:`carry_z`)."""
        z = self.carry_z if lift_to is None else lift_to
        return [*self.grasp(arm, at, rot),
                Step({arm: Move(lambda: np.array([*self.held(arm)[:2], self._table_z + z]), CLOSED,
                                lambda e: e < 0.02)})]

    def place(self, arm: str, goal: Callable[[], np.ndarray], drop_z: float, release_steps: int | None = None) -> list[Step]:
        """Carry over ``goal()`` (xy), lower to ``drop_z`` above the table (or until what it holds rests on
        something), open until still, back up. With ``release_steps`` the fingers open only that many steps
        and stay there while the hand rises 5 cm (a finger opening fully would push what stands around the
        object, the blue bowl round the green one), then open fully."""
        def over():
            return np.array([*goal()[:2], self._table_z + self.carry_z])

        lower = [Step({arm: Move(over, CLOSED)}),
                 Step({arm: Move(lambda: np.array([*goal()[:2], self._table_z + drop_z]), CLOSED,
                                 lambda e: self.stalled(arm) or e < 0.006, speed=0.4)})]
        if release_steps is None:
            release = [Step({arm: Move(None, OPEN, lambda e: self.still(arm))}, min_steps=4, max_steps=40)]
        else:
            release = [Step({arm: Move(None, OPEN, lambda e: True)}, min_steps=release_steps, max_steps=release_steps),
                       Step({arm: Move(lambda: self.held(arm) + [0.0, 0.0, 0.05], 0.0, lambda e: e < 0.01)})]
        return [*lower, *release, Step({arm: Move(over, OPEN, lambda e: e < 0.03)})]

    def home(self, arm: str) -> Step:
        """``arm`` back to where it started the episode, open (out of the other arm's way)."""
        start = self._start[arm]
        return Step({arm: Move(lambda: start, OPEN, lambda e: e < 0.03, rot=lambda: self._r0[arm])})

    # --- the loop -------------------------------------------------------------------------------------
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        poses = {arm: self.env.eef_pose(arm) for arm in ARMS}
        for arm, (p, _) in poses.items():
            self._moved[arm].append(float(np.linalg.norm(p - self._last_pos[arm])))
            self._last_pos[arm] = p
        if self._count == 0:
            self._hold = {arm: p for arm, (p, _) in poses.items()}
            self._moved = {arm: [] for arm in ARMS}
        step = self._steps[min(self._i, len(self._steps) - 1)]
        parts, done = [], True
        for arm in ARMS:
            pos, cur = poses[arm]
            move = step.moves.get(arm)
            if move is None:
                a, _, _ = pose_action(self._hold[arm], self._rot[arm], 0.0, pos, cur)
                grip = self._grip[arm]
            else:
                if move.rot is not None and self._count == 0:
                    self._rot[arm] = move.rot()
                target = self._hold[arm] if move.target is None else move.target()
                a, e, turn = pose_action(target, self._rot[arm], 0.0, pos, cur)
                a[:3] *= move.speed
                a[3:6] *= move.turn_speed
                grip = self._grip[arm] = move.grip
                done = move.done(e) and turn < TURN_DONE and done
            parts.append(np.concatenate([a[:6], [grip]]))
        self._count += 1
        if self._i < len(self._steps) - 1 and ((done and self._count >= step.min_steps) or self._count >= step.max_steps):
            self._i, self._count = self._i + 1, 0
        return np.concatenate(parts).astype(np.float32)
