"""robosuite set up as robomimic's image datasets were made, and the ``env_args`` those files carry.

robomimic's settings (:data:`ROBOSUITE_KWARGS`, checked against a dataset file's ``env_args`` by
:func:`check_env_args`): a Panda with the OSC pose controller (robosuite's BASIC composite
controller, whose arm part is robomimic's ``OSC_POSE`` config), 20 Hz control, no reward shaping, cameras
``agentview`` and ``robot0_eye_in_hand`` at 84x84. Every robosuite env name comes from the task's spec.
What every robosuite suite shares is in :mod:`h2r_envs.robosuite`.
"""

from __future__ import annotations

from typing import Any

from h2r_base.errors import ConfigError
from h2r_envs.robosuite.adapter import CONTROL_FREQ, OSC_POSE, controller_config, quiet_robosuite
from h2r_envs.specs import task_spec

#: ``env_kwargs`` robomimic's image datasets carry (minus the controller, see :func:`controller_config`).
ROBOSUITE_KWARGS: dict[str, Any] = {
    "robots": "Panda",
    "control_freq": CONTROL_FREQ,
    "reward_shaping": False,
    "use_object_obs": True,
    "camera_names": ["agentview", "robot0_eye_in_hand"],
    "camera_heights": 84,
    "camera_widths": 84,
    "camera_depths": False,
    "ignore_done": True,
}

_OSC_KEYS = ("type", "output_max", "output_min", "kp", "damping_ratio", "impedance_mode", "uncouple_pos_ori")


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


def make_robosuite(task: str, **overrides):
    """The robosuite env of ``task`` with our settings (no renderer; our cameras render)."""
    quiet_robosuite()
    import robosuite

    kwargs = {**ROBOSUITE_KWARGS, "controller_configs": controller_config(), "has_renderer": False,
              "has_offscreen_renderer": False, "use_camera_obs": False, "hard_reset": False, **overrides}
    return robosuite.make(task_spec("robomimic", task).params.robosuite_env, **kwargs)
