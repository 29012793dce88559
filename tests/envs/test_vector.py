"""Gymnasium's own vector envs work with every id: ``gym.make_vec(..., vectorization_mode="async")`` with
the default start method (fork) and with spawn renders the same frames as single envs, under a timeout
(a GL context carried across a fork used to block the workers forever). A process forked after its
parent drew gets a one-line error instead of a hang."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import h2r_ids, one_per_suite

#: Vector envs first (the parent must not draw before its workers fork), then single envs in the parent.
SCRIPT = r"""
import hashlib, json, sys
import numpy as np, gymnasium as gym, h2r_envs

def digest(obs, i):
    h = hashlib.sha256()
    for cam in sorted(obs["pixels"]):
        h.update(np.ascontiguousarray(obs["pixels"][cam][i] if i is not None else obs["pixels"][cam]).tobytes())
    return h.hexdigest()

def main():
    plan = json.loads(sys.argv[1])   # {start method: [ids]}
    ids = sorted({env_id for chosen in plan.values() for env_id in chosen})
    seed, steps, found = 3, 2, {env_id: {"vector": {}} for env_id in ids}
    for context, chosen in plan.items():
        kwargs = {} if context == "default" else {"context": context}
        for env_id in chosen:
            print("vector", context, env_id, file=sys.stderr, flush=True)
            vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="async", vector_kwargs=kwargs, image_size=32)
            rng = np.random.default_rng(0)
            actions = [rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32) for _ in range(steps)]
            obs, _ = vec.reset(seed=seed)
            frames = [[digest(obs, i)] for i in range(2)]
            for a in actions:
                obs, *_ = vec.step(a)
                for i in range(2):
                    frames[i].append(digest(obs, i))
            vec.close()
            found[env_id]["vector"][context] = frames
            found[env_id]["actions"] = [a.tolist() for a in actions]
    for env_id in ids:
        print("single", env_id, file=sys.stderr, flush=True)
        single = []
        for i in range(2):
            env = gym.make(env_id, image_size=32)
            obs, _ = env.reset(seed=seed + i)
            frames = [digest(obs, None)]
            for a in found[env_id]["actions"]:
                obs, *_ = env.step(np.asarray(a[i], dtype=np.float32))
                frames.append(digest(obs, None))
            env.close()
            single.append(frames)
        found[env_id]["single"] = single
    print(json.dumps(found))

if __name__ == "__main__":
    main()
"""


@pytest.mark.parametrize("which", ["one_per_suite", pytest.param("every_id", marks=pytest.mark.slow)])
def test_make_vec_async_matches_single_envs(which, tmp_path):
    """The first id of each suite with the default start method (fork) and the first id with spawn
    (``slow``: every id with both), in one process: the single envs' frames are rendered once for both
    (the parent draws only after every vector env is closed). Spawn re-imports everything in each
    worker (~10 s here), and the GL state a fork carries is what differs between ids."""
    script = tmp_path / "vector_check.py"   # spawn re-imports the main module from a file
    script.write_text(SCRIPT)
    ids = h2r_ids()
    plan = {"default": ids, "spawn": ids} if which == "every_id" else {"default": one_per_suite(ids), "spawn": ids[:1]}
    ids = sorted(set(plan["default"]) | set(plan["spawn"]))
    try:
        out = subprocess.run([sys.executable, str(script), json.dumps(plan)], capture_output=True, text=True,
                             timeout=1200)
    except subprocess.TimeoutExpired as e:
        started = (e.stderr or b"").decode(errors="replace").strip().splitlines()
        pytest.fail(f"make_vec async did not finish in 1200 s; last started: {started[-1:]}")
    assert out.returncode == 0, out.stderr[-3000:]
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert sorted(found) == ids
    for env_id, runs in found.items():
        assert sorted(runs["vector"]) == sorted(c for c, chosen in plan.items() if env_id in chosen)
        for context, frames in runs["vector"].items():
            assert frames == runs["single"], f"{env_id}: vector-env frames ({context}) differ from single envs'"
            assert frames[0] != frames[1], f"{env_id}: the two workers got the same seed ({context})"


FORK_SCRIPT = r"""
import multiprocessing as mp, sys
import gymnasium as gym, h2r_envs
from h2r_envs.rendering import GLForkError

def child(q):
    env = gym.make("h2r/CortexBench-ButtonPress-v0", image_size=32)
    try:
        env.reset(seed=0)
        q.put("drew")
    except GLForkError as e:
        q.put("error: " + str(e))

env = gym.make("h2r/CortexBench-ButtonPress-v0", image_size=32)
env.reset(seed=0)   # the parent draws: EGL is now initialised here
ctx = mp.get_context("fork")
q = ctx.Queue()
p = ctx.Process(target=child, args=(q,))
p.start()
p.join(60)
print("hung" if p.is_alive() else q.get())
if p.is_alive():
    p.kill()
"""


def test_drawing_after_a_fork_from_a_drawing_parent_is_a_clear_error():
    out = subprocess.run([sys.executable, "-c", FORK_SCRIPT], capture_output=True, text=True, timeout=120)
    line = out.stdout.strip().splitlines()[-1]
    assert line.startswith("error: ") and "'spawn'" in line and "\n" not in line, out.stdout + out.stderr[-2000:]
