"""Diffusion Policy and ACT from lerobot 0.4.4, trained on frozen features (the default *frozen* mode).

The frozen encoder's features enter lerobot's own ``DiffusionPolicy`` / ``ACTPolicy`` as the
``observation.environment_state`` input (and proprioception as ``observation.state``), so no image
backbone is built and training touches no pixels. DP conditions on ``n_obs_steps = 2`` and predicts
``horizon = 16`` actions of which it executes ``n_action_steps = 8``; ACT predicts chunks of 20.
Features and proprioception are standardised with the demo statistics; actions are already in
``[-1, 1]`` (the env contract), which is DP's sample range, so they are used as they are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

POLICY_KINDS = ("dp", "act")


@dataclass(frozen=True)
class ChunkedConfig:
    """Training settings of DP / ACT on frozen features."""

    kind: str
    """``dp`` or ``act``."""
    epochs: int = 20
    """Passes over the demo frames."""
    batch_size: int = 64
    """Samples per gradient step."""
    dp_horizon: int = 16
    """DP: predicted actions per sample."""
    dp_obs_steps: int = 2
    """DP: observation history."""
    dp_action_steps: int = 8
    """DP: actions executed per prediction."""
    act_chunk: int = 20
    """ACT: chunk size (all executed)."""


def build_policy(cfg: ChunkedConfig, feat_dim: int, state_dim: int, action_dim: int):
    """lerobot's policy for frozen features of width ``feat_dim`` (no image backbone, no download)."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    inputs = {"observation.state": PolicyFeature(FeatureType.STATE, (state_dim,)),
              "observation.environment_state": PolicyFeature(FeatureType.ENV, (feat_dim,))}
    outputs = {"action": PolicyFeature(FeatureType.ACTION, (action_dim,))}
    if cfg.kind == "dp":
        from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
        from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

        conf = DiffusionConfig(input_features=inputs, output_features=outputs, n_obs_steps=cfg.dp_obs_steps,
                               horizon=cfg.dp_horizon, n_action_steps=cfg.dp_action_steps, down_dims=(64, 128, 256),
                               noise_scheduler_type="DDIM", num_inference_steps=10, device="cpu",
                               pretrained_backbone_weights=None)
        return DiffusionPolicy(conf)
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy

    conf = ACTConfig(input_features=inputs, output_features=outputs, chunk_size=cfg.act_chunk,
                     n_action_steps=cfg.act_chunk, device="cpu", pretrained_backbone_weights=None)
    return ACTPolicy(conf)


class Standardiser:
    """Per-dimension mean / std of the demo inputs."""

    def __init__(self, x: np.ndarray):
        self.mean = x.mean(0).astype(np.float32)
        self.std = (x.std(0) + 1e-6).astype(np.float32)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)


def _samples(episodes, cfg: ChunkedConfig, feat_norm, state_norm):
    """Stacked training tensors: obs history, action chunk and its padding mask, per frame."""
    n_obs = cfg.dp_obs_steps if cfg.kind == "dp" else 1
    horizon = cfg.dp_horizon if cfg.kind == "dp" else cfg.act_chunk
    feats, states, actions, pads = [], [], [], []
    for ep in episodes:
        f, s, a = feat_norm(ep["features"]), state_norm(ep["agent_pos"]), ep["actions"].astype(np.float32)
        t_len = len(a)
        for t in range(t_len):
            obs_idx = np.clip(np.arange(t - n_obs + 1, t + 1), 0, t_len - 1)
            act_idx = np.arange(t - n_obs + 1, t - n_obs + 1 + horizon)
            pads.append((act_idx < 0) | (act_idx >= t_len))
            act_idx = np.clip(act_idx, 0, t_len - 1)
            feats.append(f[obs_idx])
            states.append(s[obs_idx])
            actions.append(a[act_idx])
    out = {"observation.environment_state": torch.from_numpy(np.stack(feats)),
           "observation.state": torch.from_numpy(np.stack(states)),
           "action": torch.from_numpy(np.stack(actions)), "action_is_pad": torch.from_numpy(np.stack(pads))}
    if cfg.kind == "act":  # ACT takes a single observation step
        out["observation.environment_state"] = out["observation.environment_state"][:, 0]
        out["observation.state"] = out["observation.state"][:, 0]
    return out


def train_chunked(episodes, cfg: ChunkedConfig, *, seed: int, progress: bool = True, desc: str = "train"):
    """Train DP / ACT on cached features; returns ``(actor, epoch losses)``."""
    feat_norm = Standardiser(np.concatenate([e["features"] for e in episodes]))
    state_norm = Standardiser(np.concatenate([e["agent_pos"] for e in episodes]))
    data = _samples(episodes, cfg, feat_norm, state_norm)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        policy = build_policy(cfg, episodes[0]["features"].shape[1], episodes[0]["agent_pos"].shape[1],
                              episodes[0]["actions"].shape[1])
        gen = torch.Generator().manual_seed(seed)
        opt = torch.optim.AdamW(policy.parameters(), lr=policy.config.optimizer_lr,
                                weight_decay=policy.config.optimizer_weight_decay)
        n = len(data["action"])
        losses = []
        policy.train()
        for _ in tqdm(range(cfg.epochs), desc=desc, unit="epoch", disable=not progress, leave=False):
            order = torch.randperm(n, generator=gen)
            total, steps = 0.0, 0
            for i in range(0, n, cfg.batch_size):
                idx = order[i : i + cfg.batch_size]
                loss, _ = policy.forward({k: v[idx] for k, v in data.items()})
                opt.zero_grad()
                loss.backward()
                opt.step()
                total += loss.detach().item()
                steps += 1
            losses.append(total / max(steps, 1))
    policy.eval()
    return ChunkedActor(policy, feat_norm, state_norm), losses


class ChunkedActor:
    """Steps a lerobot policy for a lockstep batch of envs.

    lerobot's ``select_action`` keeps batched observation / action queues, so the batch size is kept
    fixed for a whole wave: envs that finished keep their last inputs and their actions are dropped.
    """

    def __init__(self, policy, feat_norm: Standardiser, state_norm: Standardiser):
        self.policy, self.feat_norm, self.state_norm = policy, feat_norm, state_norm
        self._feat: np.ndarray | None = None
        self._state: np.ndarray | None = None

    def reset(self, n: int) -> None:
        self.policy.reset()
        self._n, self._feat, self._state = n, None, None

    def act(self, slots: list[int], embeddings: np.ndarray, agent_pos: np.ndarray) -> np.ndarray:
        f, s = self.feat_norm(embeddings), self.state_norm(agent_pos)
        if self._feat is None:
            self._feat = np.repeat(f[:1], self._n, 0)
            self._state = np.repeat(s[:1], self._n, 0)
        self._feat[slots], self._state[slots] = f, s
        with torch.inference_mode():
            actions = self.policy.select_action({"observation.environment_state": torch.from_numpy(self._feat),
                                                 "observation.state": torch.from_numpy(self._state)})
        return actions.numpy()[slots]
