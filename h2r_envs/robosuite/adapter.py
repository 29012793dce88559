"""Every robosuite internal h2r relies on, reached from this one module.

robosuite's task-authoring API is underscored (a task overrides ``_load_model`` and
``_setup_references``, reads ``_get_observations``, ``_check_success``, ``_check_grasp``) and its
compiled model hides MuJoCo's own ``MjModel`` / ``MjData`` behind ``sim.model._model`` /
``sim.data._data``. Our scenes and envs use the public names below instead, so a robosuite upgrade
that moves one of them fails here, by name (``tests/envs/test_robosuite_adapter.py`` pins each to the
locked version), not deep in a rollout.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import sys
from typing import Any

import numpy as np

#: Geom groups robosuite leaves out of its camera observations (collision meshes).
COLLISION_GROUPS = (0,)

#: Control rate of every robosuite suite (Hz): robomimic's datasets', which the replicas keep.
CONTROL_FREQ = 20

#: robomimic's OSC_POSE arm controller (the ``controller_configs`` of its datasets); every suite drives
#: its arms with it.
OSC_POSE = {
    "type": "OSC_POSE", "input_max": 1, "input_min": -1,
    "output_max": [0.05, 0.05, 0.05, 0.5, 0.5, 0.5], "output_min": [-0.05, -0.05, -0.05, -0.5, -0.5, -0.5],
    "kp": 150, "damping_ratio": 1, "impedance_mode": "fixed", "kp_limits": [0, 300],
    "damping_ratio_limits": [0, 10], "position_limits": None, "orientation_limits": None,
    "uncouple_pos_ori": True, "interpolation": None, "ramp_ratio": 0.2,
}


def quiet_robosuite() -> None:
    """Import robosuite without its start-up notices (private macro file, optional robot models,
    mink IK) and keep only its errors afterwards (it warns per unused controller part)."""
    if "robosuite" not in sys.modules:
        logging.disable(logging.WARNING)
        try:
            import robosuite  # noqa: F401
        finally:
            logging.disable(logging.NOTSET)
    from robosuite.utils.log_utils import ROBOSUITE_DEFAULT_LOGGER

    ROBOSUITE_DEFAULT_LOGGER.setLevel(logging.ERROR)


def controller_config() -> dict:
    """robosuite's composite BASIC controller, arm part = robomimic's OSC_POSE (one right arm; a
    two-arm env gives each robot its own copy)."""
    quiet_robosuite()
    from robosuite.controllers import load_composite_controller_config

    cfg = load_composite_controller_config(controller="BASIC")
    arm = cfg["body_parts"]["right"]
    arm.update(OSC_POSE)
    arm["input_type"], arm["input_ref_frame"] = "delta", "base"
    cfg["body_parts"] = {"right": arm}  # no left arm, torso, head, base or legs
    return cfg


@contextlib.contextmanager
def seeded_global_numpy(seed: int):
    """Seed NumPy's global generator for the block and restore its previous state afterwards
    (robosuite draws from it: model details at load time, joint noise at reset)."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


def raw_model_data(rs) -> tuple[Any, Any]:
    """MuJoCo's own ``MjModel`` and ``MjData`` inside a robosuite env (our cameras and lights use them)."""
    return rs.sim.model._model, rs.sim.data._data


def observations(rs) -> dict[str, Any]:
    """robosuite's observation dict, recomputed now (after a state was set or objects were placed)."""
    return rs._get_observations(force_update=True)


def offscreen_gl_context(rs):
    """The GL context of robosuite's own offscreen renderer (the benchmark's peer makes it current)."""
    return rs.sim._render_context_offscreen.gl_ctx


def check_success(rs) -> bool:
    """robosuite's own success test of its task."""
    return bool(rs._check_success())


def check_grasp(rs, gripper, object_geoms) -> bool:
    """robosuite's grasp test: both of ``gripper``'s finger pads touch ``object_geoms``."""
    return bool(rs._check_grasp(gripper=gripper, object_geoms=object_geoms))


def soft_reset(rs, seed: int) -> dict[str, Any]:
    """robosuite's soft reset with its global-NumPy draws (initial-joint noise) seeded by ``seed``, and
    every robot's grippers' integrated command, which that reset keeps from the last episode, zeroed.
    Returns robosuite's observations."""
    with seeded_global_numpy(seed):
        obs = rs.reset()
    for robot in rs.robots:
        for gripper in robot.gripper.values():
            gripper.current_action = np.zeros_like(gripper.current_action)
    return obs


def sim_snapshot(rs) -> tuple:
    """Everything a robosuite env's next steps depend on: all of MuJoCo's ``MjData`` (the integration
    state, and the positions derived from the substep before the last, which robosuite's observations
    and the next step's warm start read) and robosuite's own bookkeeping: its step count and
    clock, each gripper's integrated command, and each observable's last sample and sampling clock
    (observables sample within a control step, so the observation lags the state by up to a
    substep), and every part controller's values: goals, and the kinematics it caches between
    updates (its ``new_update`` flag decides whether the next step calls ``sim.forward`` first, which
    moves MuJoCo's warm start)."""
    state = copy.copy(raw_model_data(rs)[1])  # MjData's copy: every array, the derived ones and contacts too
    grippers = [[np.array(g.current_action) for g in robot.gripper.values()] for robot in rs.robots]
    observables = {name: tuple(_copy(getattr(o, a)) for a in _OBSERVABLE_STATE) for name, o in rs._observables.items()}
    cache = {k: _copy(v) for k, v in rs._obs_cache.items()}
    controllers = [{k: _copy(v) for k, v in vars(c).items() if _is_value(v)} for c in _controllers(rs)]
    return state, rs.timestep, rs.cur_time, rs.done, grippers, observables, cache, controllers


