"""The task seam: a task added by one declaration in a module of its own passes the registry-wide
conformance tests with no other edit, and a bad declaration is refused at registration."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from h2r_base.errors import ConfigError
from h2r_envs import get_spec, register_task
from h2r_envs.specs import unregister_task

ROOT = Path(__file__).resolve().parents[2]

#: A whole suite in one temporary module: a point that moves to a goal, its expert, one declaration.
TOY_SUITE = '''
import numpy as np
from gymnasium import spaces

from h2r_envs.core import H2REnv
from h2r_envs.experts import Expert
from h2r_envs.lighting import colour_shift
from h2r_envs.specs import TaskSpec, register_task, task_spec


class ToyReachEnv(H2REnv):
    def __init__(self, task, *, image_size=32, **options):
        super().__init__(task_spec("toysuite", task), image_size=image_size, **options)
        box = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._build_spaces(2, box, spaces.Box(-1.0, 1.0, (4,), np.float32))
        self._pos = self._goal = np.zeros(2, np.float32)
        self._colour = np.ones(3, np.float32)

    def _sim_reset(self):
        self._pos, self._goal = self.np_random.uniform(-0.9, 0.9, (2, 2)).astype(np.float32)
        self._start = float(np.linalg.norm(self._goal - self._pos))

    def _apply_lighting(self, mode, rng):
        intensity, tint, _ = colour_shift(mode, rng)
        self._colour = (intensity * tint).astype(np.float32)

    def _sim_step(self, action):
        self._pos = np.clip(self._pos + 0.1 * action, -1.0, 1.0).astype(np.float32)
        info = self._sim_evaluate()
        return -info["distance"], False, info

    def _sim_evaluate(self):
        d = float(np.linalg.norm(self._goal - self._pos))
        return {"is_success": d < 0.05, "subgoals": {"halfway": d < 0.5 * self._start}, "distance": d}

    def _render_camera(self, camera):
        s = self.image_size
        img = np.full((s, s, 3), 40, np.uint8)
        for (x, y), colour in ((self._goal, (0, 200, 0)), (self._pos, (220, 60, 60))):
            r, c = int((1 - y) / 2 * (s - 1)), int((x + 1) / 2 * (s - 1))
            img[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = colour
        return np.clip(img * self._colour, 0, 255).astype(np.uint8)

    def _agent_pos(self):
        return self._pos.copy()

    def _physics_warnings(self):
        return 0

    def privileged_state(self):
        return np.concatenate([self._pos, self._goal]).astype(np.float32)


class ToyReachExpert(Expert):
    def act(self, obs, info):
        state = self.env.privileged_state()
        return np.clip((state[2:] - state[:2]) / 0.1, -1.0, 1.0).astype(np.float32)


register_task(TaskSpec(
    env_id="h2r/ToySuite-Reach-v0", suite="toysuite", task="Reach", entry_point="toy_suite:ToyReachEnv",
    expert="toy_suite:ToyReachExpert", simulator="numpy point mass", cameras=("top",), default_cameras=("top",),
    max_episode_steps=60, instruction="move the red dot onto the green one", subgoals=("halfway",),
    assets=("toy_suite:__init__.py",), tags=("toy",)))
'''


def _install_toy_plugin(root: Path) -> Path:
    """``toy_suite`` as an installed ``h2r.suites`` plugin under ``root`` (put it on the path)."""
    (root / "toy_suite").mkdir(parents=True)
    (root / "toy_suite" / "__init__.py").write_text(TOY_SUITE)
    info = root / "toy_suite-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-suite\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[h2r.suites]\ntoy = toy_suite\n")
    return root


def test_a_toy_task_passes_the_registry_wide_tests_with_no_other_edit(tmp_path):
    plugin = _install_toy_plugin(tmp_path / "site")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), str(ROOT)])}
    pytest_cmd = [sys.executable, "-m", "pytest", "tests/envs/test_conformance.py", "tests/envs/test_determinism.py",
                  "-q", "-p", "no:cacheprovider"]

    def run(*args):
        return subprocess.run([*pytest_cmd, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)

    out = run("-k", "ToySuite")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    passed = int(re.search(r"(\d+) passed", out.stdout).group(1))
    # as many tests ran for the toy id as are parametrised for a built-in one
    per_id = len([line for line in run("--collect-only", "-k", "PushT-PushT").stdout.splitlines() if "::" in line])
    assert passed == per_id >= 7, out.stdout[-2000:]


def test_a_declaration_with_a_missing_or_wrong_field_is_refused():
    good = get_spec("h2r/PushT-PushT-v0")
    bad = {
        "env_id must look like": replace(good, env_id="PushT-v0"),
        "suite/task must be": replace(good, env_id="h2r/PushT-PushS-v0"),
        "'subgoals' must not be empty": replace(good, env_id="h2r/PushT-PushS-v0", task="PushS", subgoals=()),
        "'assets' must not be empty": replace(good, env_id="h2r/PushT-PushS-v0", task="PushS", assets=()),
        "default_cameras": replace(good, env_id="h2r/PushT-PushS-v0", task="PushS", default_cameras=("side",)),
        "'module:attribute'": replace(good, env_id="h2r/PushT-PushS-v0", task="PushS", expert="PushTExpert"),
        "already registered": replace(good, instruction="another instruction"),
    }
    for message, spec in bad.items():
        with pytest.raises(ConfigError, match=message):
            register_task(spec)
    assert get_spec("h2r/PushT-PushT-v0") == good, "a refused declaration changes nothing"


def test_a_registered_task_is_made_and_removed():
    import gymnasium as gym

    spec = replace(get_spec("h2r/PushT-PushT-v0"), env_id="h2r/PushT-PushS-v0", task="PushS")
    register_task(spec)
    try:
        assert "h2r/PushT-PushS-v0" in gym.registry and get_spec("h2r/PushT-PushS-v0") is spec
    finally:
        unregister_task("h2r/PushT-PushS-v0")
    assert "h2r/PushT-PushS-v0" not in gym.registry


def test_an_extended_task_runs_only_when_named():
    from h2r_base.errors import UnknownNameError
    from h2r_envs.specs import env_ids, suite_specs

    paper = [s.task for s in suite_specs("cortexbench")]
    assert paper == ["Assembly", "ButtonPress", "Hammer"], "a bare suite is the paper's tasks"
    assert [s.task for s in suite_specs("cortexbench", extended=True)] == [*paper, "BinPicking", "DrawerOpen"]
    assert [s.task for s in suite_specs("cortexbench", ["DrawerOpen", "Hammer"])] == ["DrawerOpen", "Hammer"]
    assert {"h2r/CortexBench-BinPicking-v0", "h2r/CortexBench-DrawerOpen-v0"} <= set(env_ids()), \
        "the registry-wide tests see extended ids"
    assert env_ids("extended") == ["h2r/CortexBench-BinPicking-v0", "h2r/CortexBench-DrawerOpen-v0"]
    with pytest.raises(UnknownNameError, match="DrawerClose"):
        suite_specs("cortexbench", ["DrawerClose"])
