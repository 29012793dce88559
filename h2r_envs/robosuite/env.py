"""``RobosuiteEnv``: the base of every suite built on robosuite (Robomimic, RLBench, UR5, dual-arm).

It holds what they share: building the robosuite env quietly with its load-time NumPy draws seeded,
binding our cameras (:class:`~h2r_envs.rendering.MujocoCameras`, collision geoms hidden) and lights to
its compiled model, the seeded soft reset, stepping, rendering, MuJoCo's warnings and closing. A
suite's env calls :meth:`RobosuiteEnv._load` from its ``__init__`` and implements the task: where
objects start (``_sim_reset``), what succeeded (``_sim_evaluate``), its ``agent_pos`` and its
privileged state (``_state_vector``).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from h2r_envs.core import H2REnv
from h2r_envs.lighting import SceneLighting
from h2r_envs.rendering import MujocoCameras
from h2r_envs.robosuite.adapter import (
    COLLISION_GROUPS,
    mujoco_warnings,
    observations,
    quiet_robosuite,
    raw_model_data,
    seeded_global_numpy,
    sim_restore,
    sim_snapshot,
    soft_reset,
)


class RobosuiteEnv(H2REnv):
    """An :class:`~h2r_envs.core.H2REnv` over one robosuite env (``self._rs``)."""

    #: Our camera names -> the MuJoCo model's (a name not listed is the model's own).
    mujoco_cameras: ClassVar[dict[str, str]] = {}
    _rs: Any
    _obs: dict[str, Any]
    _site: int
    _cameras: MujocoCameras

    def _load(self, make: Callable[[], Any]) -> None:
        """Build the robosuite env with ``make()`` (robosuite imported quietly, the global NumPy draws
        it makes at load time seeded), reset it once, and bind our cameras and lights to its model."""
        quiet_robosuite()
        with seeded_global_numpy(0):
            self._rs = make()
            self._obs = self._rs.reset()
        self._bind_model()
        self._site = self._rs.robots[0].eef_site_id["right"]

    def _bind_model(self) -> None:
        """(Re)bind what lives on robosuite's compiled model: our cameras (their GL context is made by
        the first frame, in the process that draws it) and the lights."""
        if getattr(self, "_cameras", None) is not None:  # a rebuilt model (robomimic's model_file)
            self._cameras.close()
        self._model, self._data = raw_model_data(self._rs)
        self._cameras = MujocoCameras(self._model, self.image_size, hidden_groups=COLLISION_GROUPS)
        self._scene_lighting = SceneLighting(self._model, self._data)

    @property
    def robosuite_env(self):
        """The robosuite env inside (experts and the dataset import read its state)."""
        return self._rs

    def eef_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """End-effector site position and rotation matrix (world)."""
        d = self._rs.sim.data
        return np.array(d.site_xpos[self._site]), np.array(d.site_xmat[self._site]).reshape(3, 3)

    def _soft_reset(self, rng: np.random.Generator) -> None:
        """robosuite's soft reset, seeded from ``rng``, grippers' integrated command zeroed
        (:func:`~h2r_envs.robosuite.adapter.soft_reset`); its observations become ``self._obs``."""
        self._obs = soft_reset(self._rs, int(rng.integers(2**31)))

    def _observe(self) -> None:
        """Recompute the observations after the state was set or objects were placed."""
        self._rs.sim.forward()
        self._obs = observations(self._rs)

    def _step_robosuite(self, action: np.ndarray) -> float:
        """One control step; returns robosuite's reward."""
        self._obs, reward, _, _ = self._rs.step(action.astype(np.float64))
        return float(reward)

    def _sim_step(self, action: np.ndarray):
        self._step_robosuite(action)
        info = self._sim_evaluate()
        return float(info["is_success"]), False, info

    def snapshot(self) -> Any:
        return sim_snapshot(self._rs)

    def restore(self, snapshot: Any) -> None:
        self._obs = sim_restore(self._rs, snapshot)
        self._model, self._data = raw_model_data(self._rs)
        self._scene_lighting.data = self._data

    def _render_camera(self, camera: str) -> np.ndarray:
        return self._cameras.render(self._data, self.mujoco_cameras.get(camera, camera))

    def _physics_warnings(self) -> int:
        return mujoco_warnings(self._data)

    @abstractmethod
    def _state_vector(self) -> np.ndarray:
        """The privileged state (``obs_mode="state"``)."""

    def privileged_state(self) -> np.ndarray:
        return self._state_vector()

    def close(self) -> None:
        self._cameras.close()
        self._rs.close()
