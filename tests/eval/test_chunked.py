"""Diffusion Policy and ACT: the classes doing the work are lerobot's own, they train on cached features,
tokens or (fine-tuning) pixels, save / reload to identical actions, and lazy rollouts match eager ones."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import encoders
from h2r_base.errors import ConfigError
from h2r_eval.pipeline import RunRequest, run
from h2r_eval.policies import get_policy, load_actor
from h2r_eval.policies.act import ACTConfig
from h2r_eval.policies.base import TrainContext
from h2r_eval.policies.dp import DPConfig
from h2r_eval.policies.lerobot_adapter import dp_queued
from h2r_eval.policies.sample_windows import TrainingFrames
from h2r_eval.policies.training import Standardiser
from h2r_eval.presets import PRESETS
from tests.conftest import assert_same_episodes


def train(kind, episodes, seed=0, encoder=None, **settings):
    """Train the registered policy ``kind`` with ``settings`` over its defaults."""
    spec = get_policy(kind)
    return spec.train(episodes, spec.make_config((settings, True)), seed, TrainContext(encoder=encoder, progress=False))


def _episodes(rng, n=3, t=30, d=6):
    out = []
    for _ in range(n):
        feats = rng.normal(size=(t, d)).astype(np.float32)
        out.append({"features": feats, "agent_pos": rng.normal(size=(t, 2)).astype(np.float32),
                    "actions": np.tanh(feats[:, :2]).astype(np.float32)})
    return out


def _token_episodes(rng, n=2, t=24, grid=3, d=8):
    out = []
    for _ in range(n):
        tok = rng.normal(size=(t, grid * grid, d)).astype(np.float32)
        out.append({"tokens": {"top": tok}, "agent_pos": rng.normal(size=(t, 2)).astype(np.float32),
                    "actions": np.tanh(tok[:, 0, :2]).astype(np.float32)})
    return out


def _pixel_episodes(rng, n=2, t=12, size=32):
    out = []
    for _ in range(n):
        px = rng.integers(0, 256, size=(t, size, size, 3), dtype=np.uint8)
        out.append({"pixels": {"top": px}, "agent_pos": rng.normal(size=(t, 2)).astype(np.float32),
                    "actions": np.tanh(rng.normal(size=(t, 2))).astype(np.float32)})
    return out


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_policies_are_lerobots_and_train(kind):
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    cls = DiffusionPolicy if kind == "dp" else ACTPolicy
    actor = train(kind, _episodes(np.random.default_rng(0)), epochs=3, batch_size=16)
    losses = actor.losses
    assert type(actor.policy) is cls
    assert type(actor.policy).select_action is cls.select_action, "select_action must be lerobot's own"
    assert losses[-1] < losses[0]
    actor.reset(3)
    a = actor.act([0, 1, 2], np.zeros((3, 6), np.float32), np.zeros((3, 2), np.float32))
    b = actor.act([0, 2], np.ones((2, 6), np.float32), np.ones((2, 2), np.float32))  # env 1 finished
    assert a.shape == (3, 2) and b.shape == (2, 2) and np.isfinite(b).all()


def test_dp_sees_the_last_two_observations_not_the_latest_twice():
    """lerobot's queues keep each step's input tensors: they must not share the actor's reused buffer."""
    actor = train("dp", _episodes(np.random.default_rng(0)), epochs=1, batch_size=16)
    actor.reset(2)
    feats = [np.full((2, 6), float(t), np.float32) for t in range(3)]
    for t in range(3):
        actor.act([0, 1], feats[t], np.full((2, 2), float(t), np.float32))
    for key, raw in (("observation.environment_state", feats), ("observation.state", [f[:, :2] for f in feats])):
        queue = dp_queued(actor.policy, key)
        norm = actor.norms["features" if key.endswith("environment_state") else "state"]
        assert len(queue) == 2
        np.testing.assert_allclose(queue[0].numpy(), norm(raw[1]), rtol=1e-6)
        np.testing.assert_allclose(queue[1].numpy(), norm(raw[2]), rtol=1e-6)


