"""ACT: lerobot's ``ACTPolicy`` on encoder outputs (see :mod:`h2r_eval.policies.chunked`).

ACT predicts chunks of ``chunk_size = 20`` actions, executed whole or blended every step with ACT's
temporal ensembling (``temporal_ensemble``; the ACT paper used 0.01). It is the one policy that
takes spatial tokens (``inputs="tokens"``). For fine-tuning, the encoder's token grid replaces ACT's
ResNet ``backbone``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from torch import nn

from h2r_base.errors import ConfigError
from h2r_eval.policies import register_policy
from h2r_eval.policies.chunked import ChunkedConfig, chunked_policy
from h2r_eval.policies.lerobot_adapter import act_queued_actions
from h2r_eval.policies.lerobot_modules import EncoderBackbone, TokenGrid


@dataclass(frozen=True)
class ACTConfig(ChunkedConfig):
    """ACT settings (beside the shared ones of :class:`ChunkedConfig`)."""

    chunk_size: int = 20
    """Actions predicted per chunk."""
    dim_model: int = 512
    """Transformer width (lerobot's default 512)."""
    dim_feedforward: int = 3200
    """Width of each transformer layer's feed-forward block (lerobot's default 3200)."""
    n_encoder_layers: int = 4
    """Layers of the transformer encoder (lerobot's default 4)."""
    n_vae_encoder_layers: int = 4
    """Layers of the CVAE's encoder, used in training only (lerobot's default 4)."""
    temporal_ensemble: float | None = None
    """Temporal-ensembling coefficient (a new chunk every step, blended); ``None``: whole chunks."""

    takes_tokens = True

    @property
    def n_obs(self) -> int:
        return 1

    @property
    def horizon_steps(self) -> int:
        return self.chunk_size

    @property
    def obs_time_axis(self) -> bool:
        return False  # ACT takes a single observation step

    def validate(self) -> ACTConfig:
        super().validate()
        if self.temporal_ensemble is not None and self.temporal_ensemble < 0:
            raise ConfigError("temporal ensembling needs a coefficient >= 0 (ACT used 0.01)")
        if min(self.chunk_size, self.dim_model, self.dim_feedforward, self.n_encoder_layers, self.n_vae_encoder_layers) < 1:
            raise ConfigError("chunk_size, dim_model, dim_feedforward and the layer counts must be >= 1")
        if self.dim_model % 8:
            raise ConfigError(f"dim_model must be a multiple of ACT's 8 attention heads, got {self.dim_model}")
        return self

    def lerobot_classes(self):
        from lerobot.policies.act.configuration_act import ACTConfig as LeRobotACTConfig
        from lerobot.policies.act.modeling_act import ACTPolicy

        return LeRobotACTConfig, ACTPolicy

    def lerobot_kwargs(self, encoder_dim: int) -> dict[str, Any]:
        ensemble = self.temporal_ensemble
        return {"chunk_size": self.chunk_size, "n_action_steps": 1 if ensemble is not None else self.chunk_size,
                "temporal_ensemble_coeff": ensemble, "dim_model": self.dim_model,
                "dim_feedforward": self.dim_feedforward, "n_encoder_layers": self.n_encoder_layers,
                "n_vae_encoder_layers": self.n_vae_encoder_layers}

    def install_encoder(self, policy, conf, encoder) -> None:
        policy.model.backbone = EncoderBackbone(encoder, "grid")
        policy.model.encoder_img_feat_input_proj = nn.Conv2d(encoder.dim, conf.dim_model, kernel_size=1)

    def install_token_grid(self, policy, conf, width: int) -> None:
        # ACT's ResNet becomes the identity; its 1x1 projection takes the tokens' width
        policy.model.backbone = TokenGrid()
        policy.model.encoder_img_feat_input_proj = nn.Conv2d(width, conf.dim_model, kernel_size=1)

    def needs_observation(self, policy) -> bool:
        if self.temporal_ensemble is not None:
            return True  # a new chunk every step
        return act_queued_actions(policy) == 0

    def restartable(self, policy) -> bool:
        return self.temporal_ensemble is None and act_queued_actions(policy) == 0


SPEC = register_policy(chunked_policy(
    "act", ACTConfig, "lerobot's ACTPolicy (chunks of 20; pooled features or spatial tokens) on encoder outputs"))
