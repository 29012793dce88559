"""Robomimic's Lift, MoveCan (``PickPlaceCan``) and Square (``NutAssemblySquare``) on robosuite 1.5.1.

The settings are those robomimic's image datasets were made with (:data:`ROBOSUITE_KWARGS`, checked
against a dataset file's ``env_args`` by :func:`check_env_args`): a Panda with the OSC pose controller
(robosuite's BASIC composite controller, whose arm part is robomimic's ``OSC_POSE`` config), 20 Hz
control, no reward shaping, cameras ``agentview`` and ``robot0_eye_in_hand`` at 84x84, 400-step
rollouts. This is our own thin adapter, not robosuite's ``GymWrapper``.

* Actions: robosuite's 7-D ``[-1, 1]`` action (end-effector delta position and axis-angle, gripper).
* Observation: ``pixels[<camera>]`` upright frames and ``agent_pos`` -- robomimic's low-dim robot
  inputs: end-effector position (3), quaternion (4, xyzw), gripper joint positions (2).
  ``obs_mode="state"`` gives robomimic's low-dim ``object`` + ``robot0_proprio-state`` vector.
* Fast path: ``hard_reset=False`` (a reset re-samples placements in the same model, ~4 ms instead of
  rebuilding the sim and GL context); frames come from our own ``MujocoCameras`` on robosuite's
  model with multisampling and the shadow map off and shadow / reflection / skybox flags cleared,
  re-applied after every reset; collision geoms hidden as robosuite's camera observations hide
  them; only requested cameras are rendered; robosuite's own camera observables are off.
* ``reset(seed=s)`` alone fixes the episode: robosuite's placement samplers and initial-joint noise
  draw from NumPy's global generator, which is seeded from ``self.np_random`` for the reset and
  restored afterwards, so nothing outside is disturbed. What robosuite draws once per model load
  (Lift's cube size) is drawn under seed 0, so it is the same in every process.
* ``info``: ``is_success`` (robosuite's ``_check_success``), ``subgoals``: Lift ``grasped``,
  ``lifted``; MoveCan ``grasped``, ``can_picked``; Square ``grasped``, ``nut_lifted``, ``nut_on_peg``.
"""

from __future__ import annotations

import contextlib
import logging
from typing import Any

import numpy as np
from gymnasium import spaces

from h2r_envs.core import H2REnv, MujocoCameras, SceneLighting
from h2r_envs.errors import ConfigError
from h2r_envs.specs import SPECS

#: Geom groups robosuite leaves out of its camera observations (collision meshes).
COLLISION_GROUPS = (0,)

