"""Diffusion Policy and ACT on frozen features: the classes doing the work are lerobot's own, they
train on cached features, and lockstep rollouts keep lerobot's batched queues consistent."""

from __future__ import annotations

import numpy as np
import pytest

from h2r_eval.pipeline import RunRequest, run
from h2r_eval.policies.chunked import ChunkedConfig, Standardiser, _samples, train_chunked
from h2r_eval.presets import PRESETS


def _episodes(rng, n=3, t=30, d=6):
    out = []
    for _ in range(n):
        feats = rng.normal(size=(t, d)).astype(np.float32)
        out.append({"features": feats, "agent_pos": rng.normal(size=(t, 2)).astype(np.float32),
                    "actions": np.tanh(feats[:, :2]).astype(np.float32)})
    return out


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_policies_are_lerobots_and_train(kind):
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    cls = DiffusionPolicy if kind == "dp" else ACTPolicy
    actor, losses = train_chunked(_episodes(np.random.default_rng(0)), ChunkedConfig(kind, epochs=3, batch_size=16),
                                  seed=0, progress=False)
    assert type(actor.policy) is cls
    assert type(actor.policy).select_action is cls.select_action, "select_action must be lerobot's own"
    assert losses[-1] < losses[0]
    actor.reset(3)
    a = actor.act([0, 1, 2], np.zeros((3, 6), np.float32), np.zeros((3, 2), np.float32))
    b = actor.act([0, 2], np.ones((2, 6), np.float32), np.ones((2, 2), np.float32))  # env 1 finished
    assert a.shape == (3, 2) and b.shape == (2, 2) and np.isfinite(b).all()


def test_dp_samples_follow_lerobots_windows():
    ep = {"features": np.arange(5, dtype=np.float32)[:, None], "agent_pos": np.zeros((5, 1), np.float32),
          "actions": np.arange(5, dtype=np.float32)[:, None]}
    ident = Standardiser(np.array([[0.0], [1.0]]))
    ident.mean[:], ident.std[:] = 0.0, 1.0
    data = _samples([ep], ChunkedConfig("dp", dp_horizon=4, dp_obs_steps=2), ident, ident)
    # frame 0: observations (0, 0) [clamped]; actions from t-1: (-1 pad, 0, 1, 2)
    assert data["observation.environment_state"][0, :, 0].tolist() == [0.0, 0.0]
    assert data["action"][0, :, 0].tolist() == [0.0, 0.0, 1.0, 2.0]
    assert data["action_is_pad"][0].tolist() == [True, False, False, False]
    assert data["action_is_pad"][4].tolist() == [False, False, True, True]


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_smoke_runs_end_to_end(kind, tmp_path):
    record = run(RunRequest(encoder="random-vit-tiny", suite="pusht", policy=kind, preset=PRESETS["smoke"],
                            results_dir=tmp_path, progress=False))
    episodes = record.data["results"]["h2r/PushT-PushT-v0"]["0"]["episodes"]
    assert len(episodes) == 2 and all(0 <= e["max_coverage"] <= 1 for e in episodes)
    assert record.data["config"]["policy"] == kind
