"""R3M's Franka Kitchen tasks behind the h2r contract, on gymnasium-robotics' ``FrankaKitchen-v1``.

A Franka Panda in the relay-policy-learning kitchen; 9-D actions in ``[-1, 1]``, the kitchen env's own:
joint velocities of the 7 arm joints and the 2 fingers (times 2 rad/s or m/s; it turns them into
position targets from the current joints), 12.5 steps a second (``frame_skip`` 40).

Differences from ``gym.make("FrankaKitchen-v1", tasks_to_complete=[element])``:

* one element per id, scored every step by the kitchen env's own fact (the element's joints within
  ``BONUS_THRESH`` of ``OBS_ELEMENT_GOALS``); no termination at success (the harness stops there);
* ``reset(seed=s)`` alone fixes the episode: the arm's 7 joints start at the kitchen env's
  ``init_qpos`` plus uniform noise of :data:`INIT_NOISE` rad (the kitchen env itself starts every
  episode in the same state), drawn from ``self.np_random``;
* no observation noise (the kitchen env adds uniform noise scaled by ``robot_noise_ratio`` and
  ``object_noise_ratio``, which also enters its control: it integrates the velocity from the *noisy*
  joints); both ratios are 0 here;
* three fixed cameras, drawn through our fast path (no shadows, reflections or multisampling):
  ``default`` is the pose of gymnasium-robotics' own default viewer camera (the view R3M calls
  ``default``), ``left`` and ``right`` look at the same point from 25 and 30 degrees either side. R3M's
  ``left_cap2`` / ``right_cap2`` poses live in its kitchen model, which is not in our stack; the
  kitchen model here ships ``left_cap`` / ``right_cap``, which look at the counter, not the robot.

Observation: ``pixels[<camera>]`` and ``agent_pos``, the 9 joint positions (R3M's ``proprio=9``).
``obs_mode="state"``: see :meth:`KitchenEnv.privileged_state`. Reward: 1 while the element is done,
else 0 (the kitchen env's own, for one element). ``info``: ``is_success``, subgoals ``reached`` (the
hand within :data:`REACHED` m of the element's handle) and ``moving`` (the element a quarter of the way
to its goal), ``distance`` (the element's joints to their goal).
"""

from __future__ import annotations

import contextlib
import io
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from h2r_envs.core import H2REnv
from h2r_envs.lighting import SceneLighting
from h2r_envs.rendering import MujocoCameras
from h2r_envs.specs import task_spec

#: Half-width (rad) of the uniform noise on the arm's 7 starting joints.
INIT_NOISE = 0.1
#: ``reached``: the end effector within this (m) of the element's handle.
REACHED = 0.05
#: The cameras (MuJoCo free cameras: lookat, distance, azimuth, elevation).
LOOKAT = (-0.2, 0.5, 2.0)
CAMERA_POSES = {"default": (LOOKAT, 2.2, 70.0, -35.0), "left": (LOOKAT, 2.2, 45.0, -30.0),
                "right": (LOOKAT, 2.2, 100.0, -35.0)}


def _kitchen_module():
    """gymnasium-robotics' kitchen module (its package prints an unrelated Adroit notice on import)."""
    with contextlib.redirect_stderr(io.StringIO()):
        from gymnasium_robotics.envs.franka_kitchen import kitchen_env
    return kitchen_env


