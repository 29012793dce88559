"""robosuite set up as robomimic's image datasets were made, and the ``env_args`` those files carry.

robomimic's settings (:data:`ROBOSUITE_KWARGS`, checked against a dataset file's ``env_args`` by
:func:`check_env_args`): a Panda with the OSC pose controller (robosuite's BASIC composite controller,
whose arm part is robomimic's ``OSC_POSE`` config), 20 Hz control, no reward shaping, cameras
``agentview`` and ``robot0_eye_in_hand`` at 84x84. Every robosuite env name comes from the task's spec.
"""

from __future__ import annotations

import contextlib
import logging
from typing import Any

import numpy as np

from h2r_base.errors import ConfigError
from h2r_envs.specs import task_spec

#: Geom groups robosuite leaves out of its camera observations (collision meshes).
COLLISION_GROUPS = (0,)

#: ``env_kwargs`` robomimic's image datasets carry (minus the controller, see :func:`controller_config`).
ROBOSUITE_KWARGS: dict[str, Any] = {
    "robots": "Panda",
    "control_freq": 20,
    "reward_shaping": False,
    "use_object_obs": True,
    "camera_names": ["agentview", "robot0_eye_in_hand"],
    "camera_heights": 84,
    "camera_widths": 84,
    "camera_depths": False,
    "ignore_done": True,
}

#: robomimic's OSC_POSE arm controller (the ``controller_configs`` of its datasets).
OSC_POSE = {
    "type": "OSC_POSE", "input_max": 1, "input_min": -1,
    "output_max": [0.05, 0.05, 0.05, 0.5, 0.5, 0.5], "output_min": [-0.05, -0.05, -0.05, -0.5, -0.5, -0.5],
    "kp": 150, "damping_ratio": 1, "impedance_mode": "fixed", "kp_limits": [0, 300],
    "damping_ratio_limits": [0, 10], "position_limits": None, "orientation_limits": None,
    "uncouple_pos_ori": True, "interpolation": None, "ramp_ratio": 0.2,
}
_OSC_KEYS = ("type", "output_max", "output_min", "kp", "damping_ratio", "impedance_mode", "uncouple_pos_ori")


def _quiet_robosuite() -> None:
    """Import robosuite without its start-up notices (private macro file, optional robot models,
    mink IK) and keep only its errors afterwards (it warns per unused controller part)."""
    if "robosuite" not in __import__("sys").modules:
        logging.disable(logging.WARNING)
        try:
            import robosuite  # noqa: F401
        finally:
            logging.disable(logging.NOTSET)
    from robosuite.utils.log_utils import ROBOSUITE_DEFAULT_LOGGER

    ROBOSUITE_DEFAULT_LOGGER.setLevel(logging.ERROR)


def controller_config() -> dict:
    """robosuite's composite BASIC controller for the Panda, arm part = robomimic's OSC_POSE."""
    _quiet_robosuite()
    from robosuite.controllers import load_composite_controller_config

    cfg = load_composite_controller_config(controller="BASIC")
    arm = cfg["body_parts"]["right"]
    arm.update(OSC_POSE)
    arm["input_type"], arm["input_ref_frame"] = "delta", "base"
    cfg["body_parts"] = {"right": arm}  # the Panda has no left arm, torso, head, base or legs
    return cfg


def _arm_controller(controller_configs: dict) -> dict:
    """The arm part of a controller config in either robosuite layout (<= 1.4 part, >= 1.5 composite)."""
    if "body_parts" in controller_configs:
        parts = controller_configs["body_parts"]
        return parts.get("right", parts.get("arms", {}).get("right", {}))
    return controller_configs