def test_act_sizes_reach_lerobots_model(tmp_path):
    """The CPU presets' smaller ACT is lerobot's ACT built at those sizes, and reloads at them."""
    actor = train("act", _episodes(np.random.default_rng(1)), epochs=1, batch_size=16, chunk_size=4,
                  dim_model=32, dim_feedforward=48, n_encoder_layers=1, n_vae_encoder_layers=3)
    model = actor.policy.model
    assert len(model.encoder.layers) == 1 and len(model.vae_encoder.layers) == 3
    assert model.encoder.layers[0].linear1.out_features == 48 and model.encoder.layers[0].linear1.in_features == 32
    reloaded = load_actor(actor.save(tmp_path / "small-act"))
    assert len(reloaded.policy.model.vae_encoder.layers) == 3
    # quick trains the small ACT; paper keeps lerobot's sizes
    from lerobot.policies.act.configuration_act import ACTConfig as LerobotACT

    quick = get_policy("act").make_config(*PRESETS["quick"].policy_layers("act"))
    paper = get_policy("act").make_config(*PRESETS["paper"].policy_layers("act"))
    assert (quick.dim_model, quick.dim_feedforward, quick.n_encoder_layers, quick.n_vae_encoder_layers) == (256, 1024, 2, 2)
    assert (paper.dim_model, paper.dim_feedforward, paper.n_encoder_layers, paper.n_vae_encoder_layers) == (
        LerobotACT.dim_model, LerobotACT.dim_feedforward, LerobotACT.n_encoder_layers, LerobotACT.n_vae_encoder_layers)


def test_action_scaling_is_lerobots_per_policy():
    """DP scales actions min-max, ACT mean / std: the modes of lerobot's own configs."""
    from lerobot.policies.act.configuration_act import ACTConfig as LerobotACT
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig

    assert DPConfig.action_normalization == DiffusionConfig.__dataclass_fields__[
        "normalization_mapping"].default_factory()["ACTION"].value.lower()
    assert ACTConfig.action_normalization == LerobotACT.__dataclass_fields__[
        "normalization_mapping"].default_factory()["ACTION"].value.lower()
    x = np.array([[10.0, -0.01], [12.0, 0.03], [11.0, 0.0]], np.float32)
    mm = Standardiser(x, mode="min_max")
    np.testing.assert_allclose(mm(x).min(0), [-1, -1], atol=1e-4)
    np.testing.assert_allclose(mm(x).max(0), [1, 1], atol=1e-4)
    np.testing.assert_allclose(mm.inverse(mm(x)), x, atol=1e-5)
    with pytest.raises(ValueError, match="min_max"):
        Standardiser(x, mode="minmax")


@pytest.mark.parametrize("normalize", [True, False])
def test_dp_acts_in_the_demos_action_units(normalize):
    """Demo actions far outside [-1, 1]: DP's clipped samples reach them only through the scaling."""
    rng = np.random.default_rng(3)
    episodes = _episodes(rng)
    for e in episodes:
        e["actions"] = (11 + e["actions"]).astype(np.float32)   # in [10, 12]
    actor = train("dp", episodes, epochs=2, batch_size=16, normalize_actions=normalize)
    assert ("action" in actor.norms) is normalize
    actor.reset(2)
    a = actor.act([0, 1], rng.normal(size=(2, 6)).astype(np.float32), np.zeros((2, 2), np.float32))
    if normalize:
        assert ((a >= 10 - 1e-3) & (a <= 12 + 1e-3)).all(), a
    else:
        assert (np.abs(a) <= 1 + 1e-6).all(), a


def test_dp_samples_follow_lerobots_windows():
    ep = {"features": np.arange(5, dtype=np.float32)[:, None], "agent_pos": np.zeros((5, 1), np.float32),
          "actions": np.arange(5, dtype=np.float32)[:, None]}
    ident = Standardiser(mean=[0.0], std=[1.0])
    data = TrainingFrames([ep], DPConfig(horizon=4, obs_steps=2, action_steps=2), {"state": ident, "features": ident})
    batch = data.batch(torch.arange(5))
    # frame 0: observations (0, 0) [clamped]; actions from t-1: (-1 pad, 0, 1, 2)
    assert batch["observation.environment_state"][0, :, 0].tolist() == [0.0, 0.0]
    assert batch["observation.environment_state"][3, :, 0].tolist() == [2.0, 3.0]
    assert batch["action"][0, :, 0].tolist() == [0.0, 0.0, 1.0, 2.0]
    assert batch["action_is_pad"][0].tolist() == [True, False, False, False]
    assert batch["action_is_pad"][4].tolist() == [False, False, True, True]


