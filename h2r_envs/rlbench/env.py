"""RLBench-style CloseBox, CloseLaptopLid and ToiletSeatDown re-made in MuJoCo on robosuite 1.5.1.

Not RLBench (which runs on CoppeliaSim): the tasks, success conditions, yaw ranges and cameras follow
RLBench's; the objects are our MJCF models; the arm is robosuite's Panda with its OSC pose controller
at 20 Hz. See :mod:`h2r_envs.rlbench.tasks`.

* ``action_mode="keyframe"`` (the default; RLBench's end-effector pose via planning): an action is an
  absolute end-effector target ``[x, y, z, rx, ry, rz, gripper]`` in ``[-1, 1]``: the position maps
  to :data:`WORKSPACE` (centre +- half extent), ``(rx, ry, rz) * pi/2`` is the axis-angle of the
  target orientation relative to :data:`R_REF` (gripper pointing down), ``gripper >= 0`` closes. The
  env drives the arm there along a straight path (a target moving :data:`PATH_SPEED` per control step,
  tracked with :func:`h2r_envs.osc.pose_action`) for up to ``keyframe_steps`` control steps, until it
  arrives and stops, and returns the observation at arrival. An episode ends
  (truncated) after :data:`~h2r_envs.rlbench.tasks.KEYFRAME_HORIZON` actions.
* ``action_mode="delta"`` (dense): robosuite's 7-D delta pose action per 20 Hz step, as robomimic's.
* Observation: ``pixels[<camera>]`` for RLBench's ``front``, ``wrist``, ``left_shoulder``,
  ``right_shoulder``, ``overhead`` (128x128 by default, ``front`` by default) and ``agent_pos``:
  end-effector position (3), quaternion (4, xyzw), finger joints (2). ``obs_mode="state"``: hinge
  angle and velocity, object position, yaw (sin, cos), tab position, then robosuite's proprio-state.
* Frames come from our :class:`~h2r_envs.rendering.MujocoCameras` (fast settings, collision geoms
  hidden), not robosuite's camera observations.
* ``reset(seed=s)`` fixes the episode: the object's position and yaw are drawn from
  ``self.np_random``; robosuite's initial-joint noise from NumPy's global generator seeded from it
  and restored afterwards.
* ``info``: ``is_success`` -- RLBench's ``JointCondition``, the hinge moved more than the task's
  threshold from its open start, read from the joint; ``subgoals``: ``<part>_touched`` (the gripper
  has touched the moving part since the reset), ``<part>_half_closed`` (moved half the threshold),
  ``closed``; ``hinge_angle`` (rad, 0 = closed); ``keyframe_steps`` (control steps the last keyframe
  took, keyframe mode).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from h2r_base.errors import ConfigError
from h2r_envs.core import H2REnv, check_choice
from h2r_envs.osc import from_rotvec, pose_action, rotvec
from h2r_envs.rlbench.scene import MUJOCO_CAMERA, TABLE_OFFSET, scene_class
from h2r_envs.rlbench.tasks import ACTION_MODES, KEYFRAME_HORIZON
from h2r_envs.robosuite import RobosuiteEnv
from h2r_envs.robosuite.adapter import CONTROL_FREQ, PANDA_POS_LO, check_success, controller_config, panda_agent_pos
from h2r_envs.specs import task_spec
from h2r_envs.taskframe import quaternion_outer

#: Keyframe positions: centre and half extent (m, world) of the box ``[-1, 1]^3`` maps to.
WORKSPACE = (TABLE_OFFSET + np.array([0.0, 0.0, 0.3]), np.array([0.4, 0.45, 0.3]))
#: The reference orientation of keyframe actions: the Panda's gripper pointing down at its home pose.
R_REF = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
ROT_SCALE = math.pi / 2
#: A keyframe has arrived when the end-effector is this close (m, rad) and moves less than this per step.
ARRIVED_POS, ARRIVED_ROT, STILL = 0.006, 0.05, 0.0015
#: How far (m) along the straight path to a keyframe the controller's target moves per control step.
PATH_SPEED = 0.01


def encode_keyframe(pos: np.ndarray, rot: np.ndarray, grip: float) -> np.ndarray:
    """The keyframe action for a world pose (the inverse of the env's decoding), clipped to ``[-1, 1]``."""
    centre, half = WORKSPACE
    a = np.concatenate([(np.asarray(pos) - centre) / half, rotvec(rot @ R_REF.T) / ROT_SCALE, [grip]])
    return np.clip(a, -1.0, 1.0).astype(np.float32)


def decode_keyframe(action: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(position, rotation matrix, gripper)`` of a keyframe action."""
    centre, half = WORKSPACE
    a = np.asarray(action, np.float64)
    return centre + a[:3] * half, from_rotvec(a[3:6] * ROT_SCALE) @ R_REF, (1.0 if a[6] >= 0 else -1.0)


class RLBenchEnv(RobosuiteEnv):
    """One RLBench-style task; see the module docstring for the contract details.

    Args:
        task: The task name (``CloseBox``), fixed by the registered id.
        action_mode: ``"keyframe"`` (default) or ``"delta"``.
        keyframe_steps: The most control steps one keyframe action may take (default 100, 5 s).
        **options: ``cameras``, ``image_size`` (default 128), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    option_choices: ClassVar[dict[str, Sequence[str]]] = {**H2REnv.option_choices, "action_mode": ACTION_MODES}
    mujoco_cameras = MUJOCO_CAMERA

    def __init__(self, task: str, *, action_mode: str = "keyframe", keyframe_steps: int = 100,
                 image_size: int = 128, **options):
        spec = task_spec("rlbench", task)
        super().__init__(spec, image_size=image_size, **options)
        self.task = task
        self.action_mode = check_choice("action_mode", action_mode, ACTION_MODES)
        if not isinstance(keyframe_steps, (int, np.integer)) or keyframe_steps < 1:
            raise ConfigError(f"keyframe_steps must be a positive int, got {keyframe_steps!r}")
        self.keyframe_steps = int(keyframe_steps)
        self._task = spec.params
        self._load(lambda: scene_class()(self._task, task, robots="Panda", controller_configs=controller_config(),
                                         has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                                         hard_reset=False, horizon=10**6, control_freq=CONTROL_FREQ, ignore_done=True))
        self._touched, self._n_actions, self._last_steps = False, 0, 0
        self._build_spaces(7, spaces.Box(PANDA_POS_LO, -PANDA_POS_LO, dtype=np.float32),
                           spaces.Box(-np.inf, np.inf, (len(self._state_vector()),), np.float32))

    # --- geometry the expert reads ----------------------------------------------------------------
    def hinge_frame(self) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """``(anchor, axis, angle, tab position)`` of the object's hinge (world)."""
        rs, d = self._rs, self._data
        joint = self._model.joint(rs.hinge_joint).id
        return np.array(d.xanchor[joint]), np.array(d.xaxis[joint]), rs.hinge_angle(), np.array(d.site_xpos[rs.tab_site])

    # --- hooks ------------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        rs, t, rng = self._rs, self._task, self.np_random
        self._soft_reset(rng)
        xy = np.array(t.center) + rng.uniform(-1.0, 1.0, 2) * np.array(t.xy_range)
        rs.place(TABLE_OFFSET + np.array([xy[0], xy[1], 0.0]), float(rng.uniform(-t.yaw_range, t.yaw_range)))
        self._observe()
        self._cameras.refresh()
        self._touched, self._n_actions, self._last_steps = False, 0, 0

    def _control_step(self, action: np.ndarray) -> None:
        self._step_robosuite(action)
        self._touched = self._touched or self._rs.part_touched()

    def _sim_step(self, action: np.ndarray):
        self._n_actions += 1
        if self.action_mode == "delta":
            self._control_step(action)
            self._last_steps = 1
        else:
            target, rot, grip = decode_keyframe(action)
            prev = origin = self.eef_pose()[0]
            length = float(np.linalg.norm(target - origin))
            for k in range(1, self.keyframe_steps + 1):
                pos, cur = self.eef_pose()
                # a point moving along the straight path at PATH_SPEED, tracked by the pose controller
                along = target if length <= PATH_SPEED * k else origin + (target - origin) * (PATH_SPEED * k / length)
                a, _, r = pose_action(along, rot, grip, pos, cur, straight=True)
                e = float(np.linalg.norm(target - pos))
                self._control_step(a)
                now = self.eef_pose()[0]
                still = float(np.linalg.norm(now - prev)) < STILL
                prev = now
                if (e < ARRIVED_POS and r < ARRIVED_ROT and still and k >= 4) or check_success(self._rs):
                    break
            self._last_steps = k
        info = self._sim_evaluate()
        truncated = self.action_mode == "keyframe" and self._n_actions >= KEYFRAME_HORIZON
        return float(info["is_success"]), truncated, info

    def _sim_evaluate(self) -> dict[str, Any]:
        rs, t = self._rs, self._task
        moved = rs.hinge_open - rs.hinge_angle()
        success = check_success(rs)
        subgoals = {f"{t.part}_touched": bool(self._touched), f"{t.part}_half_closed": moved > t.success_delta / 2,
                    "closed": success}
        return {"is_success": success, "subgoals": subgoals, "hinge_angle": rs.hinge_angle(),
                "keyframe_steps": self._last_steps}

    def _agent_pos(self) -> np.ndarray:
        return panda_agent_pos(self._obs)

    def _state_vector(self) -> np.ndarray:
        rs = self._rs
        pos, yaw = rs.object_pose
        hinge = [rs.hinge_angle(), float(self._data.qvel[rs.hinge_qvel])]
        tab = self._data.site_xpos[rs.tab_site]
        return np.concatenate([hinge, pos, [math.sin(yaw), math.cos(yaw)], tab,
                               self._obs["robot0_proprio-state"]]).astype(np.float32)

    #: Where robosuite's ``robot0_proprio-state`` pieces sit in :meth:`_state_vector` (after the 10
    #: object values): joint positions, their cos and sin, joint velocities, end-effector position,
    #: its quaternion (x, y, z, w), the site's quaternion, finger positions and velocities.
    _PROPRIO: ClassVar[dict[str, tuple[int, int]]] = {"joint_pos": (10, 17), "joint_pos_cos": (17, 24), "joint_pos_sin": (24, 31), "joint_vel": (31, 38),
                "eef_pos": (38, 41), "eef_quat": (41, 45), "eef_quat_site": (45, 49), "gripper_qpos": (49, 51),
                "gripper_qvel": (51, 53)}

    @classmethod
    def task_frame(cls, states: np.ndarray) -> np.ndarray:
        """Hinge angle, object position, yaw (sin, cos) and tab position; the arm's joint angles (cos,
        sin), end-effector position and rotation (``q q^T``), finger positions. Left out: the hinge's and
        the joints' velocities, the raw joint angles (their cos / sin are kept) and the site quaternion
        (the end-effector's again)."""
        s = np.asarray(states, np.float32)
        p = cls._PROPRIO
        return np.concatenate([s[..., 0:1], s[..., 2:10], s[..., p["joint_pos_cos"][0]:p["joint_pos_sin"][1]],
                               s[..., slice(*p["eef_pos"])], quaternion_outer(s[..., slice(*p["eef_quat"])]),
                               s[..., slice(*p["gripper_qpos"])]], axis=-1)
