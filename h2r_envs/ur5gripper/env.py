"""Simulated replicas of the paper's UR5e + Robotiq 2F-85 tasks on robosuite 1.5.1.

Replicas, not the real set-ups (see :mod:`h2r_envs.ur5gripper.tasks`).

* Actions: robosuite's ``[-1, 1]`` OSC pose delta (end-effector position and axis-angle, up to 5 cm
  and 0.5 rad per step) and the gripper (``-1`` open, ``+1`` closed): 7-D, at 20 Hz. The LEAP hand
  suite (:mod:`h2r_envs.ur5leap`) is this env with the hand's 16 joint targets instead (22-D).
* Observation: ``pixels[<camera>]`` for ``front`` (the third-person view, the default) and ``wrist``
  (robosuite's eye-in-hand camera), 128x128 by default, and ``agent_pos``: end-effector position (3),
  quaternion (4, xyzw), the Robotiq's six joint positions. ``obs_mode="state"``: a task-frame vector
  (:meth:`UR5GripperEnv.state_layout` names its pieces): per movable object its position, its yaw as
  ``(sin, cos)`` of its symmetry order times the yaw (``Cube.yaw_order``: a cube 4, the chicken 1; the
  cup, symmetric about its axis, none) and its tilt (the x, y of its up axis); per fixture its position
  and, for the box, its yaw (the bowl is round); the lid's hinge angle (CloseBox, OpenBox); the
  end-effector's position and rotation as the first two columns of its matrix (no quaternion sign
  flips), the gripper's joint positions; the offset from the end-effector to every object and
  fixture. No velocities. The LEAP hand replicas keep the proprio-state vector
  (:attr:`UR5GripperEnv.task_frame_state`, :meth:`UR5GripperEnv._proprio_state_vector`).
* Frames come from our :class:`~h2r_envs.rendering.MujocoCameras` (fast settings, collision geoms
  hidden), not robosuite's camera observations.
* ``reset(seed=s)`` fixes the episode: every object's position (uniform in its task region) and yaw
  come from ``self.np_random``; robosuite's initial-joint noise from NumPy's global generator seeded
  from it and restored afterwards.
* ``info``: ``is_success`` and ``subgoals`` as the task declares them (``picked_up``: the target cube
  held 3 cm above where it started; ``placed_in_bowl``: resting inside the bowl, not held;
  ``stacked``; ``lid_closed``), computed from the simulator, never from pixels.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from h2r_base.errors import ConfigError
from h2r_envs.osc import yaw
from h2r_envs.robosuite import RobosuiteEnv
from h2r_envs.robosuite.adapter import CONTROL_FREQ, controller_config, quiet_robosuite
from h2r_envs.specs import task_spec
from h2r_envs.ur5gripper.scene import MUJOCO_CAMERA, TABLE_OFFSET, scene_class
from h2r_envs.ur5gripper.tasks import Readout


def agent_pos_low(n_gripper_joints: int) -> np.ndarray:
    """Lower bounds of ``agent_pos`` (eef position in m, quaternion, gripper or hand joints in rad): outside
    what the arm and the joints reach."""
    return np.array([-3.0] * 3 + [-1.0] * 4 + [-3.2] * n_gripper_joints, np.float32)


#: How many headings of each fixture look the same (0: any, its yaw is left out of the state).
FIXTURE_YAW_ORDER = {"bowl": 0, "box": 1}


def _heading(angle: float) -> np.ndarray:
    return np.array([np.sin(angle), np.cos(angle)])


def _uniform(rng, region) -> np.ndarray:
    x_lo, x_hi, y_lo, y_hi = region
    return np.array([rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)])


class UR5GripperEnv(RobosuiteEnv):
    """One UR5e + Robotiq task; see the module docstring for the contract details.

    Args:
        task: The task name (``PickCube``), fixed by the registered id.
        **options: ``cameras``, ``image_size`` (default 128), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    #: The suite whose spec this class looks itself up in, and the robosuite gripper on the arm
    #: (``None``: the UR5e's default, the Robotiq 2F-85).
    suite = "ur5gripper"
    gripper_type: str | None = None
    mujoco_cameras = MUJOCO_CAMERA
    state_version = "2"  # 1: cubes' quaternions, fixtures' yaw, the hinge's velocity and robosuite's proprio-state
    #: The task-frame state (version 2) or the proprio-state one (1: :meth:`_proprio_state_vector`).
    task_frame_state = True

    def __init__(self, task: str, *, image_size: int = 128, **options):
        spec = task_spec(self.suite, task)
        super().__init__(spec, image_size=image_size, **options)
        self.task = task
        self._task = spec.params
        quiet_robosuite()  # before a hand's gripper model is made
        gripper = {} if self.gripper_type is None else {"gripper_types": self._register_gripper()}
        self._load(lambda: scene_class()(self._task, robots="UR5e", controller_configs=controller_config(), **gripper,
                                         has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                                         hard_reset=False, horizon=10**6, control_freq=CONTROL_FREQ,
                                         ignore_done=True))
        # robosuite puts the arm back in its init_qpos at every reset (no joint noise): a constant of the robot
        self._home = self.eef_pose()
        model = self._rs.sim.model
        lo, hi = model.jnt_range[model.joint_name2id(self._rs.robots[0].gripper["right"].joints[0])]
        self._finger_range = float(lo), float(hi)  # the Robotiq's driver joint closes towards its upper limit
        self._start_z = {c.name: 0.0 for c in self._task.cubes}
        self._pos_lo = agent_pos_low(len(self._obs["robot0_gripper_qpos"]))
        self._build_spaces(self._rs.action_dim, spaces.Box(self._pos_lo, -self._pos_lo, dtype=np.float32),
                           spaces.Box(-np.inf, np.inf, (len(self._state_vector()),), np.float32))

    def home_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Where every episode starts the end-effector site (position, rotation matrix)."""
        pos, rot = self._home
        return pos.copy(), rot.copy()

    def finger_closure(self) -> float:
        """How closed the gripper is: its first joint from its open end (0) to its closed end (1)."""
        lo, hi = self._finger_range
        return (float(self._obs["robot0_gripper_qpos"][0]) - lo) / (hi - lo)

    def _register_gripper(self) -> str:
        """Make :attr:`gripper_type` known to robosuite (a subclass's own gripper model); returns its name."""
        assert self.gripper_type is not None  # only called when a gripper is set
        return self.gripper_type

    # --- hooks ------------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        rs, t, rng = self._rs, self._task, self.np_random
        self._soft_reset(rng)
        poses = {}
        for name, region in t.fixtures.items():
            poses[name] = (TABLE_OFFSET + [*_uniform(rng, region), 0.0], float(rng.uniform(-t.yaw_range, t.yaw_range)))
        for cube in t.cubes:
            xy = _uniform(rng, cube.region)
            if "box" in t.fixtures:  # the cube starts inside the box, on its bottom
                box_pos, box_yaw = poses["box"]
                c, s = np.cos(box_yaw), np.sin(box_yaw)
                pos = box_pos + [c * xy[0] - s * xy[1], s * xy[0] + c * xy[1], 0.006]
            else:
                pos = TABLE_OFFSET + [*xy, 0.0]
            poses[cube.name] = (pos, float(rng.uniform(-np.pi / 4, np.pi / 4)))
        rs.place(poses)
        # the solver's warm start is the one thing a soft reset keeps from the last episode, and the
        # Robotiq's stiff linkage turns a 1e-12 difference there into 1e-5 after one step
        self._data.qacc_warmstart[:] = 0.0
        self._observe()
        self._start_z = {c.name: float(rs.cube_pos(c.name)[2]) for c in t.cubes}
        self._cameras.refresh()

    def readout(self) -> Readout:
        """The simulator quantities the rubric reads."""
        rs, t = self._rs, self._task
        cubes = {c.name: rs.cube_pos(c.name) for c in t.cubes}
        box = "box" in t.fixtures
        return Readout(cubes=cubes, up={n: rs.cube_rot(n)[:, 2] for n in cubes},
                       lifted={n: float(p[2]) - self._start_z[n] for n, p in cubes.items()},
                       grasped={n: rs.grasped(n) for n in cubes}, table_z=float(TABLE_OFFSET[2]),
                       bowl=rs.fixture_pose("bowl")[0] if "bowl" in t.fixtures else None,
                       lid_angle=rs.hinge_angle() if box else None, lid_touched=box and rs.lid_touched())

    def _sim_evaluate(self) -> dict[str, Any]:
        r, t = self.readout(), self._task
        subgoals = {k: bool(v) for k, v in t.subgoals(r, t).items()}
        return {"is_success": bool(t.success(r, t)), "subgoals": subgoals}

    def _agent_pos(self) -> np.ndarray:
        o = self._obs
        p = np.concatenate([o["robot0_eef_pos"], o["robot0_eef_quat"], o["robot0_gripper_qpos"]])
        return np.clip(p.astype(np.float32), self._pos_lo, -self._pos_lo)

    def _state_vector(self) -> np.ndarray:
        if not self.task_frame_state:
            return self._proprio_state_vector()
        rs, t = self._rs, self._task
        out: list[np.ndarray] = []
        for c in t.cubes:
            rot = rs.cube_rot(c.name)
            out.append(rs.cube_pos(c.name))
            if c.yaw_order:
                out.append(_heading(c.yaw_order * yaw(rot)))
            out.append(rot[:2, 2])
        fixtures = {name: rs.fixture_pose(name) for name in t.fixtures}
        for name, (pos, rot) in fixtures.items():
            out.append(pos)
            if FIXTURE_YAW_ORDER[name]:
                out.append(_heading(FIXTURE_YAW_ORDER[name] * yaw(rot)))
        if "box" in t.fixtures:
            out.append(np.array([rs.hinge_angle()]))
        eef, rot = self.eef_pose()
        out += [eef, rot[:, 0], rot[:, 1], np.asarray(self._obs["robot0_gripper_qpos"])]
        out += [rs.cube_pos(c.name) - eef for c in t.cubes]
        out += [pos - eef for pos, _ in fixtures.values()]
        return np.concatenate(out).astype(np.float32)

    def _proprio_state_vector(self) -> np.ndarray:
        """``state_version`` 1: every cube's position and quaternion, every fixture's position and yaw
        (sin, cos), the lid's hinge angle and velocity, then robosuite's proprio-state (joint angles,
        their cos and sin, joint velocities, end-effector pose, the gripper's or hand's joint positions
        and velocities)."""
        rs, t, d = self._rs, self._task, self._data
        parts = [np.concatenate([rs.cube_pos(c.name), d.xquat[rs.cube_body[c.name]]]) for c in t.cubes]
        for name in t.fixtures:
            pos, rot = rs.fixture_pose(name)
            parts.append(np.concatenate([pos, _heading(yaw(rot))]))
        if "box" in t.fixtures:
            parts.append([rs.hinge_angle(), float(d.qvel[rs.hinge_qvel])])
        return np.concatenate([*parts, self._obs["robot0_proprio-state"]]).astype(np.float32)

    def state_layout(self) -> list[tuple[str, int]]:
        """``(name, size)`` of every piece of the task-frame state vector, in order."""
        if not self.task_frame_state:
            raise ConfigError(f"{self.suite} keeps robosuite's proprio-state (state_version 1): it has no task-frame layout")
        t = self._task
        out: list[tuple[str, int]] = []
        for c in t.cubes:
            out.append((f"{c.name}.pos", 3))
            if c.yaw_order:
                out.append((f"{c.name}.yaw{c.yaw_order}", 2))
            out.append((f"{c.name}.tilt", 2))
        for name in t.fixtures:
            out.append((f"{name}.pos", 3))
            if FIXTURE_YAW_ORDER[name]:
                out.append((f"{name}.yaw{FIXTURE_YAW_ORDER[name]}", 2))
        if "box" in t.fixtures:
            out.append(("box.hinge", 1))
        out += [("eef_pos", 3), ("eef_rot6", 6), ("gripper_qpos", len(self._obs["robot0_gripper_qpos"]))]
        out += [(f"to_{name}", 3) for name in (*(c.name for c in t.cubes), *t.fixtures)]
        return out
