"""Scripted experts of the Franka Kitchen tasks, as memoryless state feedback in end-effector space.

Each expert names, from the current state alone, where the end effector should be, how it should be
turned and whether the fingers close (:meth:`KitchenExpert.command`); :meth:`KitchenExpert.act` turns
that into the kitchen env's joint-velocity action: a damped least-squares inverse kinematics solve
from the current joints (a few Gauss-Newton steps on a scratch ``MjData``, inside the joint limits,
the null space pulled towards the kitchen env's start posture), a step towards that solution, and the
actuators' gravity load added as a lead (the kitchen's position servos sag under gravity by
``qfrc_bias / kp``; the kitchen env integrates the action from the current joints).

The handles are grasped: the Panda's fingers close along the world x axis while the hand points into
the kitchen (+y), so a vertical bar (the microwave's, the cabinets') is held between them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from h2r_envs.experts.base import Expert

#: Seconds per env step (the kitchen env's ``dt``: frame_skip 40 x 2 ms).
DT = 0.08
#: Largest end-effector speed (m/s) and turn rate (rad/s) an expert asks for.
MAX_SPEED, MAX_TURN = 0.6, 1.5
#: A joint-space approach: joint speed (rad/s) per radian of error, and its limit (rad/s).
JOINT_GAIN, MAX_JOINT_SPEED = 3.0, 1.5
#: Farther than this (m) from the approach point, a handle expert goes there in joint space.
FAR = 0.06
#: The task joint counts as at its start (closed, off) within this (rad or m): only then is the far
#: approach made in joint space (a moved part is re-grasped in end-effector space).
CLOSED = 0.02
#: Finger opening (m, each finger's joint) below which a closed hand holds nothing.
EMPTY_CLOSED = 0.004


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


#: The hand's home heading: pointing into the kitchen (+y), fingers closing along world x.
HAND = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) that turns ``current`` into ``target`` (world frame)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, (target @ current.T).flatten())
    if q[0] < 0:
        q = -q
    return 2.0 * q[1:]


@dataclass(frozen=True)
class Command:
    """Where the end effector should go, turned how, with the fingers closed or not."""

    pos: np.ndarray
    rot: np.ndarray
    close: bool
    speed: float = MAX_SPEED
    joint_space: bool = False
    """Go there in joint space: towards the joints that reach the pose from the start posture (a function
    of the pose alone), at a rate proportional to the joint error -- a far approach whose labels are
    close to linear in the state."""


class KitchenExpert(Expert):
    """Drives the end effector to :meth:`command`'s pose; a subclass says what that is for its task."""

    version = "2"
    labels_any_state = True

    def reset(self, env) -> None:
        super().reset(env)
        e = self.env
        self.model, self.data = e.model, e.data
        self._scratch = mujoco.MjData(self.model)
        self._eef = e.eef_site
        self._joint = self.model.joint(self.spec.params.joint).id
        self._hinged = self.model.jnt_type[self._joint] == mujoco.mjtJoint.mjJNT_HINGE
        self._posture = e.start_qpos[:7]
        self._range = self.model.jnt_range[:7]
        self._gain = self.model.actuator_gainprm[:7, 0]

    # --- what a task expert reads -------------------------------------------------------------
    def eef(self) -> tuple[np.ndarray, np.ndarray]:
        return self.env.eef_pose()

    def handle(self) -> np.ndarray:
        return self.env.handle_pos()

    def joint(self) -> float:
        """The task joint's position."""
        return float(self.data.qpos[self.model.jnt_qposadr[self._joint]])

    def hinge(self) -> tuple[np.ndarray, np.ndarray]:
        """The task joint's anchor and axis (world)."""
        return self.data.xanchor[self._joint].copy(), self.data.xaxis[self._joint].copy()

    def opening(self) -> float:
        """Mean finger joint opening (m; 0.04 fully open)."""
        return float(self.data.qpos[7:9].mean())

    def command(self) -> Command:
        raise NotImplementedError

    # --- command -> action ---------------------------------------------------------------------
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        c = self.command()
        q_now = self.data.qpos[:7].copy()
        if c.joint_space:
            q_goal = self._solve(self._posture, c.pos, c.rot, iterations=60)
            velocity = np.clip(JOINT_GAIN * (q_goal - q_now), -MAX_JOINT_SPEED, MAX_JOINT_SPEED)
            return self._action(velocity, c.close)
        pos, rot = self.eef()
        step = c.pos - pos
        dist = float(np.linalg.norm(step))
        reach = c.speed * DT
        target_pos = c.pos if dist <= reach else pos + step * (reach / dist)
        turn = rotation_error(c.rot, rot)
        angle = float(np.linalg.norm(turn))
        target_rot = c.rot
        if angle > MAX_TURN * DT:
            step_turn = turn * (MAX_TURN * DT / angle)
            target_rot = axis_rotation(step_turn / np.linalg.norm(step_turn), float(np.linalg.norm(step_turn))) @ rot
        q_goal = self._solve(q_now, target_pos, target_rot)
        return self._action((q_goal - q_now) / DT, c.close)

    def _action(self, velocity: np.ndarray, close: bool) -> np.ndarray:
        """The kitchen env's action for joint ``velocity`` (rad/s) with the servos' gravity sag led."""
        action = np.zeros(9)
        action[:7] = (velocity + self.data.qfrc_bias[:7] / self._gain / DT) / 2.0  # the env scales by 2 rad/s
        action[7:] = -1.0 if close else 1.0
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def _solve(self, q0: np.ndarray, pos: np.ndarray, rot: np.ndarray, iterations: int = 8) -> np.ndarray:
        m, s = self.model, self._scratch
        s.qpos[:] = self.data.qpos
        q = q0.copy()
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for _ in range(iterations):
            s.qpos[:7] = q
            mujoco.mj_kinematics(m, s)
            mujoco.mj_comPos(m, s)
            err = np.concatenate([pos - s.site_xpos[self._eef],
                                  0.5 * rotation_error(rot, s.site_xmat[self._eef].reshape(3, 3))])
            mujoco.mj_jacSite(m, s, jp, jr, self._eef)
            jac = np.vstack([jp, jr])[:, :7]
            pinv = jac.T @ np.linalg.inv(jac @ jac.T + 1e-4 * np.eye(6))
            dq = pinv @ err + 0.05 * (np.eye(7) - pinv @ jac) @ (self._posture - q)
            q = np.clip(q + np.clip(dq, -0.2, 0.2), self._range[:, 0] + 0.01, self._range[:, 1] - 0.01)
        return q


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation matrix of ``angle`` (rad) about unit ``axis``, through MuJoCo's quaternion routines
    (``h2r_envs.osc.from_rotvec`` is the same rotation by Rodrigues' formula, but its last bits differ, and
    the experts' recorded trajectories were made with this one)."""
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, np.float64), float(angle))
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, q)
    return r.reshape(3, 3)


