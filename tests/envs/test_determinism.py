"""Same seed + same actions in two separate processes -> identical pixel observations."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import h2r_ids

SCRIPT = r"""
import hashlib, sys
import numpy as np, gymnasium as gym, h2r_envs
env_id, seed = sys.argv[1], int(sys.argv[2])
env = gym.make(env_id, image_size=64)
obs, _ = env.reset(seed=seed)
rng = np.random.default_rng(1234)   # the action sequence is the same for every seed
h = hashlib.sha256()
for _ in range(50):
    for cam in sorted(obs["pixels"]):
        h.update(obs["pixels"][cam].tobytes())
    h.update(obs["agent_pos"].tobytes())
    obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
env.close()
print(h.hexdigest())
"""


def _digest(env_id: str, seed: int) -> str:
    out = subprocess.run([sys.executable, "-c", SCRIPT, env_id, str(seed)], capture_output=True, text=True, check=True)
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("env_id", h2r_ids())
def test_two_processes_same_pixels(env_id):
    first, second = _digest(env_id, 7), _digest(env_id, 7)
    assert first == second
    assert _digest(env_id, 8) != first, "a different seed must give a different episode"
