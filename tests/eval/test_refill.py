"""A finished env takes the next evaluation seed at once when the actor can start one episode while
the others go on; otherwise the batch waits for its slowest episode. DP's restarted slot starts with
lerobot's fresh-episode history."""

from __future__ import annotations

import numpy as np

from h2r_eval.policies.base import Actor
from h2r_eval.policies.lerobot_adapter import dp_queued
from h2r_eval.rollout import EvalSettings, Observer, RolloutTimings, _run_wave
from tests.eval.test_chunked import _episodes, train

LENGTH = {0: 3, 1: 7, 2: 2, 3: 4, 4: 1, 5: 5}
"""Episode length of each seed in the group below."""


class Countdown:
    """An env group whose episode with seed ``s`` is truncated after ``LENGTH[s]`` steps."""

    def __init__(self):
        self.seed, self.t, self.resets = {}, {}, []

    def call(self, method, slots, args=None):
        if method == "reset":
            for slot, (seed,) in zip(slots, args):
                self.seed[slot], self.t[slot] = seed, 0
                self.resets.append((slot, seed))
            return [None] * len(slots)
        if method == "agent_pos":
            return [np.zeros(2, np.float32) for _ in slots]
        if method == "step":
            out = []
            for slot in slots:
                self.t[slot] += 1
                done = self.t[slot] >= LENGTH[self.seed[slot]]
                out.append((0.0, False, done, {"is_success": False, "subgoals": {}, "physics_warnings": 0}))
            return out
        raise AssertionError(method)


class Recorder(Actor):
    """Zero actions; records the slots of every step; ``restarts``: whether it can restart slots."""

    reads = "features"

    def __init__(self, restarts: bool):
        self.restarts, self.calls, self.resets = restarts, [], []

    def reset(self, n):
        self.resets.append(n)

    def can_restart(self):
        return self.restarts

    def restart(self, slots):
        self.calls.append(("restart", list(slots)))

    def act(self, slots, obs, agent_pos):
        self.calls.append(("act", list(slots)))
        return np.zeros((len(slots), 2), np.float32)

    def save(self, path):
        raise NotImplementedError


class NoPixels:
    needs_pixels = False


def _run(restarts: bool):
    envs, actor, done = Countdown(), Recorder(restarts), []
    settings = EvalSettings(cameras=(), image_size=8, lazy=True)
    timings = RolloutTimings()
    observer = Observer(NoPixels(), "features", (), timings)
    observer.observe = lambda envs, slots: np.zeros((len(slots), 1), np.float32)
    _run_wave(envs, list(LENGTH), 2, actor, observer, settings, (), timings, lambda r: done.append(r), started := [])
    return envs, actor, done, started


def test_a_finished_slot_takes_the_next_seed_at_once():
    envs, actor, done, started = _run(restarts=True)
    # slot 0: seed 0 (steps 1-3), 2 (4-5), 3 (6-9); slot 1: seed 1 (1-7), 4 (8), 5 (9-13)
    assert envs.resets == [(0, 0), (1, 1), (0, 2), (0, 3), (1, 4), (1, 5)]
    assert actor.resets == [2]  # one batch
    assert [(r["seed"], r["length"]) for r in done] == [(0, 3), (2, 2), (1, 7), (4, 1), (3, 4), (5, 5)]
    assert started == [0, 1, 2, 3, 4, 5]
    assert len([c for c in actor.calls if c[0] == "act"]) == 13  # against 7 + 4 + 5 in whole batches
    assert actor.calls[3] == ("restart", [0]) and actor.calls[-2] == ("act", [1])


def test_an_actor_that_cannot_restart_runs_whole_batches():
    envs, actor, done, _ = _run(restarts=False)
    assert envs.resets == [(0, 0), (1, 1), (0, 2), (1, 3), (0, 4), (1, 5)]
    assert actor.resets == [2, 2, 2]
    assert len([c for c in actor.calls if c[0] == "act"]) == 7 + 4 + 5
    assert not [c for c in actor.calls if c[0] == "restart"]
    assert sorted(r["seed"] for r in done) == list(LENGTH)


def test_dp_restarted_slot_starts_with_its_first_observation_as_history():
    actor = train("dp", _episodes(np.random.default_rng(0)), epochs=1, batch_size=16)
    actor.reset(2)
    step = 0
    while True:  # run to the end of the first chunk (8 steps): the next step plans one
        actor.act([0, 1], np.full((2, 6), float(step), np.float32), np.zeros((2, 2), np.float32))
        step += 1
        if actor.can_restart():
            break
    assert step == 8
    actor.restart([1])
    new = np.array([[float(step)] * 6, [-5.0] * 6], np.float32)
    actor.act([0, 1], new, np.zeros((2, 2), np.float32))
    queue = [e.numpy() for e in dp_queued(actor.policy, "observation.environment_state")]
    norm = actor.norms["features"]
    np.testing.assert_allclose(queue[0][1], norm(new)[1], rtol=1e-6)  # slot 1: its first observation twice
    np.testing.assert_allclose(queue[1][1], norm(new)[1], rtol=1e-6)
    np.testing.assert_allclose(queue[0][0], norm(np.full((1, 6), step - 1.0, np.float32))[0], rtol=1e-6)  # slot 0 goes on
    assert not actor.can_restart()  # the new chunk is queued