class HandleExpert(KitchenExpert):
    """Grasp the element's handle bar and move it along its joint's path to the goal.

    Memoryless: the hand is *holding* when its fingers are closed on something (opening between
    :data:`EMPTY_CLOSED` and :attr:`held`) within :attr:`hold_radius` of the handle; then it moves the
    handle :attr:`lead` further along the joint's path (turning with a hinged part). Otherwise it
    closes once within :attr:`grasp_tolerance` of the grasp point, goes in along the approach line
    once within :attr:`line_tolerance` of it, and else to the approach point :attr:`standoff` in
    front of the grasp point (open)."""

    #: The hand's heading at the closed part (turned with a hinged part's angle).
    grip = HAND
    #: Grasp point relative to the handle site, in the closed part's frame (m).
    grasp_offset = np.array([0.0, -0.01, 0.0])
    #: The approach: from this far (m) in front of the grasp point, along -y of the part's frame.
    standoff = 0.10
    #: Sign of the joint's motion towards the goal.
    direction = 1.0
    #: How far ahead along the path the held handle is led (rad for a hinge, m for a slide).
    lead = 0.25
    grasp_tolerance, line_tolerance, hold_radius, held = 0.012, 0.01, 0.035, 0.03
    pull_speed = 0.25
    #: Make the far approach (more than :data:`FAR` from the approach point, the part at its start) in
    #: joint space. Measured with the harness's BC on ``oracle-state`` (30 demos, 400 epochs, 12 held-out
    #: seeds): SlideCabinet 0 -> 12 of 12, BottomBurner 12 of 12 with it; Microwave 6 -> 1, LightSwitch
    #: 7 -> 0, HingeCabinet 0 either way (and its expert slower, 18/20), so those keep the end-effector
    #: approach.
    far_in_joint_space = False

    def hinge_turn(self, angle: float) -> np.ndarray:
        """The rotation by ``angle`` about a hinged part's axis (identity for a slide)."""
        return axis_rotation(self.hinge()[1], angle) if self._hinged else np.eye(3)

    def path_ahead(self, point: np.ndarray) -> np.ndarray:
        """``point`` moved :attr:`lead` along the joint towards its goal."""
        anchor, axis = self.hinge()
        if self._hinged:
            return anchor + self.hinge_turn(self.direction * self.lead) @ (point - anchor)
        return point + self.direction * self.lead * axis

    def command(self) -> Command:
        turn = self.hinge_turn(self.joint())  # the part's rotation from closed
        grip = turn @ self.grip
        pos, _ = self.eef()
        handle = self.handle()
        grasp = handle + turn @ self.grasp_offset
        holding = EMPTY_CLOSED < self.opening() < self.held and float(np.linalg.norm(pos - handle)) < self.hold_radius
        if holding:  # lead it ahead, the hand turning as the part will
            return Command(self.path_ahead(pos), self.hinge_turn(self.direction * self.lead) @ grip, True,
                           self.pull_speed)
        if float(np.linalg.norm(pos - grasp)) < self.grasp_tolerance:
            return Command(grasp, grip, True)
        out = turn @ np.array([0.0, -1.0, 0.0])
        rel = pos - grasp
        along = float(rel @ out)
        if 0.0 <= along <= self.standoff + 0.02 and float(np.linalg.norm(rel - along * out)) < self.line_tolerance:
            return Command(grasp, grip, False, 0.3)
        approach = grasp + self.standoff * out
        far = (self.far_in_joint_space and float(np.linalg.norm(pos - approach)) > FAR
               and abs(self.joint()) < CLOSED)
        return Command(approach, grip, False, joint_space=far)


class SlideCabinetExpert(HandleExpert):
    """Grasp the slide door's bar and pull it along +x."""

    lead = 0.1
    far_in_joint_space = True


class MicrowaveExpert(HandleExpert):
    """Grasp the microwave door's bar (the hand pitched down: the bar is low and far) and swing the
    door open (negative angle) round its hinge."""

    grip = rot_x(-0.6) @ HAND
    direction = -1.0


class HingeCabinetExpert(HandleExpert):
    """Grasp the right-hand cabinet door's bar and swing it open (positive angle) round its hinge."""

    direction = 1.0


class LightSwitchExpert(HandleExpert):
    """Grasp the switch's lever and turn it (negative angle) round its pivot. The closed fingers stop
    3.1 cm apart on it (its base is wider than the lever)."""

    direction = -1.0
    held = 0.035


class BottomBurnerExpert(HandleExpert):
    """Grasp the bottom-left knob's grip and turn the hand about the knob's axis (negative angle). The
    grip sticks out 4.8 cm from a disc the fingertips must not reach, so the hand holds it 3.5 cm short
    of its centre."""

    grasp_offset = np.array([0.0, -0.035, 0.0])
    direction = -1.0
    far_in_joint_space = True
    lead = 0.4
