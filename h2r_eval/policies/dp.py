"""Diffusion Policy: lerobot's ``DiffusionPolicy`` on encoder outputs (see :mod:`h2r_eval.policies.chunked`).

DP conditions on ``obs_steps = 2`` observations and predicts ``horizon = 16`` actions, of which it
executes ``action_steps = 8``, denoised with DDIM in 10 steps (a 1-D UNet of widths 64/128/256). For
fine-tuning, the encoder's pooled output replaces DP's ``rgb_encoder``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch

from h2r_base.errors import ConfigError
from h2r_eval.policies import register_policy
from h2r_eval.policies.chunked import ChunkedConfig, chunked_policy
from h2r_eval.policies.lerobot_adapter import dp_queued_actions
from h2r_eval.policies.lerobot_modules import EncoderBackbone

PREDICTIONS = ("epsilon", "sample")


@dataclass(frozen=True)
class DPConfig(ChunkedConfig):
    """Diffusion Policy settings (beside the shared ones of :class:`ChunkedConfig`)."""

    horizon: int = 16
    """Predicted actions per sample."""
    obs_steps: int = 2
    """Observation history."""
    action_steps: int = 8
    """Actions executed per prediction."""
    prediction: str = "epsilon"
    """What the denoiser predicts: ``epsilon`` (the noise; lerobot's and the DP paper's default) or
    ``sample`` (the clean action chunk). Measured here: on 15 dense CloseBox demos with oracle state,
    20 epochs at lr 1e-3 reach an open-loop action error of 0.03 with ``sample`` against 0.10 with
    ``epsilon`` (BC: 0.02), and close the box 6/12 against 0/12 (epsilon: at most 1/12 up to 80
    epochs) -- the ``quick`` preset uses it."""

    action_normalization = "min_max"

    @property
    def n_obs(self) -> int:
        return self.obs_steps

    @property
    def horizon_steps(self) -> int:
        return self.horizon

    @property
    def obs_time_axis(self) -> bool:
        return True

    def validate(self) -> DPConfig:
        super().validate()
        if self.action_steps > self.horizon - self.obs_steps + 1:
            raise ConfigError("action_steps must be <= horizon - obs_steps + 1 (lerobot's constraint)")
        if self.prediction not in PREDICTIONS:
            raise ConfigError(f"prediction must be one of {', '.join(PREDICTIONS)}, got '{self.prediction}'")
        return self

    def lerobot_classes(self):
        from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
        from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

        return DiffusionConfig, DiffusionPolicy

    def lerobot_kwargs(self, encoder_dim: int) -> dict[str, Any]:
        extra = {}
        if self.reads == "pixels":  # our encoder replaces rgb_encoder; its width sets the conditioning size
            if encoder_dim % 2:
                raise ConfigError(f"DP fine-tuning needs an even encoder width, got {encoder_dim}")
            extra = {"crop_shape": None, "spatial_softmax_num_keypoints": encoder_dim // 2}
        return dict(n_obs_steps=self.obs_steps, horizon=self.horizon, n_action_steps=self.action_steps,
                    down_dims=(64, 128, 256), noise_scheduler_type="DDIM", num_inference_steps=10,
                    prediction_type=self.prediction, **extra)

    def install_encoder(self, policy, conf, encoder) -> None:
        policy.diffusion.rgb_encoder = EncoderBackbone(encoder, "pooled")

    def needs_observation(self, policy) -> bool:
        # the observations of the obs_steps steps that end with a new chunk
        return dp_queued_actions(policy) < self.obs_steps

    def restartable(self, policy) -> bool:
        return dp_queued_actions(policy) == 0

    def chunk_noise(self, policy, generators):
        # lerobot draws the chunk's initial noise for the whole batch from one generator; one row per
        # slot from the slot's own generator makes an episode independent of its batch (DDIM adds no
        # noise after the first draw: its eta is 0)
        if dp_queued_actions(policy) or not any(g is not None for g in generators):
            return None
        shape = (policy.config.horizon, policy.config.action_feature.shape[0])
        return torch.stack([torch.randn(shape, generator=g) if g is not None else torch.zeros(shape)
                            for g in generators])


SPEC = register_policy(chunked_policy(
    "dp", DPConfig, "lerobot's DiffusionPolicy (2 observations, horizon 16, 8 executed, DDIM 10) on encoder outputs"))
