"""``h2r-eval doctor``: is this machine able to run the harness, and how fast.

Checks, each printed as one line ``ok`` / ``warn`` / ``FAIL`` with the fix for what fails:

* the GL backend: an offscreen MuJoCo frame drawn in a child process (so a hang cannot block the
  doctor, and the parent never holds a GL context), EGL first, then OSMesa;
* installed versions against the pins this package declares;
* free disk under ``$H2R_HOME``;
* CUDA visibility and the CPU threads torch may use;
* per suite, measured env steps/s (no rendering) and ms per camera frame on its first task.

The exit code is 1 when a check fails, 0 otherwise.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata

from h2r_base.storage import h2r_home

#: Below this much free space under $H2R_HOME the demo / feature caches are likely to fill the disk.
MIN_FREE_GIB, WARN_FREE_GIB = 2.0, 10.0
GL_TIMEOUT_S = 60
GL_FIX = {
    "egl": "install EGL + Mesa (Debian/Ubuntu: apt install libegl1 libgl1-mesa-dri) or an NVIDIA driver",
    "osmesa": "install OSMesa (Debian/Ubuntu: apt install libosmesa6) and set MUJOCO_GL=osmesa",
}
_GL_PROBE = r"""
import mujoco, numpy as np
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><light pos='0 0 1'/><geom type='box' size='.1 .1 .1' rgba='1 0 0 1'/>"
                                   "<camera name='c' pos='0 -1 .3' xyaxes='1 0 0 0 .3 1'/></worldbody></mujoco>")
d = mujoco.MjData(m); mujoco.mj_forward(m, d)
r = mujoco.Renderer(m, 32, 32); r.update_scene(d, camera='c'); img = r.render(); r.close()
assert img[..., 0].max() > 0, "blank frame"
print("drew", int(img.sum()))
"""


@dataclass
class Check:
    status: str  # ok | warn | FAIL
    name: str
    detail: str
    fix: str = ""


def check_gl() -> list[Check]:
    """Draw one frame with each backend in a fresh process; the first that works is reported."""
    wanted = os.environ.get("MUJOCO_GL", "egl")
    tried: list[str] = []
    for backend in dict.fromkeys([wanted, "egl", "osmesa"]):
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        try:
            out = subprocess.run([sys.executable, "-c", _GL_PROBE], env=env, capture_output=True, text=True,
                                 timeout=GL_TIMEOUT_S)
            ok = out.returncode == 0 and "drew" in out.stdout
            why = "" if ok else (out.stderr.strip().splitlines() or ["no output"])[-1][:160]
        except subprocess.TimeoutExpired:
            ok, why = False, f"no frame in {GL_TIMEOUT_S} s"
        if ok:
            status = "ok" if backend == wanted else "warn"
            fix = "" if backend == wanted else f"set MUJOCO_GL={backend} (MUJOCO_GL={wanted} does not draw)"
            return [Check(status, "gl", f"MUJOCO_GL={backend} draws offscreen"
                          + (f" ({'; '.join(tried)})" if tried else ""), fix)]
        tried.append(f"{backend}: {why}")
    return [Check("FAIL", "gl", "no offscreen backend draws: " + "; ".join(tried),
                  f"{GL_FIX['egl']}; or {GL_FIX['osmesa']}")]


def _pins() -> dict[str, str]:
    pins = {}
    for req in metadata.requires("h2r") or []:
        spec = req.split(";")[0].strip()
        if "==" in spec:
            name, version = spec.split("==", 1)
            pins[name.strip()] = version.strip()
    return pins


def check_versions() -> list[Check]:
    wrong = []
    pins = _pins()
    for name, pinned in sorted(pins.items()):
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            have = "absent"
        if have != pinned:
            wrong.append(f"{name} {have} (pinned {pinned})")
    if wrong:
        return [Check("FAIL", "versions", "; ".join(wrong),
                      "reinstall the pinned stack: make setup (or uv pip sync requirements.lock)")]
    return [Check("ok", "versions", f"{len(pins)} pinned packages at their pins")]


def check_disk() -> list[Check]:
    home = h2r_home()
    probe = home
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free / 2**30
    detail = f"{free:.1f} GiB free under {home}"
    if free < MIN_FREE_GIB:
        return [Check("FAIL", "disk", detail, f"free space or point H2R_HOME at a disk with > {WARN_FREE_GIB:.0f} GiB")]
    if free < WARN_FREE_GIB:
        return [Check("warn", "disk", detail, f"a paper-preset table caches tens of GiB; > {WARN_FREE_GIB:.0f} GiB advised")]
    return [Check("ok", "disk", detail)]


def check_compute() -> list[Check]:
    import torch

    threads = f"torch uses {torch.get_num_threads()} of {os.cpu_count()} CPU threads"
    if torch.cuda.is_available():
        names = ", ".join(torch.cuda.get_device_name(i) for i in range(torch.cuda.device_count()))
        return [Check("ok", "compute", f"CUDA: {names}; {threads}")]
    return [Check("ok", "compute", f"no CUDA device visible (encoders and policies run on the CPU); {threads}")]


def check_speed(suites: list[str] | None = None, steps: int = 20, image_size: int = 112) -> list[Check]:
    """Steps/s without rendering and ms per camera frame, on each suite's first task (random actions)."""
    import gymnasium as gym
    import numpy as np

    import h2r_envs

    out = []
    for suite in suites or h2r_envs.suites():
        spec = h2r_envs.suite_specs(suite)[0]
        try:
            env = gym.make(spec.env_id, image_size=image_size, lazy_pixels=True)
            env.reset(seed=0)
            rng = np.random.default_rng(0)
            t0 = time.perf_counter()
            for _ in range(steps):
                _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
                if term or trunc:
                    env.reset()
            step_s = (time.perf_counter() - t0) / steps
            base = env.unwrapped
            base.render_pixels()  # the GL context is made by the first frame
            t1 = time.perf_counter()
            for _ in range(5):
                base.render_pixels()
            frame_ms = (time.perf_counter() - t1) / 5 / len(base.cameras) * 1e3
            env.close()
            out.append(Check("ok", f"speed {suite}", f"{spec.task}: {1 / step_s:.0f} env steps/s (default options), "
                                                     f"{frame_ms:.1f} ms per {image_size}x{image_size} frame"))
        except Exception as err:  # noqa: BLE001 -- the doctor reports every failure instead of stopping
            out.append(Check("FAIL", f"speed {suite}", f"{spec.env_id}: {type(err).__name__}: {err}"[:300],
                             "see the gl and versions lines above"))
    return out


def run_doctor(*, speed: bool = True, suites: list[str] | None = None, stream=None) -> int:
    """Run every check, print them to ``stream`` (stdout) and return the exit code."""
    stream = stream or sys.stdout
    checks = check_gl() + check_versions() + check_disk() + check_compute()
    if speed and all(c.status != "FAIL" for c in checks if c.name == "gl"):
        checks += check_speed(suites)
    width = max(len(c.name) for c in checks)
    for c in checks:
        print(f"{c.status:4s}  {c.name:{width}s}  {c.detail}", file=stream)
        if c.fix:
            print(f"{'':4s}  {'':{width}s}  fix: {c.fix}", file=stream)
    failed = [c.name for c in checks if c.status == "FAIL"]
    print(f"{len(failed)} problem(s): {', '.join(failed)}" if failed else "all checks passed", file=stream)
    return 1 if failed else 0

