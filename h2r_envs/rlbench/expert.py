"""The scripted expert of the RLBench re-makes: push the part's tab round its hinge until it is shut.

Every moving part (lid, screen, seat) carries a short tab standing out of its side near its free
edge. The plan, made at reset from the simulator's hinge (anchor, axis, angle) and tab position:

1. close the gripper where it is (the closed fingers are the pusher);
2. go above the tab, on the side it must be pushed from, down beside it with room to spare, then in
   against it;
3. follow the tab's circle round the hinge from the open angle to 0, :data:`PUSH_OFFSET` behind it:
   horizontally, the fingers' face against the tab, while the part leans back past vertical (a
   fingertip cannot get under it: the finger and hand are above the fingertip), then turning to the
   side the part moves away from, so that past vertical the fingers ride on the tab and press it down.

The points of step 3 every :data:`KEY_STEP` rad, with those of steps 1-2, are the episode's
keyframes. In ``keyframe`` mode the expert sends them as absolute pose actions, one per step. In
``delta`` mode it steers along the same path through points every :data:`FINE_STEP` rad (a target
moves on only once the end-effector is near it), with :func:`h2r_envs.osc.pose_action` capped at
:data:`DENSE_SPEED`, and pauses :data:`DWELL` steps at every keyframe, so that
:func:`keyframe_indices` -- RLBench's rule, where the gripper changes or the arm stops -- finds the
keyframes again in the dense recording.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.osc import from_rotvec, pose_action, rz
from h2r_envs.rlbench.env import R_REF, STILL, encode_keyframe

CLOSED = 1.0
#: Distance (m) from the tab's axis to the end-effector site while pushing (a few mm less than the tab's
#: radius + half a finger, so the fingers press).
PUSH_OFFSET = 0.015
#: Height (m) of the site above the tab's axis while pushing horizontally (negative: the fingers' face
#: covers the tab) and while riding on it (the closed fingers' underside is ~9 mm below the site).
SITE_SIDE, SITE_ON_TOP = -0.014, 0.009
#: How far (m) towards the tab's free end from its middle the fingers push (clear of the part's edge).
OUT_ALONG_TAB = 0.008
#: Below this angle (rad) the fingers have turned to ride on top of the tab.
ON_TOP_BELOW = math.pi / 2 - 0.5
ABOVE = 0.10
#: How much further behind the push point (m) the fingers come down, clear of the tab.
CLEARANCE = 0.02
KEY_STEP, FINE_STEP = 0.3, 0.03
#: Action scale while approaching (pushing uses the full scale).
DENSE_SPEED = 0.5
#: The dense target moves on when the end-effector is this close (m); a waypoint is reached at ARRIVE.
TRACK, ARRIVE = 0.012, 0.007
DWELL = 3
#: Control steps after which a target the arm cannot reach is given up for the next one.
GIVE_UP = 80


class HingeCloseExpert(Expert):
    """Close the hinged part of any RLBench re-make; see the module docstring."""

    version = "1"

    def reset(self, env) -> None:
        super().reset(env)
        e = self.env
        anchor, axis, angle, tab = e.hinge_frame()
        yaw = e.robosuite_env.object_pose[1]
        self._rot = rz(yaw) @ R_REF
        back = np.array([math.cos(yaw), math.sin(yaw), 0.0])  # away from the robot, in the object's frame
        outward = axis * np.sign(np.dot(tab - anchor, axis))  # along the hinge, from the part towards its tab

        def push_point(q: float) -> np.ndarray:
            p = anchor + from_rotvec(axis * (q - angle)) @ (tab - anchor) + OUT_ALONG_TAB * outward
            if q >= math.pi / 2:
                return p + PUSH_OFFSET * back + np.array([0.0, 0.0, SITE_SIDE])
            away = np.cross(axis, p - anchor)  # the side opposite to the closing motion
            away /= np.linalg.norm(away)
            w = min(1.0, (math.pi / 2 - q) / (math.pi / 2 - ON_TOP_BELOW))
            return p + PUSH_OFFSET * away + np.array([0.0, 0.0, SITE_SIDE + w * (SITE_ON_TOP - SITE_SIDE)])

        start = push_point(angle)
        clear = start + CLEARANCE * back  # beside the tab with room to come down
        pos, _ = e.eef_pose()
        self.approach = [pos, clear + np.array([0.0, 0.0, ABOVE]), clear, start]
        n_fine = max(1, math.ceil(angle / FINE_STEP))
        per_key = max(1, round(KEY_STEP / FINE_STEP))
        self.path = [push_point(q) for q in np.linspace(angle, 0.0, n_fine + 1)[1:]]
        keys = set(range(per_key - 1, n_fine, per_key)) | {n_fine - 1}
        self.key_of_path = sorted(keys)
        self.waypoints = self.approach + [self.path[k] for k in self.key_of_path]
        self._i, self._j, self._dwell, self._steps = 0, 0, 0, 0

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        e = self.env
        if e.action_mode == "keyframe":
            target = self.waypoints[min(self._i, len(self.waypoints) - 1)]
            self._i += 1
            return encode_keyframe(target, self._rot, CLOSED)
        return self._dense()

    def _dense(self) -> np.ndarray:
        pos, cur = self.env.eef_pose()
        approaching = self._i < len(self.approach)
        target = self.approach[self._i] if approaching else self.path[self._j]
        a, err, rot_err = pose_action(target, self._rot, CLOSED, pos, cur, straight=True)
        if approaching:
            a[:3] *= DENSE_SPEED
        self._steps += 1
        if self._dwell:
            self._dwell += 1
            a[:6] = 0.0
            if self._dwell > DWELL:
                self._dwell = 0
            return a
        if approaching:
            if (err < ARRIVE and rot_err < 0.08) or self._steps > GIVE_UP:
                self._i, self._steps, self._dwell = self._i + 1, 0, 1
            return a
        if (err < TRACK or self._steps > GIVE_UP) and self._j < len(self.path) - 1:
            keyframe = self._j in self.key_of_path
            self._j, self._steps = self._j + 1, 0
            if keyframe:
                self._dwell = 1
        return a


def keyframe_indices(eef_pos: np.ndarray, gripper: np.ndarray) -> list[int]:
    """RLBench's keyframe rule on a dense recording: the steps where the gripper command changes or the
    end-effector stops (moves less than :data:`~h2r_envs.rlbench.env.STILL` m in a step after moving),
    and the last step. ``eef_pos``: ``(T, 3)`` positions after each step; ``gripper``: ``(T,)`` commands."""
    eef_pos, gripper = np.asarray(eef_pos), np.asarray(gripper)
    speed = np.r_[np.inf, np.linalg.norm(np.diff(eef_pos, axis=0), axis=1)]
    keys, moving = [], False
    for t in range(len(eef_pos)):
        changed = t + 1 < len(gripper) and np.sign(gripper[t + 1]) != np.sign(gripper[t])
        if speed[t] >= STILL:
            moving = True
        elif moving:
            keys.append(t)
            moving = False
            continue
        if changed:
            keys.append(t)
    if not keys or keys[-1] != len(eef_pos) - 1:
        keys.append(len(eef_pos) - 1)
    return keys
