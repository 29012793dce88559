"""The ``lighting`` option of every env: the shipped lights, one fixed disturbance, or a random draw.

* ``"default"`` -- the scene's lights as the simulator ships them.
* ``"disturbed"`` -- one fixed, reproducible shift used for robustness evaluation: every light's
  diffuse and specular colour scaled by :data:`DISTURBED_INTENSITY` and tinted by
  :data:`DISTURBED_TINT` (warmer, dimmer), the headlight scaled by the same factor, and every light's
  direction and position turned :data:`DISTURBED_YAW_DEG` degrees about the world z axis.
* ``"randomized"`` -- a fresh draw at every reset for training-time augmentation: intensity factor
  uniform in :data:`RANDOMIZED_INTENSITY`, per-channel tint uniform in :data:`RANDOMIZED_TINT`, yaw
  uniform in :data:`RANDOMIZED_YAW_DEG`. It is drawn from the env's ``np_random`` *after* the task's
  own randomisation, so object placements for a seed are the same in every lighting mode.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

LIGHTING_MODES = ("default", "disturbed", "randomized")

DISTURBED_INTENSITY = 0.5
DISTURBED_TINT = (1.0, 0.8, 0.6)
DISTURBED_YAW_DEG = 45.0
RANDOMIZED_INTENSITY = (0.5, 1.5)
RANDOMIZED_TINT = (0.75, 1.0)
RANDOMIZED_YAW_DEG = (-60.0, 60.0)


def colour_shift(mode: str, rng: np.random.Generator) -> tuple[float, np.ndarray, float]:
    """``(intensity, tint (3,), yaw in degrees)`` of ``mode``; ``rng`` is used only if randomized."""
    if mode == "default":
        return 1.0, np.ones(3), 0.0
    if mode == "disturbed":
        return DISTURBED_INTENSITY, np.array(DISTURBED_TINT), DISTURBED_YAW_DEG
    intensity = rng.uniform(*RANDOMIZED_INTENSITY)
    tint = rng.uniform(*RANDOMIZED_TINT, size=3)
    return intensity, tint, rng.uniform(*RANDOMIZED_YAW_DEG)


class SceneLighting:
    """Applies the ``lighting`` modes to a MuJoCo model, always starting from its shipped lights."""

    def __init__(self, model: Any, data: Any):
        self._model = model
        #: The ``MjData`` whose world-frame lights it updates (an env that swaps its data rebinds it).
        self.data = data
        self._diffuse = model.light_diffuse.copy()
        self._specular = model.light_specular.copy()
        self._dir = model.light_dir.copy()
        self._pos = model.light_pos.copy()
        self._head_diffuse = np.array(model.vis.headlight.diffuse)
        self._head_ambient = np.array(model.vis.headlight.ambient)

    def apply(self, mode: str, rng: np.random.Generator) -> None:
        """Set the lights for ``mode`` (see the module docstring); ``rng`` is used only if randomized."""
        intensity, tint, yaw = colour_shift(mode, rng)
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

        mujoco.mj_camlight(m, self.data)
