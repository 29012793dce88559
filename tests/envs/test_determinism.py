"""Same seed + same actions in two separate processes -> identical pixel observations."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import h2r_ids, per_suite_params

SCRIPT = r"""
import hashlib, json, sys
import numpy as np, gymnasium as gym, h2r_envs
env_id, seed, options, steps = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3]), int(sys.argv[4])
env = gym.make(env_id, image_size=64, **options)
obs, _ = env.reset(seed=seed)
rng = np.random.default_rng(1234)   # the action sequence is the same for every seed
h = hashlib.sha256()
for _ in range(steps):
    for cam in sorted(obs["pixels"]):
        h.update(obs["pixels"][cam].tobytes())
    h.update(obs["agent_pos"].tobytes())
    obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
env.close()
print(h.hexdigest())
"""


def _digests(env_id: str, seeds: list[int], options: dict) -> list[str]:
    """The digest of each seed's episode, each in its own process (run side by side)."""
    # a keyframe action runs up to 100 control steps: 8 of them are as much simulation as 50 steps elsewhere
    steps = 8 if "/RLBench-" in env_id and options.get("action_mode", "keyframe") == "keyframe" else 50
    procs = [subprocess.Popen([sys.executable, "-c", SCRIPT, env_id, str(seed), json.dumps(options), str(steps)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for seed in seeds]
    out = []
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr[-2000:]
        out.append(stdout.strip().splitlines()[-1])
    return out


#: Every id with its defaults, plus the other action mode of the suites that have two.
CASES = [(i, {}) for i in h2r_ids()] + [(i, {"action_mode": "delta"}) for i in h2r_ids() if "/RLBench-" in i]


#: The first id of each suite (and of each action mode) in the default run; every id in ``slow``.
@pytest.mark.parametrize(("env_id", "options"), per_suite_params(
    CASES, [i + "".join(f"-{v}" for v in o.values()) for i, o in CASES], env_id_of=lambda c: c[0],
    variant_of=lambda c: json.dumps(c[1])))
def test_two_processes_same_pixels(env_id, options):
    first, second, other = _digests(env_id, [7, 7, 8], options)
    assert first == second
    assert other != first, "a different seed must give a different episode"
