"""The environment contract of DESIGN.md section 3, implemented once for every suite.

Observation (``obs_mode="pixels"``, the default)::

    Dict(pixels=Dict(<camera>=Box(uint8, (S, S, 3))), agent_pos=Box(float32, (n,)))

with upright images of side ``image_size``; ``obs_mode="state"`` returns the privileged simulator
state as one ``Box(float32, (d,))`` instead. Actions are ``Box(float32, -1, 1)``; a non-finite action
or one of the wrong shape raises :class:`~h2r_envs.errors.InvalidActionError`. Every ``info`` holds
``is_success`` (bool), ``subgoals`` (dict of bool), ``task`` (instruction string) and
``physics_warnings`` (MuJoCo warnings raised since the last reset), plus task-specific scalars.

Lighting (``lighting=``):

* ``"default"`` -- the scene's lights as the simulator ships them.
* ``"disturbed"`` -- one fixed, reproducible shift used for robustness evaluation: every light's
  diffuse and specular colour scaled by :data:`DISTURBED_INTENSITY` and tinted by
  :data:`DISTURBED_TINT` (warmer, dimmer), the headlight scaled by the same factor, and every light's
  direction and position turned :data:`DISTURBED_YAW_DEG` degrees about the world z axis.
* ``"randomized"`` -- a fresh draw at every reset for training-time augmentation: intensity factor
  uniform in :data:`RANDOMIZED_INTENSITY`, per-channel tint uniform in :data:`RANDOMIZED_TINT`, yaw
  uniform in :data:`RANDOMIZED_YAW_DEG`. It is drawn from ``self.np_random`` *after* the task's own
  randomisation, so object placements for a seed are the same in every lighting mode.

Rendering uses software-friendly settings (no multisampling, shadows, reflections or skybox), which
`bench/render.py` measures against the simulators' defaults; only the requested cameras are drawn.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from h2r_envs.errors import ConfigError, InvalidActionError, UnknownNameError

LIGHTING_MODES = ("default", "disturbed", "randomized")
OBS_MODES = ("pixels", "state")

DISTURBED_INTENSITY = 0.5
DISTURBED_TINT = (1.0, 0.8, 0.6)
DISTURBED_YAW_DEG = 45.0
RANDOMIZED_INTENSITY = (0.5, 1.5)
RANDOMIZED_TINT = (0.75, 1.0)
RANDOMIZED_YAW_DEG = (-60.0, 60.0)


class MujocoCameras:
    """Draws named cameras of one MuJoCo model into uint8 arrays.

    Args:
        model: The ``mujoco.MjModel``. With ``fast=True`` its offscreen multisampling and shadow map
            are switched off here, which has to happen before the GL context exists.
        image_size: Side ``S`` of the square images.
        flip: Cameras whose images come out rotated by 180 degrees and are turned upright.
        hidden_groups: Geom groups not drawn (robosuite hides its collision geoms, group 0, in its
            camera observations).
        fast: Apply the fast settings (the default). ``False`` keeps the model's own settings; the
            benchmark uses it as the peer.
    """

    def __init__(self, model: Any, image_size: int, *, flip: Iterable[str] = (), fast: bool = True,
                 hidden_groups: Iterable[int] = ()):
        import mujoco

        if fast:
            model.vis.quality.offsamples = 0
            model.vis.quality.shadowsize = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, image_size)
        model.vis.global_.offheight = max(model.vis.global_.offheight, image_size)
        self._renderer = mujoco.Renderer(model, image_size, image_size)
        self._fast = fast
        self.refresh()
        self._flip = frozenset(flip)
        self._option = mujoco.MjvOption()
        for group in hidden_groups:
            self._option.geomgroup[group] = 0

    def refresh(self) -> None:
        """(Re-)clear the shadow, reflection and skybox flags; suites whose resets touch the scene call it."""
        import mujoco

        if self._fast:
            flags = self._renderer.scene.flags
            for flag in (
                mujoco.mjtRndFlag.mjRND_SHADOW,
                mujoco.mjtRndFlag.mjRND_REFLECTION,
                mujoco.mjtRndFlag.mjRND_SKYBOX,
            ):
                flags[flag] = 0

    def render(self, data: Any, camera: str) -> np.ndarray:
        """One upright frame of ``camera``: uint8 ``(S, S, 3)``."""
        self._renderer.update_scene(data, camera=camera, scene_option=self._option)
        image = self._renderer.render()
        if camera in self._flip:
            image = np.ascontiguousarray(image[::-1, ::-1])
        return image

    def close(self) -> None:
        """Release the GL context (an unclosed one prints EGL errors at exit)."""
        self._renderer.close()


class SceneLighting:
    """Applies the ``lighting`` modes to a MuJoCo model, always starting from its shipped lights."""

    def __init__(self, model: Any, data: Any):
        self._model, self._data = model, data
        self._diffuse = model.light_diffuse.copy()
        self._specular = model.light_specular.copy()
        self._dir = model.light_dir.copy()
        self._pos = model.light_pos.copy()
        self._head_diffuse = np.array(model.vis.headlight.diffuse)
        self._head_ambient = np.array(model.vis.headlight.ambient)

    def apply(self, mode: str, rng: np.random.Generator) -> None:
        """Set the lights for ``mode`` (see the module docstring); ``rng`` is used only if randomized."""
        if mode == "default":
            intensity, tint, yaw = 1.0, np.ones(3), 0.0
        elif mode == "disturbed":
            intensity, tint, yaw = DISTURBED_INTENSITY, np.array(DISTURBED_TINT), DISTURBED_YAW_DEG
        else:
            intensity = rng.uniform(*RANDOMIZED_INTENSITY)
            tint = rng.uniform(*RANDOMIZED_TINT, size=3)
            yaw = rng.uniform(*RANDOMIZED_YAW_DEG)
        m = self._model
        m.light_diffuse[:] = np.clip(self._diffuse * intensity * tint, 0.0, 1.0)
        m.light_specular[:] = np.clip(self._specular * intensity * tint, 0.0, 1.0)
        c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        m.light_dir[:] = self._dir @ rot.T
        m.light_pos[:] = self._pos @ rot.T
        m.vis.headlight.diffuse[:] = np.clip(self._head_diffuse * intensity * tint, 0.0, 1.0)
        m.vis.headlight.ambient[:] = np.clip(self._head_ambient * intensity, 0.0, 1.0)
        # World-frame light poses (data.light_xpos / light_xdir) are derived by mj_camlight.
        import mujoco

        mujoco.mj_camlight(m, self._data)


def check_choice(kind: str, value: str, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`UnknownNameError`."""
    if value not in choices:
        raise UnknownNameError(kind, value, choices)
    return value


