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

    Episodes with ``plans`` ``(T, P, A)`` (demos recorded with the expert's plans) take the actions from
    ``t`` on from the plan made at frame ``t`` instead of the demo's next labels -- the chunk the
    expert would have executed from that state; the window's earlier actions stay the labels, and
    positions past a plan's end (its NaN rows, or beyond ``P``) are padding.
    """

    def __init__(self, episodes: list[dict], cfg, norms: dict[str, Standardiser]):
        """``cfg`` is the policy's :class:`~h2r_eval.policies.chunked.ChunkedConfig` (windows, time axis)."""
        self.cfg = cfg
        self.state = torch.from_numpy(norms["state"](np.concatenate([e["agent_pos"] for e in episodes])))
        actions = np.concatenate([e["actions"] for e in episodes] + [e["plans"].reshape(-1, e["plans"].shape[-1])
                                                                      for e in episodes if "plans" in e]).astype(np.float32)
        actions = norms["action"](actions) if "action" in norms else actions
        self.actions = torch.from_numpy(np.nan_to_num(actions))  # NaN plan rows are never gathered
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
        plan_offset = sum(len(e["actions"]) for e in episodes)
        n_obs, horizon = cfg.n_obs, cfg.horizon_steps
        for e in episodes:
            t_len = len(e["actions"])
            t = np.arange(t_len)[:, None]
            o = np.clip(t + np.arange(-n_obs + 1, 1), 0, t_len - 1)
            a = t + np.arange(-n_obs + 1, -n_obs + 1 + horizon)
            is_pad, idx = (a < 0) | (a >= t_len), np.clip(a, 0, t_len - 1) + offset
            if "plans" in e:
                is_pad, idx = _plan_windows(e["plans"], t, a, is_pad, idx, plan_offset)
                plan_offset += e["plans"].shape[0] * e["plans"].shape[1]
            pad.append(is_pad)
            obs.append(o + offset)
            act.append(idx)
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


def _plan_windows(plans: np.ndarray, t: np.ndarray, a: np.ndarray, is_pad: np.ndarray, idx: np.ndarray,
                  first_row: int) -> tuple[np.ndarray, np.ndarray]:
    """Point one episode's window positions ``a >= t`` (frames ``t`` ``(T, 1)``) at the rows of the plan
    made at ``t`` (``plans`` ``(T, P, A)`` flattened from ``first_row`` on); past its end they hold its
    last action, marked as padding."""
    n_plan = plans.shape[1]
    valid = ~np.isnan(plans).any(axis=-1)  # (T, P); row 0 always valid
    length = np.where(valid.all(axis=1), n_plan, valid.argmin(axis=1))  # rows before the first NaN
    m = a - t  # position within the plan made at t
    ahead = m >= 0
    row = np.minimum(m, length[:, None] - 1)
    plan_idx = first_row + t * n_plan + np.maximum(row, 0)
    idx = np.where(ahead, plan_idx, idx)
    is_pad = np.where(ahead, m >= length[:, None], is_pad)
    return is_pad, idx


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
