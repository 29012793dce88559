"""The environment contract, implemented once for every suite by :class:`H2REnv`.

Observation (``obs_mode="pixels"``, the default)::

    Dict(pixels=Dict(<camera>=Box(uint8, (S, S, 3))), agent_pos=Box(float32, (n,)))

with upright images of side ``image_size``; ``obs_mode="state"`` returns the privileged simulator
state as one ``Box(float32, (d,))`` instead. With ``lazy_pixels=True`` the observation is
``Dict(agent_pos=...)`` -- the space says so -- and the frames of the current step come from
:meth:`H2REnv.render_pixels` only when asked for (the evaluation runner renders only the steps a
policy reads). Actions are ``Box(float32, -1, 1)``; a non-finite action or one of the wrong shape
raises :class:`~h2r_base.errors.InvalidActionError`. Every ``info`` holds ``is_success`` (bool),
``subgoals`` (dict of bool, the names the task's spec declares), ``task`` (instruction string) and
``physics_warnings`` (simulator warnings raised since the last reset), plus task-specific scalars.

Lighting modes are described in :mod:`h2r_envs.lighting`; rendering settings in
:mod:`h2r_envs.rendering`.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from h2r_base.errors import ConfigError, InvalidActionError, UnknownNameError
from h2r_envs.lighting import LIGHTING_MODES
from h2r_envs.specs import TaskSpec
from h2r_envs.wrappers import FlatDictObservation

__all__ = ["LIGHTING_MODES", "OBS_MODES", "FlatDictObservation", "H2REnv", "check_choice"]

OBS_MODES = ("pixels", "state")


def check_choice(kind: str, value: str, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`UnknownNameError` (also for a
    value that is not a string, e.g. ``None``)."""
    if not isinstance(value, str) or value not in choices:
        raise UnknownNameError(kind, value, choices)
    return value


def _init_parameters(spec: TaskSpec) -> list[Any]:
    """The ``__init__`` parameters of ``spec``'s env class and its bases up to ``gym.Env``, subclass first."""
    import inspect

    from h2r_base.plugins import resolve

    out = []
    for cls in resolve(spec.entry_point).__mro__:
        if cls is gym.Env:
            break
        if "__init__" in vars(cls):
            out += list(inspect.signature(cls.__init__).parameters.values())
    return out


def env_option_names(spec: TaskSpec) -> list[str]:
    """The keyword options ``gym.make(spec.env_id, ...)`` accepts (the env class's and :class:`H2REnv`'s)."""
    names = {p.name for p in _init_parameters(spec) if p.kind is p.KEYWORD_ONLY or p.kind is p.POSITIONAL_OR_KEYWORD}
    return sorted((names | {"max_episode_steps"}) - {"self", "spec", "task"})  # max_episode_steps: Gymnasium's own


def env_option_defaults(spec: TaskSpec) -> dict[str, Any]:
    """The default value of every keyword option of ``spec``'s env that has one (the subclass's win)."""
    out: dict[str, Any] = {}
    for p in reversed(_init_parameters(spec)):  # bases first, so a subclass's default overwrites
        if p.default is not p.empty:
            out[p.name] = p.default
    return out


def check_env_options(spec: TaskSpec, options: dict[str, Any]) -> None:
    """Raise :class:`UnknownNameError` for an option ``spec``'s env does not take, or a value outside the
    choices its class declares in ``option_choices`` -- before any env is built."""
    from h2r_base.plugins import resolve

    valid = env_option_names(spec)
    choices = getattr(resolve(spec.entry_point), "option_choices", {})
    for name, value in options.items():
        check_choice(f"option of {spec.env_id}", name, valid)
        if name in choices:
            check_choice(name, value, choices[name])


