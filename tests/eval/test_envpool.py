"""Evaluation envs spread over worker processes: the same episodes as in-process, clear failures."""

from __future__ import annotations

import numpy as np
import pytest

import encoders
from h2r_eval.envpool import EnvWorkerError, WorkerEnvs, env_group
from h2r_eval.policies.base import Actor
from h2r_eval.rollout import EvalSettings, evaluate
from tests.conftest import assert_same_episodes


class FeatureLinear(Actor):
    """Actions from the encoder's features of the rendered frame: they depend on every pixel."""

    reads = "features"
    name = "linear"

    def __init__(self, dim: int, action_dim: int):
        self.w = np.random.default_rng(0).normal(size=(dim, action_dim)).astype(np.float32)

    def reset(self, n):
        pass

    def act(self, slots, x, agent_pos):
        return np.tanh(x @ self.w)

    def save(self, path):
        raise NotImplementedError


@pytest.mark.parametrize("env_id,camera,action_dim,steps", [
    ("h2r/CortexBench-ButtonPress-v0", "corner2", 4, 12), ("h2r/PushT-PushT-v0", "top", 2, 20),
    ("h2r/RLBench-CloseBox-v0", "front", 7, 1),  # keyframe mode: one step drives the arm for many control steps
])
def test_two_workers_give_the_episodes_of_one_process(env_id, camera, action_dim, steps):
    enc = encoders.make("random-vit-tiny", input_size=32)
    seeds = [100000, 100001, 100002]
    out = []
    for workers in (1, 2):
        settings = EvalSettings(cameras=(camera,), image_size=32, max_episode_steps=steps, n_envs=3, workers=workers)
        result = evaluate(env_id, enc, FeatureLinear(enc.dim, action_dim), seeds, settings, progress=False)
        out.append((result.episodes, result.frames_encoded))
    assert_same_episodes(out[0][0], out[1][0])
    assert out[0][1] == out[1][1]
    assert out[0][1] == 3 * steps and [e["length"] for e in out[0][0]] == [steps] * 3


def test_a_worker_that_cannot_make_its_env_is_one_error():
    with pytest.raises(EnvWorkerError, match="making h2r/PushT-PushT-v0: .*lighting"):
        env_group("h2r/PushT-PushT-v0", {"lighting": "moonlight"}, 2, workers=2)


def test_a_dead_worker_is_an_error_naming_it():
    group = WorkerEnvs("h2r/PushT-PushT-v0", {"obs_mode": "state"}, 2, workers=2)
    try:
        group.call("reset", [0, 1], [(1,), (2,)])
        assert len(group.call("agent_pos", [0, 1])) == 2
        group.procs[1].kill()
        group.procs[1].join()
        with pytest.raises(EnvWorkerError, match="env worker 1 died"):
            group.call("agent_pos", [0, 1])
    finally:
        group.close()


def test_a_hung_worker_times_out_and_is_killed():
    import os
    import signal

    group = WorkerEnvs("h2r/PushT-PushT-v0", {"obs_mode": "state"}, 2, workers=2)
    group.timeout = 2.0  # after the start: spawning two workers may take longer than 2 s on a loaded machine
    try:
        group.call("reset", [0, 1], [(1,), (2,)])
        os.kill(group.procs[0].pid, signal.SIGSTOP)  # alive but never answers
        with pytest.raises(EnvWorkerError, match="env worker 0 did not answer within 2 s"):
            group.call("agent_pos", [0, 1])
        group.procs[0].join(timeout=5)
        assert not group.procs[0].is_alive()
    finally:
        group.close()


def test_a_worker_killed_mid_episode_is_restarted_and_its_wave_rerun_once(monkeypatch):
    enc = encoders.make("random-vit-tiny", input_size=32)
    settings = {"cameras": ("top",), "image_size": 32, "max_episode_steps": 10, "n_envs": 2}
    seeds = [100000, 100001, 100002]
    plain = evaluate("h2r/PushT-PushT-v0", enc, FeatureLinear(enc.dim, 2), seeds, EvalSettings(**settings),
                     progress=False).episodes
    call, steps = WorkerEnvs.call, []

    def killing_call(self, method, slots, args=None):
        if method == "step":
            steps.append(1)
            if len(steps) == 4:  # the first wave's 4th step: worker 1 dies mid-episode
                self.procs[1].kill()
                self.procs[1].join()
        return call(self, method, slots, args)

    monkeypatch.setattr(WorkerEnvs, "call", killing_call)
    saved = []
    result = evaluate("h2r/PushT-PushT-v0", enc, FeatureLinear(enc.dim, 2), seeds, EvalSettings(**settings, workers=2),
                      progress=False, on_episode=saved.append)
    assert [e.pop("retried", None) is not None for e in result.episodes] == [True, True, False]
    assert_same_episodes(result.episodes, plain)  # the rerun wave gives the episodes of an uninterrupted run
    assert sorted(e["seed"] for e in saved) == seeds, "every episode saved exactly once"

    steps.clear()

    def always_killing(self, method, slots, args=None):
        if method == "step":
            self.procs[0].kill()
            self.procs[0].join()
        return call(self, method, slots, args)

    monkeypatch.setattr(WorkerEnvs, "call", always_killing)
    with pytest.raises(EnvWorkerError, match="env worker 0 died"):
        evaluate("h2r/PushT-PushT-v0", enc, FeatureLinear(enc.dim, 2), seeds[:1], EvalSettings(**settings, workers=2),
                 progress=False)