def _same_actions(actor, other, obs_fn, steps=10, n=2):
    """Actions of two actors on the same observation stream, each under the same torch seed."""
    out = []
    for a in (actor, other):
        torch.manual_seed(123)
        a.reset(n)
        out.append(np.stack([a.act(list(range(n)), obs_fn(k), np.full((n, 2), 0.1 * k, np.float32))
                             for k in range(steps)]))
    return out


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_saved_and_reloaded_policy_gives_identical_actions(kind, tmp_path):
    rng = np.random.default_rng(1)
    actor = train(kind, _episodes(rng), epochs=2, batch_size=16)
    path = actor.save(tmp_path / kind)
    assert (path / "config.json").is_file() and (path / "model.safetensors").is_file()
    reloaded = load_actor(path)
    assert type(reloaded.policy) is type(actor.policy)
    feats = rng.normal(size=(10, 2, 6)).astype(np.float32)
    a, b = _same_actions(actor, reloaded, lambda k: feats[k])
    np.testing.assert_array_equal(a, b)
    if kind == "dp":  # DP samples noise: a different seed must give different actions
        torch.manual_seed(7)
        reloaded.reset(2)
        c = reloaded.act([0, 1], feats[0], np.zeros((2, 2), np.float32))
        assert not np.array_equal(c, a[0])


def test_act_on_spatial_tokens_with_temporal_ensembling(tmp_path):
    from lerobot.policies.act.modeling_act import ACTPolicy

    rng = np.random.default_rng(2)
    actor = train("act", _token_episodes(rng), epochs=3, batch_size=16, inputs="tokens", temporal_ensemble=0.01,
                  chunk_size=8, dim_model=64)
    losses = actor.losses
    assert type(actor.policy) is ACTPolicy and actor.reads == "tokens"
    assert actor.policy.config.temporal_ensemble_coeff == 0.01 and actor.policy.config.n_action_steps == 1
    assert actor.policy.model.encoder_img_feat_input_proj.in_channels == 8  # the tokens' width
    assert losses[-1] < losses[0]
    actor.reset(2)
    assert actor.needs_observation()  # ensembling plans a chunk every step
    tokens = rng.normal(size=(6, 2, 9, 8)).astype(np.float32)
    reloaded = load_actor(actor.save(tmp_path / "act-tokens"))
    a, b = _same_actions(actor, reloaded, lambda k: {"top": tokens[k]}, steps=6)
    np.testing.assert_array_equal(a, b)
    # the tokens matter: other tokens give other actions
    c, _ = _same_actions(actor, reloaded, lambda k: {"top": tokens[k] + 1.0}, steps=6)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_finetune_trains_the_encoder_inside_lerobots_policy(kind, tmp_path):
    enc = encoders.make("random-vit-tiny", input_size=32)
    before = {k: v.clone() for k, v in enc.model.state_dict().items()}
    extra = {"dim_model": 64, "chunk_size": 4} if kind == "act" else {}
    actor = train(kind, _pixel_episodes(np.random.default_rng(3)), encoder=enc, epochs=1, batch_size=8,
                  mode="finetune", **extra)
    inner = actor.policy.diffusion.rgb_encoder if kind == "dp" else actor.policy.model.backbone
    after = inner.net.state_dict()
    assert any(not torch.equal(before[k], after[k]) for k in before), "the encoder's weights must train"
    assert all(torch.equal(before[k], v) for k, v in enc.model.state_dict().items()), "the frozen encoder is untouched"
    assert actor.reads == "pixels"
    reloaded = load_actor(actor.save(tmp_path / kind), encoder=enc)
    frames = np.random.default_rng(4).integers(0, 256, size=(4, 2, 32, 32, 3), dtype=np.uint8)
    a, b = _same_actions(actor, reloaded, lambda k: {"top": frames[k]}, steps=4)
    np.testing.assert_array_equal(a, b)


