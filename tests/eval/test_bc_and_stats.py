"""BC (FLARE fusion, training, step-by-step actor) and the PushT score in the run summary."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from h2r_eval.policies.bc import BCActor, BCConfig, flare_fuse, policy_inputs, train_bc


def test_flare_fuse_values():
    e = np.array([[1.0], [3.0], [6.0]])
    out = flare_fuse(e, 3)
    # t=0: history [1,1,1] -> deltas 0,0 then 1; t=2: [1,3,6] -> 2,3 then 6
    np.testing.assert_array_equal(out, [[0, 0, 1], [0, 2, 3], [2, 3, 6]])


def test_bc_fits_a_linear_map_and_actor_matches_training_inputs():
    rng = np.random.default_rng(0)
    w = rng.normal(size=(5 * 3 + 2, 2)).astype(np.float32)
    episodes = []
    for _ in range(4):
        feats = rng.normal(size=(60, 5)).astype(np.float32)
        pos = rng.normal(size=(60, 2)).astype(np.float32)
        episodes.append({"features": feats, "agent_pos": pos, "actions": np.tanh(policy_inputs(feats, pos, 3) @ w / 4)})
    config = BCConfig(epochs=60, batch_size=32)
    policy, losses = train_bc(episodes, config, seed=0, progress=False)
    assert losses[-1] < 0.2 * losses[0]
    _again, losses2 = train_bc(episodes, BCConfig(epochs=60, batch_size=32), seed=0, progress=False)
    assert losses2 == losses, "same seed, same training"
    actor = BCActor(policy, config)
    actor.reset(1)
    ep = episodes[0]
    import torch

    with torch.inference_mode():
        batch = policy(torch.from_numpy(policy_inputs(ep["features"], ep["agent_pos"], 3))).numpy()
    step = [actor.act([0], ep["features"][t : t + 1], ep["agent_pos"][t : t + 1])[0] for t in range(10)]
    np.testing.assert_allclose(np.stack(step), batch[:10], rtol=1e-5, atol=1e-6)


def test_normalized_actions_fit_a_small_dimension_and_survive_save_and_load(tmp_path):
    from h2r_eval.policies.bc import SPEC

    rng = np.random.default_rng(1)
    episodes = []
    for _ in range(4):
        feats = rng.normal(size=(80, 3)).astype(np.float32)
        pos = np.zeros((80, 1), np.float32)
        # dimension 1 spreads 0.02 around 0.3: unscaled MSE barely sees it
        actions = np.stack([0.6 * np.tanh(feats[:, 0]), 0.3 + 0.02 * np.tanh(feats[:, 1])], axis=1).astype(np.float32)
        episodes.append({"features": feats, "agent_pos": pos, "actions": actions})
    x = policy_inputs(episodes[0]["features"], episodes[0]["agent_pos"], 1)
    target = episodes[0]["actions"]

    def small_dim_error(normalize: bool):
        config = BCConfig(epochs=80, batch_size=32, history_window=1, normalize_actions=normalize)
        policy, _ = train_bc(episodes, config, seed=0, progress=False)
        with torch.inference_mode():
            out = policy(torch.from_numpy(x)).numpy()
        return np.abs(out[:, 1] - target[:, 1]).mean(), policy, config

    plain, _, _ = small_dim_error(False)
    scaled, policy, config = small_dim_error(True)
    assert scaled < 0.5 * plain, (scaled, plain)
    np.testing.assert_allclose(policy.action_mean.numpy(), np.concatenate([e["actions"] for e in episodes]).mean(0),
                               rtol=1e-5, atol=1e-6)
    actor = BCActor(policy, config, card={"encoder": None, "cameras": []})
    path = actor.save(tmp_path / "bc")
    import json

    from h2r_eval.policies.base import CARD_FILE

    loaded = SPEC.load(tmp_path / "bc", json.loads((tmp_path / "bc" / CARD_FILE).read_text()), None)
    loaded.reset(1)
    again = loaded.act([0], episodes[0]["features"][:1], episodes[0]["agent_pos"][:1])
    actor.reset(1)
    np.testing.assert_array_equal(again, actor.act([0], episodes[0]["features"][:1], episodes[0]["agent_pos"][:1]))
    assert path.exists()


def test_pusht_score_is_the_mean_of_max_coverage():
    from h2r_eval.report import markdown_table, metric_means

    run = {"run_id": "e-pusht", "config": {"encoder": "e", "policy": "bc", "preset": "smoke", "train_seeds": [0],
                                          "tasks": ["h2r/PushT-PushT-v0"]},
           "results": {"h2r/PushT-PushT-v0": {"0": {"episodes": [
               {"success": True, "max_coverage": 0.97}, {"success": False, "max_coverage": 0.41}]}}}}
    assert metric_means(run, "h2r/PushT-PushT-v0") == {"score": pytest.approx(0.69)}
    assert "50.0 [9.5, 90.5]; score 0.690" in markdown_table([run])


def test_gradient_steps_counts_the_steps_run_epochs_takes():
    from h2r_eval.policies.training import gradient_steps, run_epochs

    for n, batch, min_batch in [(100, 32, 2), (97, 32, 2), (64, 32, 1), (5, 32, 2), (1, 32, 2)]:
        calls = []
        run_epochs(n, lambda idx, calls=calls: calls.append(len(idx)) or 0.0, epochs=3, batch_size=batch,
                   generator=torch.Generator().manual_seed(0), progress=False, min_batch=min_batch)
        assert len(calls) == gradient_steps(n, epochs=3, batch_size=batch, min_batch=min_batch)
    assert gradient_steps(100, epochs=3, batch_size=32, min_batch=2) == 12
    assert gradient_steps(97, epochs=3, batch_size=32, min_batch=2) == 9, "a trailing batch of 1 is skipped"
