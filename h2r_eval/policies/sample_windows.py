"""The training samples of DP and ACT: every demo frame with the observation and action windows lerobot's
``delta_timestamps`` would give, gathered per batch in lerobot's keys."""

from __future__ import annotations

import numpy as np
import torch

from h2r_eval.policies.lerobot_modules import frames_to_float, tokens_to_grid
from h2r_eval.policies.training import Standardiser


class TrainingFrames:
    """All demo frames concatenated, plus lerobot's sample windows, gathered per batch.

    Each episode dict holds ``agent_pos`` ``(T, n)``, ``actions`` ``(T, A)`` and one of ``features``
    ``(T, D)``, ``tokens`` ``{camera: (T, N, D)}`` or ``pixels`` ``{camera: uint8 (T, H, W, 3)}``.
    A sample at frame ``t`` observes frames ``t-n_obs+1 .. t`` (clamped to the episode) and predicts the
    actions from ``t-n_obs+1`` on, padding past the episode marked in ``action_is_pad`` -- the windows
    lerobot's ``delta_timestamps`` give.
    """

    def __init__(self, episodes: list[dict], cfg, norms: dict[str, Standardiser]):
        """``cfg`` is the policy's :class:`~h2r_eval.policies.chunked.ChunkedConfig` (windows, time axis)."""
        self.cfg = cfg
        self.state = torch.from_numpy(norms["state"](np.concatenate([e["agent_pos"] for e in episodes])))
        actions = np.concatenate([e["actions"] for e in episodes]).astype(np.float32)
        self.actions = torch.from_numpy(norms["action"](actions) if "action" in norms else actions)
        self.features = self.tokens = self.pixels = None
        first = episodes[0]
        if "features" in first:
            self.features = torch.from_numpy(norms["features"](np.concatenate([e["features"] for e in episodes])))
        elif "tokens" in first:
            self.tokens = {c: tokens_to_grid(torch.from_numpy(norms["tokens"](np.concatenate([e["tokens"][c] for e in episodes]))))
                           for c in first["tokens"]}
        else:
            self.pixels = {c: torch.from_numpy(np.concatenate([e["pixels"][c] for e in episodes]))
                           for c in first["pixels"]}
        obs, act, pad, offset = [], [], [], 0
        n_obs, horizon = cfg.n_obs, cfg.horizon_steps
        for e in episodes:
            t_len = len(e["actions"])
            t = np.arange(t_len)[:, None]
            o = np.clip(t + np.arange(-n_obs + 1, 1), 0, t_len - 1)
            a = t + np.arange(-n_obs + 1, -n_obs + 1 + horizon)
            pad.append((a < 0) | (a >= t_len))
            obs.append(o + offset)
            act.append(np.clip(a, 0, t_len - 1) + offset)
            offset += t_len
        self.obs_idx = torch.from_numpy(np.concatenate(obs))
        self.act_idx = torch.from_numpy(np.concatenate(act))
        self.action_is_pad = torch.from_numpy(np.concatenate(pad))

    def __len__(self) -> int:
        return len(self.obs_idx)

    def batch(self, idx: torch.Tensor) -> dict[str, torch.Tensor]:
        """The training batch of samples ``idx`` in lerobot's keys and shapes."""
        o = self.obs_idx[idx]  # (B, n_obs)
        if not self.cfg.obs_time_axis:
            o = o[:, 0]
        out = {"observation.state": self.state[o], "action": self.actions[self.act_idx[idx]],
               "action_is_pad": self.action_is_pad[idx]}
        if self.features is not None:
            out["observation.environment_state"] = self.features[o]
        for cam, grid in (self.tokens or {}).items():
            out[f"observation.images.{cam}"] = grid[o]
        for cam, frames in (self.pixels or {}).items():
            out[f"observation.images.{cam}"] = frames_to_float(frames[o])
        return out


def demo_norms(episodes: list[dict], action_mode: str | None = None) -> dict[str, Standardiser]:
    """Standardisers of the demo inputs (proprioception and the features or tokens) and, with an
    ``action_mode`` (``min_max`` or ``mean_std``), of the actions the policy learns to output."""
    norms = {"state": Standardiser(np.concatenate([e["agent_pos"] for e in episodes]))}
    if action_mode is not None:
        norms["action"] = Standardiser(np.concatenate([e["actions"] for e in episodes]), mode=action_mode)
    if "features" in episodes[0]:
        norms["features"] = Standardiser(np.concatenate([e["features"] for e in episodes]))
    elif "tokens" in episodes[0]:
        norms["tokens"] = Standardiser(np.concatenate([t for e in episodes for t in e["tokens"].values()]))
    return norms