def test_bad_settings_are_one_line_errors():
    with pytest.raises(ConfigError, match="ACT only"):
        DPConfig(inputs="tokens").validate()
    with pytest.raises(ConfigError, match="has no option 'temporal_ensemble'"):
        get_policy("dp").make_config(({"temporal_ensemble": 0.01}, True))
    with pytest.raises(ConfigError, match="temporal ensembling"):
        ACTConfig(temporal_ensemble=-1.0).validate()
    with pytest.raises(ConfigError, match="multiple of ACT's 8 attention heads"):
        ACTConfig(dim_model=100).validate()
    with pytest.raises(ConfigError, match="layer counts must be >= 1"):
        ACTConfig(n_encoder_layers=0).validate()
    with pytest.raises(ConfigError, match="device must be"):
        DPConfig(device="tpu").validate()
    with pytest.raises(ConfigError, match="mode must be one of"):
        ACTConfig(mode="frozenn").validate()
    with pytest.raises(ConfigError, match="policy 'bc' has no option 'mode'"):
        RunRequest(encoder="random-vit-tiny", suite="pusht", policy="bc", preset=PRESETS["smoke"],
                   policy_options={"mode": "finetune"}).validate()
    with pytest.raises(ConfigError, match="reads no pixels"):
        run(RunRequest(encoder="oracle-state", suite="pusht", policy="act", preset=PRESETS["smoke"],
                       policy_options={"inputs": "tokens"}, progress=False))
    with pytest.raises(ConfigError, match="no saved h2r policy"):
        load_actor("/nonexistent/policy")


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_smoke_runs_end_to_end(kind, tmp_path):
    record = run(RunRequest(encoder="random-vit-tiny", suite="pusht", policy=kind, preset=PRESETS["smoke"],
                            results_dir=tmp_path, save_policies=tmp_path / "policies", progress=False))
    episodes = record.data["results"]["h2r/PushT-PushT-v0"]["0"]["episodes"]
    assert len(episodes) == 2 and all(0 <= e["max_coverage"] <= 1 for e in episodes)
    assert record.data["config"]["policy"] == kind
    assert record.data["config"]["policy_settings"]["h2r/PushT-PushT-v0"]["mode"] == "frozen"
    assert record.data["config"]["policy_settings"]["h2r/PushT-PushT-v0"]["epochs"] == 1  # the smoke preset
    saved = tmp_path / "policies" / record.id / "PushT-seed0"
    assert load_actor(saved).card["encoder"]["fingerprint"] == record.data["config"]["encoder_fingerprint"]


@pytest.mark.parametrize("kind", ["dp", "act"])
def test_lazy_rollout_matches_encoding_every_step(kind):
    """Rendering / encoding only when a chunk is planned gives the same episodes, with fewer frames."""
    from h2r_eval.rollout import EvalSettings, evaluate

    enc = encoders.make("random-vit-tiny", input_size=32)
    rng = np.random.default_rng(5)
    eps = [{"features": rng.normal(size=(20, enc.dim)).astype(np.float32),
            "agent_pos": rng.uniform(0, 512, size=(20, 2)).astype(np.float32),
            "actions": rng.uniform(-1, 1, size=(20, 2)).astype(np.float32)} for _ in range(2)]
    extra = {"dim_model": 64, "chunk_size": 5} if kind == "act" else {}
    actor = train(kind, eps, epochs=1, batch_size=16, **extra)
    results = []
    for lazy in (True, False):
        torch.manual_seed(0)
        settings = EvalSettings(cameras=("top",), image_size=32, max_episode_steps=16, n_envs=2, lazy=lazy)
        result = evaluate("h2r/PushT-PushT-v0", enc, actor, [100000, 100001], settings, progress=False)
        results.append((result.episodes, result.frames_encoded))
    assert_same_episodes(results[0][0], results[1][0])
    assert results[1][1] == 2 * 16
    # DP reads the 2 frames ending each 8-step chunk (4 per env), ACT 1 frame per 5-step chunk (4 per env)
    assert results[0][1] == 2 * 4


def test_dp_evaluation_is_the_same_whatever_the_global_torch_seed():
    """torch seeds its global generator at random per process; DP's sampling must not inherit that."""
    from h2r_eval.rollout import EvalSettings, evaluate

    enc = encoders.make("random-vit-tiny", input_size=32)
    rng = np.random.default_rng(6)
    eps = [{"features": rng.normal(size=(20, enc.dim)).astype(np.float32),
            "agent_pos": rng.uniform(0, 512, size=(20, 2)).astype(np.float32),
            "actions": rng.uniform(-1, 1, size=(20, 2)).astype(np.float32)} for _ in range(2)]
    actor = train("dp", eps, epochs=1, batch_size=16)
    settings = EvalSettings(cameras=("top",), image_size=32, max_episode_steps=12, n_envs=2)
    runs = []
    for global_seed in (1, 2):
        torch.manual_seed(global_seed)
        runs.append(evaluate("h2r/PushT-PushT-v0", enc, actor, [100000, 100001], settings, progress=False).episodes)
        after = torch.rand(1)
    assert runs[0] == runs[1]
    torch.manual_seed(2)
    assert torch.equal(after, torch.rand(1)), "the caller's generator is left as it was"