def sim_restore(rs, snapshot: tuple) -> dict[str, Any]:
    """Put a robosuite env back where :func:`sim_snapshot` found it; returns robosuite's observations
    as they were then.

    The env gets a copy of the saved ``MjData`` (MuJoCo's Python API has no in-place copy), so whoever
    holds the old one (our cameras, lights) must take :func:`raw_model_data` again; robosuite's own
    parts reach it through ``rs.sim.data`` every time."""
    state, rs.timestep, rs.cur_time, rs.done, grippers, observables, cache, controllers = snapshot
    rs.sim.data._data = copy.copy(state)
    for controller, saved_values in zip(_controllers(rs), controllers):
        for k, v in saved_values.items():
            setattr(controller, k, _copy(v))
    for robot, saved in zip(rs.robots, grippers):
        for gripper, action in zip(robot.gripper.values(), saved):
            gripper.current_action = np.array(action)
    for name, values in observables.items():
        for attr, value in zip(_OBSERVABLE_STATE, values):
            setattr(rs._observables[name], attr, _copy(value))
    rs._obs_cache = {k: _copy(v) for k, v in cache.items()}
    return rs._get_observations()


#: What a robosuite ``Observable`` carries from one sample to the next.
_OBSERVABLE_STATE = ("_current_observed_value", "_time_since_last_sample", "_current_delay", "_sampled")


def _copy(value):
    return np.array(value) if isinstance(value, np.ndarray) else value


def _is_value(value) -> bool:
    return value is None or isinstance(value, (np.ndarray, np.generic, bool, int, float, str))


def _controllers(rs) -> list:
    """Every part controller of every robot (arms and grippers), in a fixed order."""
    return [c for robot in rs.robots for c in robot.composite_controller.part_controllers.values()]


class SceneHooks:
    """Mixin for our robosuite task classes (before robosuite's env class in the bases): its
    underscored task hooks call these public ones.

    * :meth:`build_model`: after robosuite loaded the robots (``_load_model``), set ``self.model``.
    * :meth:`bind_references`: after robosuite bound its own (``_setup_references``).
    * :meth:`success`: the task's success (robosuite's ``_check_success``).
    """

    def _load_model(self):
        super()._load_model()
        self.build_model()

    def _setup_references(self):
        super()._setup_references()
        self.bind_references()

    def _check_success(self):
        return self.success()

    def build_model(self) -> None:
        raise NotImplementedError

    def bind_references(self) -> None:
        """Nothing to bind by default."""

    def success(self) -> bool:
        return False

    def reward(self, action=None):
        return 0.0


def look_at_quat(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """MuJoCo camera quaternion (w, x, y, z) for a camera at ``pos`` looking at ``target``, upright."""
    import mujoco

    z = np.asarray(pos, float) - np.asarray(target, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.stack([x, y, z], axis=1).ravel())
    return quat


def table_scene(robot_model, table_size, table_offset: np.ndarray, cameras: dict, fovy: float = 45.0):
    """robosuite's ``TableArena`` of ``table_size`` at ``table_offset`` with the robot at its edge and one
    camera per ``cameras`` entry (``name: (position, look-at point)`` relative to the table's top centre)."""
    from robosuite.models.arenas import TableArena

    robot_model.set_base_xpos(robot_model.base_xpos_offset["table"](table_size[0]))
    arena = TableArena(table_full_size=table_size, table_friction=(1.0, 5e-3, 1e-4), table_offset=table_offset)
    arena.set_origin([0, 0, 0])
    for cam, (pos, target) in cameras.items():
        pos, target = table_offset + pos, table_offset + target
        arena.set_camera(cam, pos, look_at_quat(pos, target), camera_attribs={"fovy": f"{fovy:g}"})
    return arena


def mujoco_warnings(data) -> int:
    """MuJoCo warnings raised in ``data`` (an ``MjData``) since its last reset."""
    return int(sum(w.number for w in data.warning))


#: Bounds of the Panda's ``agent_pos`` (eef position in m, quaternion, finger joints in m): well
#: outside what the arm reaches.
PANDA_POS_LO = np.array([-3.0] * 3 + [-1.0] * 4 + [-0.1] * 2, np.float32)


def panda_agent_pos(obs: dict) -> np.ndarray:
    """robomimic's low-dim robot input from robosuite's observations: eef position, quaternion (xyzw),
    finger joints, float32 ``(9,)``, clipped to :data:`PANDA_POS_LO` .. ``-PANDA_POS_LO``."""
    p = np.concatenate([obs["robot0_eef_pos"], obs["robot0_eef_quat"], obs["robot0_gripper_qpos"]])
    return np.clip(p.astype(np.float32), PANDA_POS_LO, -PANDA_POS_LO)