def check_env_args(env_args: dict, task: str) -> None:
    """Raise :class:`ConfigError` unless a robomimic file's ``env_args`` match task ``task``'s settings.

    Checked: the robosuite env name, the robot, the control frequency, reward shaping and the arm
    controller (type, output ranges, gains, impedance). Camera names and sizes may differ (we
    re-render at our own), and robosuite versions may differ (the drift report shows the effect).
    """
    spec = task_spec("robomimic", task)
    name, ours = env_args.get("env_name"), spec.params.robosuite_env
    if name != ours:
        raise ConfigError(f"the file was recorded on robosuite env '{name}', but {spec.env_id} is '{ours}'")
    kw = env_args.get("env_kwargs", {})
    robots = kw.get("robots")
    robots = [robots] if isinstance(robots, str) else list(robots or [])
    if robots != ["Panda"]:
        raise ConfigError(f"the file was recorded with robots {robots}; {spec.env_id} uses ['Panda']")
    for key in ("control_freq", "reward_shaping"):
        if key in kw and kw[key] != ROBOSUITE_KWARGS[key]:
            raise ConfigError(f"the file's {key}={kw[key]!r} differs from ours ({ROBOSUITE_KWARGS[key]!r})")
    arm = _arm_controller(kw.get("controller_configs", {}))
    for key in _OSC_KEYS:
        theirs = arm.get(key, arm.get("damping") if key == "damping_ratio" else None)
        if theirs is not None and theirs != OSC_POSE[key]:
            raise ConfigError(f"the file's controller {key}={theirs!r} differs from OSC_POSE's {OSC_POSE[key]!r}")


def env_args(task: str) -> dict:
    """The ``env_args`` attribute a robomimic file recorded on this task carries (robomimic's layout)."""
    return {"env_name": task_spec("robomimic", task).params.robosuite_env, "env_version": _robosuite_version(), "type": 1,
            "env_kwargs": {**ROBOSUITE_KWARGS, "controller_configs": controller_config(),
                           "has_renderer": False, "has_offscreen_renderer": True, "use_camera_obs": True}}


def _robosuite_version() -> str:
    import robosuite

    return robosuite.__version__


@contextlib.contextmanager
def seeded_global_numpy(seed: int):
    """Seed NumPy's global generator for the block and restore its previous state afterwards."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


def make_robosuite(task: str, **overrides):
    """The robosuite env of ``task`` with our settings (no renderer; our cameras render)."""
    _quiet_robosuite()
    import robosuite

    kwargs = {**ROBOSUITE_KWARGS, "controller_configs": controller_config(), "has_renderer": False,
              "has_offscreen_renderer": False, "use_camera_obs": False, "hard_reset": False, **overrides}
    return robosuite.make(task_spec("robomimic", task).params.robosuite_env, **kwargs)


#: Bounds of the Panda's ``agent_pos`` (eef position in m, quaternion, finger joints in m): well
#: outside what the arm reaches.
PANDA_POS_LO = np.array([-3.0] * 3 + [-1.0] * 4 + [-0.1] * 2, np.float32)


def panda_agent_pos(obs: dict) -> np.ndarray:
    """robomimic's low-dim robot input from robosuite's observations: eef position, quaternion (xyzw),
    finger joints, float32 ``(9,)``, clipped to :data:`PANDA_POS_LO` .. ``-PANDA_POS_LO``."""
    p = np.concatenate([obs["robot0_eef_pos"], obs["robot0_eef_quat"], obs["robot0_gripper_qpos"]])
    return np.clip(p.astype(np.float32), PANDA_POS_LO, -PANDA_POS_LO)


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


class RobosuiteAccess:
    """What the experts read of a robosuite-backed env (``self._rs``, the arm's end-effector site ``self._site``)."""

    _rs: Any
    _site: int

    @property
    def robosuite_env(self):
        """The robosuite env inside (experts and the dataset import read its state)."""
        return self._rs

    def eef_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """End-effector site position and rotation matrix (world)."""
        d = self._rs.sim.data
        return np.array(d.site_xpos[self._site]), np.array(d.site_xmat[self._site]).reshape(3, 3)

    def _soft_reset(self, rng: np.random.Generator) -> None:
        """robosuite's soft reset, its global-NumPy draws (initial-joint noise) seeded from ``rng``, and every
        robot's grippers' integrated command, which that reset keeps from the last episode, zeroed."""
        with seeded_global_numpy(int(rng.integers(2**31))):
            self._rs.reset()
        for robot in self._rs.robots:
            for gripper in robot.gripper.values():
                gripper.current_action = np.zeros_like(gripper.current_action)


def mujoco_warnings(data) -> int:
    """MuJoCo warnings raised in ``data`` (an ``MjData``) since its last reset."""
    return int(sum(w.number for w in data.warning))