def test_dp_episodes_do_not_depend_on_the_batch():
    """Each episode draws DP's noise from its own generator, seeded by its evaluation seed: 1, 3 or 8
    lockstep envs (each episode beside other episodes, or alone) give the same episodes -- the same
    outcomes, lengths and subgoals; returns and coverage to 1e-4 (torch's CPU kernels block a batch of 1
    and of 8 rows differently, which moves a float by an ulp and a 20-step return by ~1e-6)."""
    from h2r_eval.rollout import EvalSettings, evaluate

    enc = encoders.make("oracle-state")
    rng = np.random.default_rng(7)
    eps = [{"features": rng.uniform(0, 512, size=(24, 5)).astype(np.float32),
            "agent_pos": rng.uniform(0, 512, size=(24, 2)).astype(np.float32),
            "actions": rng.uniform(-1, 1, size=(24, 2)).astype(np.float32)} for _ in range(3)]
    actor = train("dp", eps, epochs=1, batch_size=16)
    seeds = [100000 + i for i in range(8)]
    runs = {}
    for n_envs, workers in ((1, 1), (3, 1), (8, 1), (3, 2)):
        settings = EvalSettings(cameras=("top",), image_size=32, max_episode_steps=20, n_envs=n_envs, workers=workers)
        runs[n_envs, workers] = evaluate("h2r/PushT-PushT-v0", enc, actor, seeds, settings, progress=False).episodes
    for other in ((3, 1), (8, 1), (3, 2)):  # ... and in two env worker processes
        for a, b in zip(runs[1, 1], runs[other], strict=True):
            assert a.keys() == b.keys()
            for k in a:  # outcomes, lengths, subgoals exactly; the floats (return, coverage) to 1e-4
                assert a[k] == (pytest.approx(b[k], rel=1e-4) if isinstance(a[k], float) else b[k]), (k, a, b)
    assert_same_episodes(runs[3, 1], runs[3, 2])  # the same batches in two worker processes: identical
    runs[1] = runs[1, 1]
    assert len({round(e["return"], 9) for e in runs[1]}) > 1  # the episodes differ from one another


def test_a_non_finite_action_is_an_error_naming_the_policy_and_step():
    from h2r_eval.policies.base import Actor
    from h2r_eval.rollout import EvalSettings, NonFiniteActionError, evaluate

    class BrokenAfter3(Actor):
        name = "broken"

        def reset(self, n):
            self.t = 0

        def act(self, slots, obs, agent_pos):
            self.t += 1
            return np.full((len(slots), 2), np.nan if self.t > 3 else 0.0, np.float32)

        def save(self, path):
            raise NotImplementedError

    enc = encoders.make("oracle-state")
    settings = EvalSettings(cameras=("top",), image_size=32, max_episode_steps=12, n_envs=1)
    with pytest.raises(NonFiniteActionError, match=r"policy 'broken' .* at step 3 of the episode with seed 100000"):
        evaluate("h2r/PushT-PushT-v0", enc, BrokenAfter3(), [100000], settings, progress=False)


def test_dp_prediction_and_lr_are_checked_and_reach_lerobot():
    with pytest.raises(ConfigError, match="prediction must be one of epsilon, sample"):
        DPConfig(prediction="velocity").validate()
    for lr in (0.0, 2.0):
        with pytest.raises(ConfigError, match="0 < lr <= 1"):
            DPConfig(lr=lr).validate()
    assert DPConfig(prediction="sample").lerobot_kwargs(8)["prediction_type"] == "sample"
    assert PRESETS["quick"].training["dp"] == {"prediction": "sample", "lr": 1e-3}
    assert "dp" not in PRESETS["paper"].training or "prediction" not in PRESETS["paper"].training["dp"]