#: The robosuite environment behind each task name.
ROBOSUITE_ENVS = {"Lift": "Lift", "MoveCan": "PickPlaceCan", "Square": "NutAssemblySquare"}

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
    if task not in ROBOSUITE_ENVS:
        raise ConfigError(f"unknown robomimic task '{task}' (valid: {', '.join(ROBOSUITE_ENVS)})")
    name = env_args.get("env_name")
    if name != ROBOSUITE_ENVS[task]:
        raise ConfigError(f"the file was recorded on robosuite env '{name}', but h2r/Robomimic-{task}-v0 "
                          f"is '{ROBOSUITE_ENVS[task]}'")
    kw = env_args.get("env_kwargs", {})
    robots = kw.get("robots")
    robots = [robots] if isinstance(robots, str) else list(robots or [])
    if robots != ["Panda"]:
        raise ConfigError(f"the file was recorded with robots {robots}; h2r/Robomimic-{task}-v0 uses ['Panda']")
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
    return {"env_name": ROBOSUITE_ENVS[task], "env_version": _robosuite_version(), "type": 1,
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
    return robosuite.make(ROBOSUITE_ENVS[task], **kwargs)


def _spec_for(task: str):
    for spec in SPECS:
        if spec.suite == "robomimic" and spec.task == task:
            return spec
    raise KeyError(task)


class RobomimicEnv(H2REnv):
    """One robomimic task; see the module docstring for the contract details."""

    def __init__(self, task: str, *, cameras=None, image_size: int = 84, lighting: str = "default",
                 obs_mode: str = "pixels", render_mode: str | None = None):
        spec = _spec_for(task)
        self.available_cameras, self.default_cameras, self.instruction = spec.cameras, spec.default_cameras, spec.instruction
        super().__init__(cameras=cameras, image_size=image_size, lighting=lighting, obs_mode=obs_mode,
                         render_mode=render_mode)
        self.task = task
        with seeded_global_numpy(0):  # robosuite draws model details (Lift's cube size) at load time
            self._rs = make_robosuite(task)
            self._obs = self._rs.reset()
        self._cameras = None
        self._bind_model()
        self.mark_episode_start()
        state_dim = len(self._state_vector())
        # eef position (m, world), quaternion, finger joints (m): bounds well outside what the arm reaches
        self._pos_lo = np.array([-3.0] * 3 + [-1.0] * 4 + [-0.1] * 2, np.float32)
        self._build_spaces(7, spaces.Box(self._pos_lo, -self._pos_lo, dtype=np.float32),
                           spaces.Box(-np.inf, np.inf, (state_dim,), np.float32))

    @property
    def robosuite_env(self):
        """The robosuite env inside (experts and the dataset import read its state)."""
        return self._rs

    # --- hooks ---------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        with seeded_global_numpy(int(self.np_random.integers(2**31))):
            self._obs = self._rs.reset()
        self._reset_grippers()
        self._cameras.refresh()
        self.mark_episode_start()

    def load_model_xml(self, xml: str) -> None:
        """Rebuild the simulation from a model XML (a robomimic demo's ``model_file``).

        Asset paths inside the XML are rewritten to this robosuite install by robosuite's own
        ``edit_model_xml`` (files recorded elsewhere carry absolute mesh paths of that machine); the
        cameras and lights are rebuilt on the new model.
        """
        rs = self._rs
        rs.reset_from_xml_string(rs.edit_model_xml(xml))
        rs.sim.reset()
        self._bind_model()

    def _bind_model(self) -> None:
        """(Re)build what lives on robosuite's compiled model: our cameras, the lights, the gripper."""
        if self._cameras is not None:
            self._cameras.close()
        self._model, self._data = self._rs.sim.model._model, self._rs.sim.data._data
        self._cameras = MujocoCameras(self._model, self.image_size, hidden_groups=COLLISION_GROUPS)
        self._scene_lighting = SceneLighting(self._model, self._data)
        self._gripper = self._rs.robots[0].gripper

    def set_flat_state(self, state: np.ndarray, *, reset_controllers: bool = False) -> None:
        """Set robosuite's flattened MuJoCo state ``[time, qpos, qvel]`` and refresh the observations.

        With ``reset_controllers`` robosuite's reset runs first, so the controller and gripper
        state that lives outside MuJoCo's (the gripper's integrated command, the OSC's references)
        starts as at the beginning of an episode -- what replaying a recorded episode needs, and what
        robomimic's ``reset_to`` does.
        """
        if reset_controllers:
            with seeded_global_numpy(0):
                self._rs.reset()
            self._reset_grippers()
        self._rs.sim.set_state_from_flattened(np.asarray(state, np.float64))
        self.sync_after_state_set()
        if reset_controllers:  # nullspace posture, references and goals from the state just set
            for controller in self._rs.robots[0].composite_controller.part_controllers.values():
                controller.update(force=True)
                controller.update_initial_joints(np.array(controller.joint_pos))
                controller.reset_goal()

    def _reset_grippers(self) -> None:
        """Zero the grippers' integrated command, which robosuite's soft reset keeps from the last episode."""
        for gripper in self._rs.robots[0].gripper.values():
            gripper.current_action = np.zeros_like(gripper.current_action)

    def mark_episode_start(self) -> None:
        """Take the current object height as the episode's start (subgoals measure lifts from it)."""
        self._start_z = float(self.object_pos()[2])

    def flat_state(self) -> np.ndarray:
        """robosuite's flattened MuJoCo state ``[time, qpos, qvel]`` (what robomimic files store)."""
        return np.array(self._rs.sim.get_state().flatten())

    def sync_after_state_set(self) -> None:
        """Recompute observations after the MuJoCo state was set from outside (dataset import)."""
        self._rs.sim.forward()
        self._obs = self._rs._get_observations(force_update=True)

    def _sim_step(self, action: np.ndarray):
        self._obs, reward, _, _ = self._rs.step(action.astype(np.float64))
        return float(reward), False, self._sim_evaluate()

    def _object_geoms(self):
        rs = self._rs
        if self.task == "Lift":
            return rs.cube
        if self.task == "MoveCan":
            return [g for o in rs.objects for g in o.contact_geoms]
        return [g for n in rs.nuts for g in n.contact_geoms]

    def object_pos(self) -> np.ndarray:
        """World position of the task object (cube, can, square nut)."""
        rs = self._rs
        if self.task == "Lift":
            return np.array(rs.sim.data.body_xpos[rs.cube_body_id])
        key = "Can" if self.task == "MoveCan" else "SquareNut"
        return np.array(rs.sim.data.body_xpos[rs.obj_body_id[key]])

    def _sim_evaluate(self) -> dict[str, Any]:
        rs = self._rs
        success = bool(rs._check_success())
        grasped = bool(rs._check_grasp(gripper=self._gripper, object_geoms=self._object_geoms()))
        z = float(self.object_pos()[2])
        height = z - self._start_z  # above where the object was placed
        if self.task == "Lift":  # the cube rests ~2 cm above the table; success is 4 cm
            subgoals = {"grasped": grasped, "lifted": bool(z - rs.table_offset[2] > 0.03)}
        elif self.task == "MoveCan":
            subgoals = {"grasped": grasped, "can_picked": bool(grasped and height > 0.05)}
        else:
            subgoals = {"grasped": grasped, "nut_lifted": bool(grasped and height > 0.03), "nut_on_peg": success}
        return {"is_success": success, "subgoals": subgoals}

    def _render_camera(self, camera: str) -> np.ndarray:
        return self._cameras.render(self._data, camera)

    def _agent_pos(self) -> np.ndarray:
        o = self._obs
        p = np.concatenate([o["robot0_eef_pos"], o["robot0_eef_quat"], o["robot0_gripper_qpos"]]).astype(np.float32)
        return np.clip(p, self._pos_lo, -self._pos_lo)

    def _physics_warnings(self) -> int:
        return int(sum(w.number for w in self._data.warning))

    def _state_vector(self) -> np.ndarray:
        o = self._obs
        return np.concatenate([o["object-state"], o["robot0_proprio-state"]]).astype(np.float32)

    def privileged_state(self) -> np.ndarray:
        return self._state_vector()

    def close(self) -> None:
        self._cameras.close()
        self._rs.close()
