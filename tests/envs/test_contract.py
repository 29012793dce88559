"""The observation / action / info contract, options and errors of the CortexBench envs."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from h2r_base.errors import ConfigError, InvalidActionError, UnknownNameError
from h2r_envs import experts

ASSEMBLY = "h2r/CortexBench-Assembly-v0"


@pytest.fixture
def env():
    e = gym.make(ASSEMBLY, cameras=("corner2", "gripperPOV"), image_size=96)
    yield e
    e.close()


def test_observation_layout(env):
    obs, info = env.reset(seed=0)
    assert set(obs) == {"pixels", "agent_pos"}
    for cam in ("corner2", "gripperPOV"):
        img = obs["pixels"][cam]
        assert img.dtype == np.uint8 and img.shape == (96, 96, 3)
    assert obs["agent_pos"].dtype == np.float32 and obs["agent_pos"].shape == (4,)
    assert env.observation_space.contains(obs)
    assert set(info) >= {"is_success", "subgoals", "task", "physics_warnings"}
    assert info["is_success"] is False and info["physics_warnings"] == 0
    assert all(isinstance(v, bool) for v in info["subgoals"].values())
    assert info["task"] == "put the ring onto the peg"


def test_the_usage_in_the_readme():
    env = gym.make("h2r/CortexBench-Assembly-v0", cameras=("corner2",), image_size=224)
    obs, _info = env.reset(seed=0)
    assert obs["pixels"]["corner2"].shape == (224, 224, 3)
    env.close()


def test_corner_camera_is_upright(env):
    # The floor is below the table: in an upright corner view, the bottom rows are the bright floor
    # and table legs, the top rows the dark background. MetaWorld's raw image has it reversed.
    obs, _ = env.reset(seed=0)
    img = obs["pixels"]["corner2"].astype(float)
    raw = env.unwrapped._cameras.renderer
    raw.update_scene(env.unwrapped.metaworld_env.data, camera="corner2")
    raw_img = raw.render().astype(float)
    np.testing.assert_array_equal(img, raw_img[::-1, ::-1])
    assert img[-20:].mean() > img[:20].mean()


def test_first_observation_shows_the_placed_objects():
    # MetaWorld's own reset returns the object positions of the previous episode; ours must not.
    env = gym.make("h2r/CortexBench-Hammer-v0", obs_mode="state")
    s0, _ = env.reset(seed=0)
    s1, _ = env.reset(seed=1)
    assert np.linalg.norm(s0[4:7] - s1[4:7]) > 0.02, "object position must follow the seed from the first step"
    after, *_ = env.step(np.zeros(4, np.float32))
    assert np.linalg.norm(after[4:7] - s1[4:7]) < 0.01, "the first observation is the placed scene"
    env.close()


def test_action_errors(env):
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match="non-finite"):
        env.step(np.array([0, np.nan, 0, 0], np.float32))
    with pytest.raises(InvalidActionError, match="non-finite"):
        env.step(np.array([np.inf, 0, 0, 0], np.float32))
    with pytest.raises(InvalidActionError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(InvalidActionError, match="real numbers"):
        env.step(np.zeros(4, complex))


def test_an_env_nobody_closed_exits_quietly():
    # The README's snippet (make, reset, no close) printed two EGLError tracebacks at exit.
    code = ("import gymnasium as gym, h2r_envs; e = gym.make('h2r/CortexBench-Assembly-v0', image_size=32); "
            "e.reset(seed=0); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "MUJOCO_GL": "egl"})
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
    assert "Traceback" not in out.stderr and "Exception ignored" not in out.stderr, out.stderr[-2000:]


def test_option_errors_name_the_valid_choices():
    with pytest.raises(UnknownNameError, match="did you mean 'corner2'"):
        gym.make(ASSEMBLY, cameras=("corner22",))
    with pytest.raises(UnknownNameError, match="disturbed"):
        gym.make(ASSEMBLY, lighting="dark")
    with pytest.raises(UnknownNameError, match="None .not a name.*disturbed"):
        gym.make(ASSEMBLY, lighting=None)
    with pytest.raises(UnknownNameError, match="state"):
        gym.make(ASSEMBLY, obs_mode="rgb")
    with pytest.raises(ConfigError):
        gym.make(ASSEMBLY, image_size=8)


def test_lighting_modes():
    frames, states = {}, {}
    for mode in ("default", "disturbed", "randomized"):
        e = gym.make(ASSEMBLY, image_size=64, lighting=mode)
        obs, _ = e.reset(seed=3)
        frames[mode], states[mode] = obs["pixels"]["corner2"].astype(int), e.unwrapped.privileged_state()
        if mode == "randomized":
            other, _ = e.reset(seed=4)
            again, _ = e.reset(seed=3)
            assert not np.array_equal(other["pixels"]["corner2"], again["pixels"]["corner2"])
            np.testing.assert_array_equal(again["pixels"]["corner2"], frames[mode])
        e.close()
    assert frames["disturbed"].mean() < frames["default"].mean(), "disturbed lighting is dimmer"
    assert not np.array_equal(frames["randomized"], frames["default"])
    # Lighting never changes the task: same seed, same placements.
    np.testing.assert_array_equal(states["default"], states["disturbed"])
    np.testing.assert_array_equal(states["default"], states["randomized"])


def test_state_mode_and_seeding():
    e = gym.make(ASSEMBLY, obs_mode="state")
    a, _ = e.reset(seed=5)
    b, _ = e.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.float32 and a.shape == (39,)
    np.testing.assert_array_equal(a[36:39], e.unwrapped.metaworld_env._target_pos.astype(np.float32))
    e.close()


def test_unknown_expert():
    with pytest.raises(UnknownNameError, match="CortexBench-Hammer-v0"):
        experts.make("h2r/CortexBench-Hamer-v0")


def test_frames_stay_valid_after_another_env_is_closed():
    # Closing an env frees its EGL context; the renderers of the others must keep drawing real frames.
    a = gym.make(ASSEMBLY, image_size=48)
    b = gym.make("h2r/CortexBench-Hammer-v0", image_size=48)
    a.reset(seed=0)
    b.reset(seed=0)
    a.close()
    obs, _ = b.reset(seed=1)
    c = gym.make(ASSEMBLY, image_size=48)
    obs_c, _ = c.reset(seed=0)
    assert obs["pixels"]["corner2"].mean() > 20 and obs_c["pixels"]["corner2"].mean() > 20
    b.close()
    c.close()
