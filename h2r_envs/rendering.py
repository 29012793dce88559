"""Fast offscreen rendering of MuJoCo cameras (software EGL is the common case).

Anti-aliasing (multisampling), the shadow map, reflections and the skybox are off by default: about
3-10x faster under software rendering, measured by ``bench/render.py`` against the simulators'
defaults. Only the cameras a caller asks for are drawn.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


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

    @property
    def renderer(self) -> Any:
        """The ``mujoco.Renderer`` inside (tests compare its raw frames with ours)."""
        return self._renderer

    def close(self) -> None:
        """Release the GL context (an unclosed one prints EGL errors at exit)."""
        self._renderer.close()
