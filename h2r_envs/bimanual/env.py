"""Simulated replicas of the paper's dual-arm tasks on robosuite 1.5.1 (dual Franka, dual UR5e).

Replicas, not the real set-ups (see :mod:`h2r_envs.dualfranka.tasks`, :mod:`h2r_envs.dualur5e.tasks`).

* Actions: 14-D ``[-1, 1]`` at 20 Hz, the two arms concatenated, ``right`` (robosuite's ``robot0``,
  at -y) first: per arm robosuite's OSC pose delta (end-effector position and axis-angle, up to 5 cm
  and 0.5 rad per step), then its gripper (``-1`` open, ``+1`` closed).
* Observation: ``pixels[<camera>]`` for ``front`` (a third-person view across the table, the
  default), ``left_wrist`` and ``right_wrist`` (robosuite's eye-in-hand cameras), 128x128 by default;
  ``agent_pos``: per arm (right, then left) end-effector position (3), quaternion (4, xyzw) and the
  gripper's joint positions. ``obs_mode="state"``: the task-frame state (:meth:`BimanualEnv.state_layout`
  names every entry): per part its position, its yaw as ``(sin, cos)`` of its symmetry order times the
  yaw (a ball: none) and its tilt (the x, y of its up axis; a fixture: none); per arm the end-effector
  position, its rotation as the first two columns of the rotation matrix (continuous, no sign flips),
  the gripper's closure (0 open, 1 closed), and every movable non-ball part's offset from the end-effector.
  No velocities, no joint angles.
* Frames come from our :class:`~h2r_envs.rendering.MujocoCameras` (fast settings, collision geoms
  hidden), not robosuite's camera observations.
* ``reset(seed=s)`` fixes the episode: every part's position (uniform in its task region) and yaw
  come from ``self.np_random``; robosuite's initial-joint noise from NumPy's global generator seeded
  from it and restored afterwards.
* ``info``: ``is_success`` and ``subgoals`` as the task declares them, computed from the simulator,
  never from pixels.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from h2r_envs.bimanual.layout import ARMS, MUJOCO_CAMERA, Readout
from h2r_envs.bimanual.scene import TABLE_OFFSET, scene_class
from h2r_envs.osc import yaw
from h2r_envs.robosuite import RobosuiteEnv
from h2r_envs.robosuite.adapter import CONTROL_FREQ, controller_config
from h2r_envs.specs import task_spec
from h2r_envs.ur5gripper.env import agent_pos_low


class BimanualEnv(RobosuiteEnv):
    """One dual-arm task; see the module docstring. A subclass names its suite and robot.

    Args:
        task: The task name (``PlaceToy``), fixed by the registered id.
        **options: ``cameras``, ``image_size`` (default 128), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    suite = ""
    robot = ""
    mujoco_cameras = MUJOCO_CAMERA
    #: Whether the gripper's first finger joint closes towards its lower limit.
    fingers_close_down = False
    state_version = "2"  # 1: parts' quaternions and robosuite's proprio-state

    def __init__(self, task: str, *, image_size: int = 128, **options):
        spec = task_spec(self.suite, task)
        super().__init__(spec, image_size=image_size, **options)
        self.task = task
        self._task = spec.params
        self._load(lambda: scene_class()(self._task, robots=[self.robot, self.robot],
                                         controller_configs=controller_config(), has_renderer=False,
                                         has_offscreen_renderer=False, use_camera_obs=False, hard_reset=False,
                                         horizon=10**6, control_freq=CONTROL_FREQ, ignore_done=True))
        self._sites = {arm: r.eef_site_id["right"] for arm, r in zip(ARMS, self._rs.robots)}
        # every reset puts the arms back in robosuite's init_qpos (no joint noise): constants of the robots
        self._home = {arm: self.eef_pose(arm) for arm in ARMS}
        model = self._rs.sim.model
        lo, hi = model.jnt_range[model.joint_name2id(self._rs.robots[0].gripper["right"].joints[0])]
        # the first finger joint's open and closed ends (robosuite: the Panda's finger closes towards its
        # lower limit, the Robotiq's driver joint towards its upper one)
        self._finger_open, self._finger_closed = (float(hi), float(lo)) if self.fingers_close_down else (float(lo), float(hi))
        self._movable = [p for p in self._task.parts if not p.fixed]
        self._offset_parts = [p for p in self._movable if not p.ball]
        self._start_z = {p.name: 0.0 for p in self._movable}
        low = agent_pos_low(len(self._obs["robot0_gripper_qpos"]))
        self._pos_lo = np.concatenate([low, low])
        self._build_spaces(self._rs.action_dim, spaces.Box(self._pos_lo, -self._pos_lo, dtype=np.float32),
                           spaces.Box(-np.inf, np.inf, (len(self._state_vector()),), np.float32))

    def eef_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[override]  # two arms
        """``arm``'s end-effector site position and rotation matrix (world); two arms, so by name."""
        d, site = self._rs.sim.data, self._sites[arm]
        return np.array(d.site_xpos[site]), np.array(d.site_xmat[site]).reshape(3, 3)

    def gripper_qpos(self, arm: str) -> np.ndarray:
        return np.array(self._obs[f"robot{ARMS.index(arm)}_gripper_qpos"])

    def home_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """Where every episode starts ``arm``'s end-effector site (position, rotation matrix)."""
        pos, rot = self._home[arm]
        return pos.copy(), rot.copy()

    def finger_closure(self, arm: str) -> float:
        """How closed ``arm``'s gripper is: its first finger joint from fully open (0) to fully closed (1)."""
        q = float(self.gripper_qpos(arm)[0])
        return (q - self._finger_open) / (self._finger_closed - self._finger_open)

    # --- hooks ------------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        rs, rng = self._rs, self.np_random
        self._soft_reset(rng)
        poses = {}
        for p in self._task.parts:
            x_lo, x_hi, y_lo, y_hi = p.region
            x, y = rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)
            turn = float(rng.uniform(-p.yaw_range, p.yaw_range))
            if p.start_in is None:
                poses[p.name] = (TABLE_OFFSET + [x, y, p.rest_z], turn)
            else:  # in its container's frame (declared earlier in the task's parts)
                base, base_yaw = poses[p.start_in]
                c, s = np.cos(base_yaw), np.sin(base_yaw)
                poses[p.name] = (base + [c * x - s * y, s * x + c * y, p.rest_z], base_yaw + turn)
        rs.place(poses)
        self._data.qacc_warmstart[:] = 0.0  # the one thing a soft reset keeps from the last episode
        self._observe()
        self._start_z = {p.name: float(rs.part_pos(p.name)[2]) for p in self._movable}
        self._cameras.refresh()

    def readout(self) -> Readout:
        """The simulator quantities the rubric reads."""
        rs = self._rs
        names = [p.name for p in self._task.parts]
        pos = {n: rs.part_pos(n) for n in names}
        yaw = {n: float(np.arctan2(r[1, 0], r[0, 0])) for n, r in ((n, rs.part_rot(n)) for n in names)}
        return Readout(pos=pos, yaw=yaw, lifted={p.name: float(pos[p.name][2]) - self._start_z[p.name] for p in self._movable},
                       grasped={arm: {p.name: rs.grasped(arm, p.name) for p in self._movable} for arm in ARMS},
                       table_z=float(TABLE_OFFSET[2]), touch={n: rs.touch_grams(n) for n in rs.touch_adr})

    def _sim_evaluate(self) -> dict[str, Any]:
        r, t = self.readout(), self._task
        info = {"is_success": bool(t.success(r)), "subgoals": {k: bool(v) for k, v in t.subgoals(r).items()}}
        for name, grams in r.touch.items():
            info[f"{name}_grams"] = round(grams, 1)
        return info

    def _agent_pos(self) -> np.ndarray:
        o = self._obs
        p = np.concatenate([np.concatenate([o[f"robot{i}_eef_pos"], o[f"robot{i}_eef_quat"], o[f"robot{i}_gripper_qpos"]])
                            for i in range(len(ARMS))])
        return np.clip(p.astype(np.float32), self._pos_lo, -self._pos_lo)

    def _state_vector(self) -> np.ndarray:
        rs = self._rs
        out: list[np.ndarray] = []
        for p in self._task.parts:
            out.append(rs.part_pos(p.name))
            rot = rs.part_rot(p.name)
            if p.yaw_order:
                heading = p.yaw_order * yaw(rot)
                out.append(np.array([np.sin(heading), np.cos(heading)]))
            if not (p.fixed or p.ball):
                out.append(rot[:2, 2])
        hands = {arm: self.eef_pose(arm) for arm in ARMS}
        for arm in ARMS:
            pos, rot = hands[arm]
            out += [pos, rot[:, 0], rot[:, 1], np.array([self.finger_closure(arm)])]
            out += [rs.part_pos(p.name) - pos for p in self._offset_parts]
        return np.concatenate(out).astype(np.float32)

    def state_layout(self) -> list[tuple[str, int]]:
        """``(name, size)`` of every piece of the state vector, in order."""
        out: list[tuple[str, int]] = []
        for p in self._task.parts:
            out.append((f"{p.name}.pos", 3))
            if p.yaw_order:
                out.append((f"{p.name}.yaw{p.yaw_order}", 2))
            if not (p.fixed or p.ball):
                out.append((f"{p.name}.tilt", 2))
        for arm in ARMS:
            out += [(f"{arm}.eef_pos", 3), (f"{arm}.eef_rot6", 6), (f"{arm}.closure", 1)]
            out += [(f"{arm}.to_{p.name}", 3) for p in self._offset_parts]
        return out



class DualFrankaEnv(BimanualEnv):
    """Two Franka Panda arms with their grippers (robosuite's ``Panda``)."""

    suite = "dualfranka"
    robot = "Panda"
    fingers_close_down = True


class DualUR5eEnv(BimanualEnv):
    """Two UR5e arms with Robotiq 2F-85 grippers (robosuite's ``UR5e`` and its default gripper)."""

    suite = "dualur5e"
    robot = "UR5e"
