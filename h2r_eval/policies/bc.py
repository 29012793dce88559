"""Behaviour cloning as CortexBench trains it on frozen features.

CortexBench's ``BatchNormMLP`` (a BatchNorm over the input, then an MLP with hidden sizes
(256, 256, 256) and ReLU), trained with MSE, Adam (lr 1e-3) and batch 256. The input at step ``t`` is
the FLARE fusion of the last ``history_window`` embeddings -- their successive differences followed by
the newest one, the first frame repeated before the episode start -- with the 4-D proprioception
appended. With several cameras, the per-camera embeddings are concatenated before fusion.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
import torch
from torch import nn

from h2r_base.errors import ConfigError
from h2r_eval.policies import register_policy
from h2r_eval.policies.base import Actor, PolicyConfig, PolicySpec, TrainContext, write_card
from h2r_eval.policies.training import gradient_steps, run_epochs

WEIGHTS_FILE = "model.safetensors"


@dataclass(frozen=True)
class BCConfig(PolicyConfig):
    """Training settings of the BC policy."""

    hidden_sizes: tuple[int, ...] = (256, 256, 256)
    """Widths of the hidden layers."""
    history_window: int = 3
    """Embeddings fused per step (FLARE)."""
    epochs: int = 100
    """Passes over the demo frames."""
    steps: int | None = None
    """A budget in optimiser steps instead (R3M's 20,000 of batch 32): the fewest epochs that take at
    least this many (:meth:`epochs_for`); ``None``: ``epochs``."""
    batch_size: int = 256
    """Frames per gradient step."""
    lr: float = 1e-3
    """Adam learning rate."""
    normalize_actions: bool = False
    """Fit each action dimension standardised by the demos' mean and std (CortexBench: off, the raw
    ``[-1, 1]`` actions); the policy maps back. With it a dimension that moves little (Robomimic's
    rotations) weighs as much in the loss as one that moves a lot."""

    def validate(self) -> BCConfig:
        if self.epochs < 0 or self.batch_size < 2 or self.history_window < 1 or not 0 < self.lr <= 1:
            raise ConfigError("bc needs epochs >= 0, batch_size >= 2, history_window >= 1 and 0 < lr <= 1")
        if any(h < 1 for h in self.hidden_sizes):
            raise ConfigError(f"bc's hidden_sizes must be positive layer widths, got {list(self.hidden_sizes)}")
        if self.steps is not None and self.steps < 1:
            raise ConfigError(f"bc's steps must be a positive number of optimiser steps, got {self.steps}")
        return self

    def epochs_for(self, n_samples: int) -> int:
        """The epochs it trains on ``n_samples`` demo frames: ``epochs``, or with ``steps`` the fewest that
        take at least ``steps`` optimiser steps."""
        if self.steps is None:
            return self.epochs
        per_epoch = max(gradient_steps(n_samples, epochs=1, batch_size=self.batch_size, min_batch=2), 1)
        return -(-self.steps // per_epoch)

    def as_dict(self) -> dict:
        out = super().as_dict()
        if out["steps"] is None:  # left out when unset: run ids stay what they were
            del out["steps"]
        return out


def flare_fuse(embeddings: np.ndarray, window: int) -> np.ndarray:
    """FLARE history fusion.

    Args:
        embeddings: ``(T, D)`` per-step embeddings of one episode.
        window: History length ``K``.

    Returns:
        ``(T, K*D)``: for each ``t``, ``[e[t-K+2]-e[t-K+1], ..., e[t]-e[t-1], e[t]]``, indices below 0
        clamped to 0.
    """
    t = np.arange(len(embeddings))
    hist = np.stack([embeddings[np.maximum(t - k, 0)] for k in range(window - 1, -1, -1)], axis=1)  # (T, K, D)
    deltas = hist[:, 1:] - hist[:, :-1]
    return np.concatenate([deltas.reshape(len(t), -1), hist[:, -1]], axis=1).astype(np.float32)


class BCPolicy(nn.Module):
    """``BatchNorm1d -> [Linear -> ReLU] x len(hidden) -> Linear``: features ``(B, F)`` to actions ``(B, A)``."""

    def __init__(self, in_dim: int, action_dim: int, hidden_sizes: Sequence[int] = (256, 256, 256)):
        super().__init__()
        layers: list[nn.Module] = [nn.BatchNorm1d(in_dim)]
        prev = in_dim
        for h in hidden_sizes:
            layers += [nn.Linear(prev, h), nn.ReLU()]
            prev = h
        layers.append(nn.Linear(prev, action_dim))
        self.net = nn.Sequential(*layers)
        self.in_dim, self.action_dim = in_dim, action_dim
        # action = net(x) * action_scale + action_mean (0 and 1 unless BCConfig.normalize_actions).
        self.register_buffer("action_mean", torch.zeros(action_dim))
        self.register_buffer("action_scale", torch.ones(action_dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x) * self.action_scale + self.action_mean


def policy_inputs(features: np.ndarray, agent_pos: np.ndarray, window: int) -> np.ndarray:
    """``(T, K*D + n)`` inputs of one episode from its embeddings ``(T, D)`` and proprio ``(T, n)``."""
    return np.concatenate([flare_fuse(features, window), agent_pos.astype(np.float32)], axis=1)


def train_bc(episodes: list[dict[str, np.ndarray]], config: BCConfig, *, seed: int, progress: bool = True,
             desc: str = "train bc", every: int | None = None,
             on_checkpoint: Callable[[BCPolicy, int], None] | None = None,
             device: str = "cpu") -> tuple[BCPolicy, list[float]]:
    """Train a BC policy on cached features.

    Args:
        episodes: Per episode ``{"features": (T, D), "agent_pos": (T, n), "actions": (T, A)}``.
        config: Training settings.
        seed: Seeds initialisation and batch order.
        every, on_checkpoint: ``on_checkpoint(policy in eval mode, epoch)`` every ``every`` epochs.
        device: Where it trains (``cpu``, ``cuda``); the policy stays there. The batch order is drawn on
            the CPU either way.

    Returns:
        The policy in eval mode and the mean loss of every epoch (of the standardised actions with
        ``normalize_actions``).
    """
    x = np.concatenate([policy_inputs(e["features"], e["agent_pos"], config.history_window) for e in episodes])
    y = np.concatenate([e["actions"] for e in episodes]).astype(np.float32)
    x_t, y_t = torch.from_numpy(x), torch.from_numpy(y)
    gen = torch.Generator().manual_seed(seed)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        policy = BCPolicy(x.shape[1], y.shape[1], config.hidden_sizes)
    if config.normalize_actions:
        mean, std = y.mean(axis=0), y.std(axis=0)
        policy.action_mean.copy_(torch.from_numpy(mean))
        policy.action_scale.copy_(torch.from_numpy(np.where(std > 1e-6, std, 1.0).astype(np.float32)))
        y_t = (y_t - policy.action_mean) / policy.action_scale
    policy, x_t, y_t = policy.to(device), x_t.to(device), y_t.to(device)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    loss_fn = nn.MSELoss()

    def step(idx: torch.Tensor) -> float:
        opt.zero_grad()
        idx = idx.to(x_t.device)
        loss = loss_fn(policy.net(x_t[idx]), y_t[idx])
        loss.backward()
        opt.step()
        return loss.detach().item()

    def checkpoint(epoch: int) -> None:
        assert on_checkpoint is not None  # run_epochs calls it only when given
        policy.eval()
        on_checkpoint(policy, epoch)
        policy.train()

    policy.train()
    losses = run_epochs(len(x_t), step, epochs=config.epochs_for(len(x_t)), batch_size=config.batch_size, generator=gen,
                        progress=progress, desc=desc, min_batch=2,  # BatchNorm needs two samples
                        every=every, on_checkpoint=checkpoint if on_checkpoint is not None else None)
    policy.eval()
    return policy, losses


class BCActor(Actor):
    """Runs a trained :class:`BCPolicy` step by step on a batch of envs, keeping each env's history."""

    reads = "features"

    def __init__(self, policy: BCPolicy, config: BCConfig, *, losses: list[float] | None = None,
                 card: dict | None = None):
        self.policy, self.config, self.window = policy, config, config.history_window
        self.losses = list(losses or [])
        self.card = dict(card or {})
        self._hist: list[list[np.ndarray]] = []

    def reset(self, n: int) -> None:
        self._hist = [[] for _ in range(n)]

    def can_restart(self) -> bool:
        return True  # each slot's only state is its own history

    def restart(self, slots: Sequence[int]) -> None:
        for slot in slots:
            self._hist[slot] = []

    def act(self, slots: Sequence[int], embeddings: np.ndarray, agent_pos: np.ndarray) -> np.ndarray:
        """Actions ``(len(slots), A)`` for the envs in ``slots`` given this step's embeddings ``(B, D)``."""
        rows = []
        for slot, emb in zip(slots, embeddings):
            hist = self._hist[slot]
            hist.append(emb)
            if len(hist) > self.window:
                hist.pop(0)
            seq = np.stack([hist[0]] * (self.window - len(hist)) + hist)
            rows.append(flare_fuse(seq, self.window)[-1])
        x = np.concatenate([np.stack(rows), agent_pos.astype(np.float32)], axis=1)
        with torch.inference_mode():
            return self.policy(torch.from_numpy(x).to(self.policy.action_mean.device)).cpu().numpy()

    def save(self, path: str | Path) -> Path:
        """The MLP's weights as safetensors plus the card (config, layer sizes, encoder)."""
        from safetensors.torch import save_file

        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        save_file({k: v.detach().cpu().contiguous() for k, v in self.policy.state_dict().items()},
                  str(path / WEIGHTS_FILE))
        return write_card(path, "bc", self.config, in_dim=self.policy.in_dim, action_dim=self.policy.action_dim,
                          **self.card)


