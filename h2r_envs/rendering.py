"""Fast offscreen rendering of MuJoCo cameras (software EGL is the common case).

Anti-aliasing (multisampling), the shadow map, reflections and the skybox are off by default: about
3-10x faster under software rendering, measured by ``bench/render.py`` against the simulators'
defaults. Only the cameras a caller asks for are drawn.

GL contexts are made lazily, by the first frame, in the process that draws it; a context never
crosses a fork. EGL cannot be used in a child forked after its parent drew anything (measured: the
child's first ``mujoco.Renderer`` blocks forever), so such a child gets a one-line
:class:`GLForkError` naming the fix instead of a hang. Building an env does not draw, so
``gymnasium.make_vec(..., vectorization_mode="async")`` works with the default ``fork`` start method:
Gymnasium's spaces-reading env in the parent never touches GL.
"""

from __future__ import annotations

import atexit
import os
import weakref
from collections.abc import Iterable
from typing import Any

import numpy as np

from h2r_base.errors import H2RError

#: The process that made a GL context, and whether this process was forked from one that had.
_drew_in_pid: int | None = None
_forked_after_drawing = False


class GLForkError(H2RError):
    """A forked process tried to draw after its parent had drawn with EGL (which would block forever)."""


def _mark_child() -> None:
    global _forked_after_drawing
    if _drew_in_pid is not None:
        _forked_after_drawing = True


os.register_at_fork(after_in_child=_mark_child)


def _check_can_draw() -> None:
    if _forked_after_drawing and os.environ.get("MUJOCO_GL", "egl") == "egl":
        raise GLForkError(
            f"process {os.getpid()} was forked after its parent drew with EGL, which cannot cross a fork; "
            "start workers with the 'spawn' method (gymnasium.make_vec(..., vector_kwargs={'context': 'spawn'}), "
            "multiprocessing.get_context('spawn')) or do not render in the parent before forking")


#: Every live MujocoCameras, and the process whose exit hook closes them.
_live: weakref.WeakSet[MujocoCameras] = weakref.WeakSet()
_hooked_pid: int | None = None


def _close_all() -> None:
    for cameras in list(_live):
        cameras.close()


def _hook_exit() -> None:
    """Close unclosed renderers at exit, before EGL is terminated: mujoco registers its
    ``eglTerminate`` when the first context is made, and exit hooks run last-registered first, so this
    one is registered right after. Without it an env nobody closed prints EGL errors at exit."""
    global _hooked_pid
    if _hooked_pid != os.getpid():
        atexit.register(_close_all)
        _hooked_pid = os.getpid()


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
        free: Cameras the model does not declare, by name: ``(lookat (3,), distance, azimuth, elevation)``
            in degrees, drawn as MuJoCo free cameras (the viewer's camera, fixed at that pose).
    """

    def __init__(self, model: Any, image_size: int, *, flip: Iterable[str] = (), fast: bool = True,
                 hidden_groups: Iterable[int] = (), free: dict[str, tuple[Any, float, float, float]] | None = None):
        import mujoco

        if fast:
            model.vis.quality.offsamples = 0
            model.vis.quality.shadowsize = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, image_size)
        model.vis.global_.offheight = max(model.vis.global_.offheight, image_size)
        self._model, self._size = model, image_size
        self._renderer: Any = None
        self._pid: int | None = None
        self._fast = fast
        self._flip = frozenset(flip)
        self._option = mujoco.MjvOption()
        for group in hidden_groups:
            self._option.geomgroup[group] = 0
        self._free: dict[str, Any] = {}
        for name, (lookat, distance, azimuth, elevation) in (free or {}).items():
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:], cam.distance, cam.azimuth, cam.elevation = lookat, distance, azimuth, elevation
            self._free[name] = cam

    def _ensure(self) -> Any:
        """The renderer of this process, made on first use (an inherited one is dropped, never used)."""
        global _drew_in_pid
        if self._renderer is None or self._pid != os.getpid():
            import mujoco

            _check_can_draw()
            self._renderer = mujoco.Renderer(self._model, self._size, self._size)
            self._pid = _drew_in_pid = os.getpid()
            _live.add(self)
            _hook_exit()
            self.refresh()
        return self._renderer

    def refresh(self) -> None:
        """(Re-)clear the shadow, reflection and skybox flags; suites whose resets touch the scene call it."""
        import mujoco

        if self._fast and self._renderer is not None and self._pid == os.getpid():
            flags = self._renderer.scene.flags
            for flag in (
                mujoco.mjtRndFlag.mjRND_SHADOW,
                mujoco.mjtRndFlag.mjRND_REFLECTION,
                mujoco.mjtRndFlag.mjRND_SKYBOX,
            ):
                flags[flag] = 0

    def render(self, data: Any, camera: str) -> np.ndarray:
        """One upright frame of ``camera``: uint8 ``(S, S, 3)``."""
        renderer = self._ensure()
        renderer.update_scene(data, camera=self._free.get(camera, camera), scene_option=self._option)
        image = renderer.render()
        if camera in self._flip:
            image = np.ascontiguousarray(image[::-1, ::-1])
        return image

    @property
    def renderer(self) -> Any:
        """The ``mujoco.Renderer`` inside, made if needed (tests compare its raw frames with ours)."""
        return self._ensure()

    def close(self) -> None:
        """Release this process's GL context, if it made one (an unclosed one prints EGL errors at exit)."""
        if self._renderer is not None and self._pid == os.getpid():
            self._renderer.close()
        self._renderer = None
        _live.discard(self)