class KitchenEnv(H2REnv):
    """One Franka Kitchen task; see the module docstring for the contract details.

    Args:
        task: The task name (``SlideCabinet``), fixed by the registered id.
        **options: ``cameras``, ``image_size`` (default 224), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    def __init__(self, task: str, *, image_size: int = 224, **options):
        spec = task_spec("kitchen", task)
        super().__init__(spec, image_size=image_size, **options)
        km = _kitchen_module()
        self.element = spec.params.element
        self._kitchen = km.KitchenEnv(tasks_to_complete=[self.element], terminate_on_tasks_completed=False,
                                      remove_task_when_completed=False, object_noise_ratio=0.0,
                                      robot_noise_ratio=0.0)
        self._robot = self._kitchen.robot_env
        self.model, self.data = self._kitchen.model, self._kitchen.data
        m = self.model
        self._indices = np.asarray(km.OBS_ELEMENT_INDICES[self.element])
        self._goal = np.asarray(km.OBS_ELEMENT_GOALS[self.element], np.float64)
        self._threshold = float(km.BONUS_THRESH)
        self._start = np.array(self._robot.init_qpos, np.float64)
        self._start_distance = float(np.linalg.norm(self._start[self._indices] - self._goal))
        self.eef_site = m.site("end_effector").id
        self._handle = m.site(spec.params.handle).id
        self._arm_range = m.jnt_range[:7].copy()

        n = self.state_dim
        state_space = spaces.Box(-10.0, 10.0, (n,), np.float32)  # metres and radians in a 3 m kitchen
        low = self._robot.robot_pos_bound[:9, 0].astype(np.float32)
        high = self._robot.robot_pos_bound[:9, 1].astype(np.float32)
        self._build_spaces(9, spaces.Box(low - 0.1, high + 0.1, dtype=np.float32), state_space)

        self._scene_lighting = SceneLighting(m, self.data)
        self._cameras = MujocoCameras(m, self.image_size, free=CAMERA_POSES)
        self._warning_counts = self.data.warning.number
        self._warnings_at_reset = 0

    #: joint positions of the robot (9) and of the kitchen's parts (14, the kettle's free joint left
    #: out), end-effector position (3) and rotation (first two columns, 6), handle position (3) and
    #: handle - end effector (3).
    state_dim = 9 + 14 + 3 + 6 + 3 + 3

    # --- hooks --------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        self._kitchen.reset(seed=int(self.np_random.integers(2**31)))
        d = self.data
        q = self._start[:7] + self.np_random.uniform(-INIT_NOISE, INIT_NOISE, 7)
        d.qpos[:7] = np.clip(q, self._arm_range[:, 0], self._arm_range[:, 1])
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.model, d)
        self._robot._get_obs()  # the kitchen env's control integrates from the joints it last read
        self._warnings_at_reset = sum(self._warning_counts.tolist())

    def _sim_step(self, action: np.ndarray):
        self._kitchen.step(np.asarray(action, np.float64))
        info = self._sim_evaluate()
        return float(info["is_success"]), False, info  # the kitchen env's sparse reward for one element

    @property
    def start_qpos(self) -> np.ndarray:
        """The kitchen env's starting joints (all 30), before this env's noise on the arm."""
        return self._start.copy()

    def eef_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The end effector's position (3,) and rotation matrix (3, 3), world frame."""
        d = self.data
        return d.site_xpos[self.eef_site].copy(), d.site_xmat[self.eef_site].reshape(3, 3).copy()

    def handle_pos(self) -> np.ndarray:
        """The element's handle (its site), world frame."""
        return self.data.site_xpos[self._handle].copy()

    def _sim_evaluate(self) -> dict[str, Any]:
        distance = float(np.linalg.norm(self.data.qpos[self._indices] - self._goal))
        reach = float(np.linalg.norm(self.handle_pos() - self.data.site_xpos[self.eef_site]))
        success = distance < self._threshold
        return {"is_success": bool(success),
                "subgoals": {"reached": reach < REACHED, "moving": distance < 0.75 * self._start_distance},
                "distance": distance}

    def _render_camera(self, camera: str) -> np.ndarray:
        return self._cameras.render(self.data, camera)

    def _agent_pos(self) -> np.ndarray:
        return self.data.qpos[:9].astype(np.float32)

    def _physics_warnings(self) -> int:
        return sum(self._warning_counts.tolist()) - self._warnings_at_reset

    def privileged_state(self) -> np.ndarray:
        """See :attr:`state_dim`: no velocities, no quaternions (its task frame is the vector itself)."""
        (eef, rot), handle = self.eef_pose(), self.handle_pos()
        return np.concatenate([self.data.qpos[:23], eef, rot[:, 0], rot[:, 1], handle, handle - eef]).astype(np.float32)

    def snapshot(self) -> Any:
        d = self.data
        return (d.time, d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(), d.qacc_warmstart.copy(),
                self._robot._last_robot_qpos.copy())

    def restore(self, snapshot: Any) -> None:
        d = self.data
        d.time, qpos, qvel, act, ctrl, warm, last = snapshot
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:], d.qacc_warmstart[:] = qpos, qvel, act, ctrl, warm
        mujoco.mj_forward(self.model, d)
        self._robot._last_robot_qpos = last.copy()

    def close(self) -> None:
        self._cameras.close()
        self._kitchen.close()