def _train(episodes: list[dict], config: BCConfig, seed: int, context: TrainContext) -> BCActor:
    card = {"encoder": context.encoder.describe() if context.encoder is not None else None,
            "cameras": list(context.cameras)}
    on_checkpoint: Callable[[BCPolicy, int], None] | None = None
    report = context.on_checkpoint
    if report is not None:
        def on_checkpoint(policy: BCPolicy, epoch: int) -> None:
            report(BCActor(policy, config, card=card), epoch)

    policy, losses = train_bc(episodes, config, seed=seed, progress=context.progress, desc=context.desc,
                              every=context.checkpoint_every, on_checkpoint=on_checkpoint, device=context.device)
    actor = BCActor(policy, config, losses=losses, card=card)
    n = sum(len(e["actions"]) for e in episodes)
    actor.gradient_steps = gradient_steps(n, epochs=config.epochs_for(n),
                                          batch_size=config.batch_size, min_batch=2)
    return actor


def _load(path: Path, card: dict, encoder=None) -> BCActor:
    from safetensors.torch import load_file

    config = cast(BCConfig, SPEC.make_config((card["config"], True)))
    policy = BCPolicy(card["in_dim"], card["action_dim"], config.hidden_sizes)
    state = load_file(str(path / WEIGHTS_FILE))
    for name, value in (("action_mean", 0.0), ("action_scale", 1.0)):  # policies saved before these existed
        state.setdefault(name, torch.full((card["action_dim"],), value))
    policy.load_state_dict(state, strict=True)
    policy.eval()
    return BCActor(policy, config, card={k: card[k] for k in ("encoder", "cameras") if k in card})


SPEC = register_policy(PolicySpec(
    "bc", BCConfig, _train, _load,
    summary="CortexBench's BatchNorm MLP on FLARE-fused features of the last frames plus proprioception"))