class H2REnv(gym.Env):
    """Base class of every ``h2r/`` env: spaces, option checks, action checks and the info layout.

    A suite implements the ``_sim_*`` hooks and :meth:`privileged_state`; this class builds the
    observation and info dicts, so every suite returns exactly the same layout.

    Args:
        cameras: Cameras to render (``None``: the task's defaults). Unknown names raise.
        image_size: Side of the square images.
        lighting: One of :data:`LIGHTING_MODES`.
        obs_mode: ``"pixels"`` (Dict observation) or ``"state"`` (privileged state vector).
        render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns the first camera's frame).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}

    #: Every camera this env can render; set by the subclass.
    available_cameras: tuple[str, ...] = ()
    #: Cameras used when none are requested; set by the subclass.
    default_cameras: tuple[str, ...] = ()
    #: The instruction string placed in ``info["task"]``; set by the subclass.
    instruction: str = ""

    def __init__(
        self,
        *,
        cameras: Sequence[str] | None = None,
        image_size: int = 224,
        lighting: str = "default",
        obs_mode: str = "pixels",
        render_mode: str | None = None,
    ):
        cams = tuple(self.default_cameras if cameras is None else ([cameras] if isinstance(cameras, str) else cameras))
        if not cams:
            raise ConfigError("cameras must name at least one camera")
        for cam in cams:
            check_choice("camera", cam, self.available_cameras)
        if not isinstance(image_size, (int, np.integer)) or not 16 <= image_size <= 1024:
            raise ConfigError(f"image_size must be an int in [16, 1024], got {image_size!r}")
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.cameras = cams
        self.image_size = int(image_size)
        self.lighting = check_choice("lighting", lighting, LIGHTING_MODES)
        self.obs_mode = check_choice("obs_mode", obs_mode, OBS_MODES)
        self.render_mode = render_mode

    def _build_spaces(self, action_dim: int, agent_pos_space: spaces.Box, state_space: spaces.Box) -> None:
        """Called by the subclass once its simulator exists."""
        self.action_space = spaces.Box(-1.0, 1.0, (action_dim,), np.float32)
        self._action_shape = (action_dim,)
        self.state_space = state_space
        if self.obs_mode == "state":
            self.observation_space = state_space
        else:
            image = spaces.Box(0, 255, (self.image_size, self.image_size, 3), np.uint8)
            self.observation_space = spaces.Dict(
                {"pixels": spaces.Dict({c: image for c in self.cameras}), "agent_pos": agent_pos_space}
            )

    # --- hooks a suite implements -------------------------------------------------------------
    @abstractmethod
    def _sim_reset(self) -> None:
        """Reset the simulator, drawing every random choice from ``self.np_random``."""

    @abstractmethod
    def _sim_step(self, action: np.ndarray) -> tuple[float, bool, dict[str, Any]]:
        """Apply a checked action; return ``(reward, truncated, info)``.

        ``info`` is a fresh dict holding ``is_success`` (bool), ``subgoals`` (dict of bool) and the
        task's scalars; :meth:`step` adds ``task`` and ``physics_warnings``.
        """

    @abstractmethod
    def _sim_evaluate(self) -> dict[str, Any]:
        """The ``info`` dict of the current state, as :meth:`_sim_step` builds it (used after reset)."""

    @abstractmethod
    def _render_camera(self, camera: str) -> np.ndarray:
        """One upright uint8 ``(S, S, 3)`` frame."""

    @abstractmethod
    def _agent_pos(self) -> np.ndarray:
        """Proprioception, float32 ``(n,)``."""

    @abstractmethod
    def _physics_warnings(self) -> int:
        """Simulator warnings raised since the last reset."""

    @abstractmethod
    def privileged_state(self) -> np.ndarray:
        """The full task state (robot + objects + goal), float32 ``(d,)``, as ``obs_mode="state"``."""

    def _apply_lighting(self, mode: str, rng: np.random.Generator) -> None:
        """Set the lights for a non-default mode; MuJoCo suites keep a :class:`SceneLighting` here."""
        self._scene_lighting.apply(mode, rng)

    #: When true, ``reset``/``step`` return ``pixels`` as an empty dict and nothing is rendered until
    #: :meth:`render_pixels` is called. The evaluation runner sets it, so chunked policies, which read
    #: an observation only when they plan a new chunk, cost a render only then.
    defer_pixels: bool = False

    def render_pixels(self) -> dict[str, np.ndarray]:
        """The frames of every configured camera for the current state, as ``obs["pixels"]`` holds them."""
        return {c: self._render_camera(c) for c in self.cameras}

    def agent_pos(self) -> np.ndarray:
        """Proprioception of the current step, float32 ``(n,)`` (also available in state mode)."""
        return self._agent_pos()

    # --- the Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._sim_reset()
        if self.lighting != "default":
            self._apply_lighting(self.lighting, self.np_random)
        return self._observation(), self._complete_info(self._sim_evaluate())

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != self._action_shape:
            raise InvalidActionError(f"action must have shape {self._action_shape}, got {a.shape}")
        values = a.tolist()  # math.isfinite on a short list is ~4x cheaper than np.isfinite(a).all()
        if not all(map(math.isfinite, values)):
            raise InvalidActionError(f"action has non-finite entries: {values}")
        reward, truncated, info = self._sim_step(a)
        return self._observation(), reward, False, truncated, self._complete_info(info)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._render_camera(self.cameras[0])
        return None

    # --- shared pieces ------------------------------------------------------------------------
    def _observation(self):
        if self.obs_mode == "state":
            return self.privileged_state()
        return {"pixels": {} if self.defer_pixels else self.render_pixels(), "agent_pos": self._agent_pos()}

    def _complete_info(self, info: dict[str, Any]) -> dict[str, Any]:
        info["task"] = self.instruction
        info["physics_warnings"] = self._physics_warnings()
        return info


class FlatDictObservation(gym.ObservationWrapper):
    """One-level Dict observations for clients that reject nested Dicts (stable-baselines3).

    ``{"pixels": {"corner2": img}, "agent_pos": p}`` becomes ``{"pixels/corner2": img, "agent_pos": p}``.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise ConfigError("FlatDictObservation needs a Dict observation space (obs_mode='pixels')")
        flat: dict[str, spaces.Space] = {}
        for key, sub in space.spaces.items():
            if isinstance(sub, spaces.Dict):
                flat.update({f"{key}/{k}": s for k, s in sub.spaces.items()})
            else:
                flat[key] = sub
        self.observation_space = spaces.Dict(flat)

    def observation(self, observation):
        out = {}
        for key, value in observation.items():
            if isinstance(value, dict):
                out.update({f"{key}/{k}": v for k, v in value.items()})
            else:
                out[key] = value
        return out