class H2REnv(gym.Env):
    """Base class of every ``h2r/`` env: spaces, option checks, action checks and the info layout.

    A suite implements the ``_sim_*`` hooks and :meth:`privileged_state`; this class builds the
    observation and info dicts, so every suite returns exactly the same layout.

    Args:
        spec: The task's declaration (cameras, instruction, subgoal names).
        cameras: Cameras to render (``None``: the task's defaults). Unknown names raise.
        image_size: Side of the square images.
        lighting: One of :data:`~h2r_envs.lighting.LIGHTING_MODES`.
        obs_mode: ``"pixels"`` (Dict observation) or ``"state"`` (privileged state vector).
        lazy_pixels: Pixel mode only: leave the frames out of the observation (and its space); the
            caller renders them with :meth:`render_pixels` when it needs them.
        render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns the first camera's frame).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 80}
    #: The values a string option may take (checked by :func:`check_env_options` before an env is built).
    option_choices: ClassVar[dict[str, Sequence[str]]] = {"lighting": LIGHTING_MODES, "obs_mode": OBS_MODES}

    def __init__(
        self,
        spec: TaskSpec,
        *,
        cameras: Sequence[str] | None = None,
        image_size: int = 224,
        lighting: str = "default",
        obs_mode: str = "pixels",
        lazy_pixels: bool = False,
        render_mode: str | None = None,
    ):
        self.task_spec = spec
        self.available_cameras, self.default_cameras = spec.cameras, spec.default_cameras
        self.instruction = spec.instruction
        cams = tuple(spec.default_cameras if cameras is None else ([cameras] if isinstance(cameras, str) else cameras))
        if not cams:
            raise ConfigError("cameras must name at least one camera")
        for cam in cams:
            check_choice("camera", cam, spec.cameras)
        if not isinstance(image_size, (int, np.integer)) or not 16 <= image_size <= 1024:
            raise ConfigError(f"image_size must be an int in [16, 1024], got {image_size!r}")
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.cameras = cams
        self.image_size = int(image_size)
        self.lighting = check_choice("lighting", lighting, LIGHTING_MODES)
        self.obs_mode = check_choice("obs_mode", obs_mode, OBS_MODES)
        if lazy_pixels and self.obs_mode != "pixels":
            raise ConfigError("lazy_pixels applies to obs_mode='pixels' only")
        self.lazy_pixels = bool(lazy_pixels)
        self.render_mode = render_mode

    @property
    def draws_pixels(self) -> bool:
        """Whether this env will ever be asked for frames (suites build their renderers only then)."""
        return self.obs_mode == "pixels" or self.render_mode is not None

    def _build_spaces(self, action_dim: int, agent_pos_space: spaces.Box, state_space: spaces.Box) -> None:
        """Called by the subclass once its simulator exists."""
        self.action_space = spaces.Box(-1.0, 1.0, (action_dim,), np.float32)
        self._action_shape = (action_dim,)
        self.state_space = state_space
        if self.obs_mode == "state":
            self.observation_space = state_space
        elif self.lazy_pixels:
            self.observation_space = spaces.Dict({"agent_pos": agent_pos_space})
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

    #: Bumped whenever what :meth:`privileged_state` holds changes, so that cached demos (which store it)
    #: and results of ``oracle-state`` are not reused across layouts.
    state_version: str = "1"

    @classmethod
    def task_frame(cls, states: np.ndarray) -> np.ndarray:
        """The quantities of privileged states ``(..., d)`` that one frame determines, ``(..., k)``:
        no velocities, rotations without sign flips (:mod:`h2r_envs.taskframe`). Encoder distillation
        and the state probe regress these. Default: the state itself (a suite whose vector has
        velocities or quaternions overrides it)."""
        return np.asarray(states, np.float32)

    def _apply_lighting(self, mode: str, rng: np.random.Generator) -> None:
        """Set the lights for a non-default mode; MuJoCo suites keep a ``SceneLighting`` here."""
        self._scene_lighting.apply(mode, rng)

    # --- public helpers -----------------------------------------------------------------------
    def render_pixels(self) -> dict[str, np.ndarray]:
        """The frames of every configured camera for the current state, as ``obs["pixels"]`` holds them."""
        return {c: self._render_camera(c) for c in self.cameras}

    def agent_pos(self) -> np.ndarray:
        """Proprioception of the current step, float32 ``(n,)`` (also available in state mode)."""
        return self._agent_pos()

    def evaluate_state(self) -> dict[str, Any]:
        """The complete ``info`` dict of the current simulator state, as ``step`` would return it.

        For callers that set the state from outside (dataset importers replaying recorded states).
        """
        return self._complete_info(self._sim_evaluate())

    def snapshot(self) -> Any:
        """The simulator's state now, for :meth:`restore` to return to (an expert's look-ahead plans).

        Raises:
            NotImplementedError: the suite cannot save its state (the robosuite-based suites can).
        """
        raise NotImplementedError(f"{type(self).__name__} cannot save and restore its simulator state")

    def restore(self, snapshot: Any) -> None:
        """Return to a :meth:`snapshot` of this env's current episode: the steps from there are the ones
        that followed it."""
        raise NotImplementedError(f"{type(self).__name__} cannot save and restore its simulator state")

    def simulate(self, action: np.ndarray) -> dict[str, Any]:
        """One step of the simulator without an observation (nothing rendered) and past any time limit;
        its ``info``. For look-ahead between :meth:`snapshot` and :meth:`restore`, not for episodes."""
        return self._complete_info(self._sim_step(self._checked(action))[2])

    # --- the Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._sim_reset()
        if self.lighting != "default":
            self._apply_lighting(self.lighting, self.np_random)
        return self._observation(), self.evaluate_state()

    def step(self, action):
        reward, truncated, info = self._sim_step(self._checked(action))
        return self._observation(), reward, False, truncated, self._complete_info(info)

    def _checked(self, action) -> np.ndarray:
        a = np.asarray(action)
        if a.dtype.kind not in "fiub":
            raise InvalidActionError(f"action must be real numbers, got dtype {a.dtype}")
        a = a.astype(np.float32, copy=False)
        if a.shape != self._action_shape:
            raise InvalidActionError(f"action must have shape {self._action_shape}, got {a.shape}")
        values = a.tolist()  # math.isfinite on a short list is ~4x cheaper than np.isfinite(a).all()
        if not all(map(math.isfinite, values)):
            raise InvalidActionError(f"action has non-finite entries: {values}")
        return a

    def render(self):
        if self.render_mode == "rgb_array":
            return self._render_camera(self.cameras[0])
        return None

    # --- shared pieces ------------------------------------------------------------------------
    def _observation(self):
        if self.obs_mode == "state":
            return self.privileged_state()
        if self.lazy_pixels:
            return {"agent_pos": self._agent_pos()}
        return {"pixels": self.render_pixels(), "agent_pos": self._agent_pos()}

    def _complete_info(self, info: dict[str, Any]) -> dict[str, Any]:
        info["task"] = self.instruction
        info["physics_warnings"] = self._physics_warnings()
        return info
