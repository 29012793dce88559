"""Diffusion Policy and ACT from lerobot 0.4.4 on a frozen (or fine-tuned) visual encoder.

The classes doing the work are lerobot's own ``DiffusionPolicy`` / ``ACTPolicy``; what reaches them
depends on the mode and inputs (:class:`ChunkedConfig`):

* ``frozen`` + ``pooled`` (default): the cached pooled features (cameras concatenated) enter as
  ``observation.environment_state`` beside proprioception as ``observation.state``; no image
  backbone runs and training touches no pixels.
* ``frozen`` + ``tokens`` (ACT): the cached spatial tokens of each camera enter as an image feature
  ``observation.images.<camera>`` laid out as a ``(D, g, g)`` grid; ACT's ResNet backbone is replaced
  by the identity and its 1x1 input projection takes ``D`` channels, so ACT attends over the
  encoder's tokens with its own 2-D sine position embeddings.
* ``finetune``: pixels enter as ``observation.images.<camera>`` (float ``[0, 1]``, lerobot's layout)
  and the encoder runs inside the policy with gradients -- DP's ``rgb_encoder`` becomes the encoder
  (pooled output), ACT's ``backbone`` the encoder's token grid. This is sized for GPUs.

DP conditions on ``n_obs_steps = 2`` and predicts ``horizon = 16`` actions of which it executes
``n_action_steps = 8``; ACT predicts chunks of 20, executed whole or blended every step with ACT's
temporal ensembling (``act_temporal_ensemble``, 0.01 in the ACT paper). Features, tokens and
proprioception are standardised with the demo statistics; actions are already in ``[-1, 1]`` (the env
contract), DP's sample range, so they are used as they are.

Trained policies are saved with lerobot's ``save_pretrained`` plus ``h2r_policy.json`` (our card:
which encoder produced the inputs, the standardisation statistics, the settings) and loaded with
:func:`load_actor` (lerobot's ``from_pretrained`` when no module is swapped).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from h2r_envs.errors import ConfigError

POLICY_KINDS = ("dp", "act")
MODES = ("frozen", "finetune")
INPUTS = ("pooled", "tokens")
CARD_FILE = "h2r_policy.json"
CARD_FORMAT = 1


@dataclass(frozen=True)
class ChunkedConfig:
    """Settings of DP / ACT. Every field is recorded in the result file and the saved card."""

    kind: str
    """``dp`` or ``act``."""
    epochs: int = 20
    """Passes over the demo frames."""
    batch_size: int = 64
    """Samples per gradient step."""
    mode: str = "frozen"
    """``frozen`` (cached encoder outputs) or ``finetune`` (the encoder trains inside the policy)."""
    inputs: str = "pooled"
    """Frozen mode: ``pooled`` vectors or spatial ``tokens`` (ACT only)."""
    dp_horizon: int = 16
    """DP: predicted actions per sample."""
    dp_obs_steps: int = 2
    """DP: observation history."""
    dp_action_steps: int = 8
    """DP: actions executed per prediction."""
    act_chunk: int = 20
    """ACT: chunk size."""
    act_dim_model: int = 512
    """ACT: transformer width (lerobot's default 512)."""
    act_temporal_ensemble: float | None = None
    """ACT: temporal-ensembling coefficient (a new chunk every step, blended); ``None``: whole chunks."""
    device: str = "auto"
    """Where the policy trains and runs: ``cpu``, ``cuda`` or ``auto`` (CUDA when available)."""

    @property
    def torch_device(self) -> str:
        if self.device == "auto":
            return "cuda" if torch.cuda.is_available() else "cpu"
        return self.device

    def validate(self) -> "ChunkedConfig":
        if self.kind not in POLICY_KINDS:
            raise ConfigError(f"chunked policy kind must be one of {POLICY_KINDS}, got '{self.kind}'")
        if self.mode not in MODES:
            raise ConfigError(f"mode must be one of {', '.join(MODES)}, got '{self.mode}'")
        if self.inputs not in INPUTS:
            raise ConfigError(f"inputs must be one of {', '.join(INPUTS)}, got '{self.inputs}'")
        if self.inputs == "tokens" and self.kind != "act":
            raise ConfigError("spatial tokens feed ACT only; Diffusion Policy conditions on pooled vectors")
        if self.act_temporal_ensemble is not None and (self.kind != "act" or self.act_temporal_ensemble < 0):
            raise ConfigError("temporal ensembling is an ACT option and needs a coefficient >= 0 (ACT used 0.01)")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ConfigError(f"device must be auto, cpu or cuda, got '{self.device}'")
        if self.device == "cuda" and not torch.cuda.is_available():
            raise ConfigError("device cuda requested but torch sees no CUDA device")
        if self.dp_action_steps > self.dp_horizon - self.dp_obs_steps + 1:
            raise ConfigError("dp_action_steps must be <= dp_horizon - dp_obs_steps + 1 (lerobot's constraint)")
        return self

    @property
    def n_obs(self) -> int:
        return self.dp_obs_steps if self.kind == "dp" else 1

    @property
    def horizon(self) -> int:
        return self.dp_horizon if self.kind == "dp" else self.act_chunk

    @property
    def runner_inputs(self) -> str:
        """What the evaluation runner hands the actor: ``features``, ``tokens`` or ``pixels``."""
        if self.mode == "finetune":
            return "pixels"
        return "tokens" if self.inputs == "tokens" else "features"


# --- modules swapped into lerobot's models -------------------------------------------------------
class TokenGrid(nn.Module):
    """ACT backbone for cached tokens: the input already is the ``(B, D, g, g)`` grid."""

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"feature_map": x}


def tokens_to_grid(tokens: torch.Tensor) -> torch.Tensor:
    """``(B, N, D)`` tokens of a square grid -> ``(B, D, g, g)``."""
    b, n, d = tokens.shape
    g = math.isqrt(n)
    if g * g != n:
        raise ConfigError(f"spatial tokens must form a square grid, got {n} tokens")
    return tokens.transpose(1, 2).reshape(b, d, g, g)


class EncoderBackbone(nn.Module):
    """A TorchImageEncoder's network, trainable, on lerobot images (float ``(B, 3, H, W)`` in [0, 1]).

    ``output="pooled"`` returns ``(B, D)`` (DP's ``rgb_encoder``; ``feature_dim = D``), ``"grid"``
    returns ``{"feature_map": (B, D, g, g)}`` (ACT's ``backbone``).
    """

    def __init__(self, encoder, output: str):
        super().__init__()
        import copy

        if not hasattr(encoder, "preprocess_float"):
            raise ConfigError(f"{encoder.name} is not a torch image encoder and cannot be fine-tuned")
        self.encoder = copy.copy(encoder)  # shares nothing mutable but the module, which we own below
        self.net = copy.deepcopy(encoder.model).requires_grad_(True)
        self.encoder.model = self.net
        self.output, self.feature_dim = output, encoder.dim

    def forward(self, x: torch.Tensor):
        enc = self.encoder
        if enc._mean.device != x.device:  # the normalisation constants follow the policy's device
            enc._mean, enc._std = enc._mean.to(x.device), enc._std.to(x.device)
        x = enc.preprocess_float(x)
        if self.output == "pooled":
            return self.encoder._features(x)
        return {"feature_map": tokens_to_grid(self.encoder._tokens(x))}


def _policy_classes(kind: str):
    if kind == "dp":
        from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
        from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

        return DiffusionConfig, DiffusionPolicy
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy

    return ACTConfig, ACTPolicy


def input_features(cfg: ChunkedConfig, *, state_dim: int, cameras: tuple[str, ...], feat_dim: int = 0,
                   token_grid: tuple[int, int] | None = None, image_size: int = 0) -> dict:
    """lerobot ``input_features`` for the mode: env state (pooled), token grids or images per camera."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    feats = {"observation.state": PolicyFeature(FeatureType.STATE, (state_dim,))}
    if cfg.mode == "finetune":
        for cam in cameras:
            feats[f"observation.images.{cam}"] = PolicyFeature(FeatureType.VISUAL, (3, image_size, image_size))
    elif cfg.inputs == "tokens":
        d, g = token_grid
        for cam in cameras:
            feats[f"observation.images.{cam}"] = PolicyFeature(FeatureType.VISUAL, (d, g, g))
    else:
        feats["observation.environment_state"] = PolicyFeature(FeatureType.ENV, (feat_dim,))
    return feats


def lerobot_config(cfg: ChunkedConfig, inputs: dict, action_dim: int, encoder_dim: int = 0):
    """lerobot's ``DiffusionConfig`` / ``ACTConfig`` (CPU, no pretrained backbone, no download)."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    conf_cls, _ = _policy_classes(cfg.kind)
    outputs = {"action": PolicyFeature(FeatureType.ACTION, (action_dim,))}
    common = dict(input_features=inputs, output_features=outputs, device=cfg.torch_device,
                  pretrained_backbone_weights=None)
    if cfg.kind == "dp":
        extra = {}
        if cfg.mode == "finetune":  # our encoder replaces rgb_encoder; its width sets the conditioning size
            if encoder_dim % 2:
                raise ConfigError(f"DP fine-tuning needs an even encoder width, got {encoder_dim}")
            extra = dict(crop_shape=None, spatial_softmax_num_keypoints=encoder_dim // 2)
        return conf_cls(**common, n_obs_steps=cfg.dp_obs_steps, horizon=cfg.dp_horizon,
                        n_action_steps=cfg.dp_action_steps, down_dims=(64, 128, 256), noise_scheduler_type="DDIM",
                        num_inference_steps=10, **extra)
    ensemble = cfg.act_temporal_ensemble
    return conf_cls(**common, chunk_size=cfg.act_chunk, n_action_steps=1 if ensemble is not None else cfg.act_chunk,
                    temporal_ensemble_coeff=ensemble, dim_model=cfg.act_dim_model)


def instantiate(cfg: ChunkedConfig, conf, encoder=None):
    """lerobot's policy from ``conf``, with the modules of our mode swapped in."""
    _, pol_cls = _policy_classes(cfg.kind)
    policy = pol_cls(conf)
    if cfg.mode == "finetune":
        if encoder is None:
            raise ConfigError("fine-tuning needs the encoder whose network goes inside the policy")
        if cfg.kind == "dp":
            policy.diffusion.rgb_encoder = EncoderBackbone(encoder, "pooled")
        else:
            policy.model.backbone = EncoderBackbone(encoder, "grid")
            policy.model.encoder_img_feat_input_proj = nn.Conv2d(encoder.dim, conf.dim_model, kernel_size=1)
    elif cfg.inputs == "tokens":
        d = next(iter(conf.image_features.values())).shape[0]
        policy.model.backbone = TokenGrid()
        policy.model.encoder_img_feat_input_proj = nn.Conv2d(d, conf.dim_model, kernel_size=1)
    return policy


def _swaps_modules(cfg: ChunkedConfig) -> bool:
    return cfg.mode == "finetune" or cfg.inputs == "tokens"


# --- data ------------------------------------------------------------------------------------------
class Standardiser:
    """Per-dimension mean / std of the demo inputs (the last axis)."""

    def __init__(self, x: np.ndarray | None = None, *, mean=None, std=None):
        if x is not None:
            flat = x.reshape(-1, x.shape[-1])
            mean, std = flat.mean(0), flat.std(0) + 1e-6
        self.mean = np.asarray(mean, np.float32)
        self.std = np.asarray(std, np.float32)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)

    def as_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}


class TrainingFrames:
    """All demo frames concatenated, plus lerobot's sample windows, gathered per batch.

    Each episode dict holds ``agent_pos`` ``(T, n)``, ``actions`` ``(T, A)`` and one of ``features``
    ``(T, D)``, ``tokens`` ``{camera: (T, N, D)}`` or ``pixels`` ``{camera: uint8 (T, H, W, 3)}``.
    A sample at frame ``t`` observes frames ``t-n_obs+1 .. t`` (clamped to the episode) and predicts the
    actions from ``t-n_obs+1`` on, padding past the episode marked in ``action_is_pad`` -- the windows
    lerobot's ``delta_timestamps`` give.
    """

    def __init__(self, episodes: list[dict], cfg: ChunkedConfig, norms: dict[str, Standardiser]):
        self.cfg = cfg
        self.state = torch.from_numpy(norms["state"](np.concatenate([e["agent_pos"] for e in episodes])))
        self.actions = torch.from_numpy(np.concatenate([e["actions"] for e in episodes]).astype(np.float32))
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
        for e in episodes:
            t_len = len(e["actions"])
            t = np.arange(t_len)[:, None]
            o = np.clip(t + np.arange(-cfg.n_obs + 1, 1), 0, t_len - 1)
            a = t + np.arange(-cfg.n_obs + 1, -cfg.n_obs + 1 + cfg.horizon)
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
        if self.cfg.kind == "act":
            o = o[:, 0]  # ACT takes a single observation step
        out = {"observation.state": self.state[o], "action": self.actions[self.act_idx[idx]],
               "action_is_pad": self.action_is_pad[idx]}
        if self.features is not None:
            out["observation.environment_state"] = self.features[o]
        for cam, grid in (self.tokens or {}).items():
            out[f"observation.images.{cam}"] = grid[o]
        for cam, frames in (self.pixels or {}).items():
            out[f"observation.images.{cam}"] = frames_to_float(frames[o])
        return out


def frames_to_float(frames: torch.Tensor | np.ndarray) -> torch.Tensor:
    """uint8 ``(..., H, W, 3)`` -> lerobot's float ``(..., 3, H, W)`` in ``[0, 1]``."""
    x = torch.as_tensor(frames)
    return x.movedim(-1, -3).float().div_(255.0)


def _norms(episodes: list[dict]) -> dict[str, Standardiser]:
    norms = {"state": Standardiser(np.concatenate([e["agent_pos"] for e in episodes]))}
    if "features" in episodes[0]:
        norms["features"] = Standardiser(np.concatenate([e["features"] for e in episodes]))
    elif "tokens" in episodes[0]:
        norms["tokens"] = Standardiser(np.concatenate([t for e in episodes for t in e["tokens"].values()]))
    return norms


# --- training --------------------------------------------------------------------------------------
def train_chunked(episodes: list[dict], cfg: ChunkedConfig, *, seed: int, encoder=None,
                  cameras: tuple[str, ...] | None = None, progress: bool = True,
                  desc: str = "train") -> tuple["ChunkedActor", list[float]]:
    """Train DP / ACT on demo episodes (see :class:`TrainingFrames`); returns ``(actor, epoch losses)``.

    ``encoder`` is needed for ``finetune`` (its network trains inside the policy) and recorded in the
    actor's card either way.
    """
    cfg.validate()
    norms = _norms(episodes)
    data = TrainingFrames(episodes, cfg, norms)
    cameras = tuple(episodes[0].get("tokens") or episodes[0].get("pixels") or cameras or ())
    grid = None
    if data.tokens is not None:
        g = next(iter(data.tokens.values()))
        grid = (g.shape[1], g.shape[2])
    image_size = next(iter(data.pixels.values())).shape[1] if data.pixels is not None else 0
    inputs = input_features(cfg, state_dim=data.state.shape[1], cameras=cameras,
                            feat_dim=data.features.shape[1] if data.features is not None else 0,
                            token_grid=grid, image_size=image_size)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        conf = lerobot_config(cfg, inputs, data.actions.shape[1], encoder.dim if encoder is not None else 0)
        device = torch.device(cfg.torch_device)
        policy = instantiate(cfg, conf, encoder).to(device)
        gen = torch.Generator().manual_seed(seed)
        opt = torch.optim.AdamW(policy.get_optim_params(), lr=policy.config.optimizer_lr,
                                weight_decay=policy.config.optimizer_weight_decay)
        losses = []
        policy.train()
        for _ in tqdm(range(cfg.epochs), desc=desc, unit="epoch", disable=not progress, leave=False):
            order = torch.randperm(len(data), generator=gen)
            total, steps = 0.0, 0
            for i in range(0, len(data), cfg.batch_size):
                batch = {k: v.to(device, non_blocking=True) for k, v in data.batch(order[i : i + cfg.batch_size]).items()}
                loss, _ = policy.forward(batch)
                opt.zero_grad()
                loss.backward()
                opt.step()
                total += loss.detach().item()
                steps += 1
            losses.append(total / max(steps, 1))
    policy.eval()
    card = {"encoder": encoder.describe() if encoder is not None else None, "cameras": list(cameras)}
    return ChunkedActor(policy, cfg, norms, card), losses


class ChunkedActor:
    """Steps a lerobot policy for a lockstep batch of envs.

    lerobot's ``select_action`` keeps batched observation / action queues, so the batch size is kept
    fixed for a whole wave: envs that finished keep their last inputs and their actions are dropped.

    The runner asks :meth:`needs_observation` before each step and renders / encodes only when the
    policy will read that observation: DP at the ``n_obs_steps`` steps that end with a new chunk,
    ACT when its queue is empty (every step with temporal ensembling). On the other steps ``act``
    gets ``None`` and lerobot's queues receive the previous inputs, which drop out before the next
    chunk is planned -- the actions are exactly those of encoding every step (tested).

    Attributes:
        inputs: ``features``, ``tokens`` or ``pixels`` -- what ``act`` receives.
    """

    def __init__(self, policy, cfg: ChunkedConfig, norms: dict[str, Standardiser], card: dict[str, Any]):
        self.policy, self.cfg, self.norms, self.card = policy, cfg, norms, card
        self._device = next(policy.parameters()).device
        self.inputs = cfg.runner_inputs
        self.cameras = tuple(card.get("cameras") or ())
        self._last: dict[str, np.ndarray] = {}

    def reset(self, n: int) -> None:
        self.policy.reset()
        self._n, self._last = n, {}

    def needs_observation(self) -> bool:
        """Whether the observation of the coming step is read by the policy."""
        if self.cfg.kind == "act":
            if self.cfg.act_temporal_ensemble is not None:
                return True
            return len(self.policy._action_queue) == 0
        return len(self.policy._queues["action"]) < self.cfg.dp_obs_steps

    def _inputs(self, obs, agent_pos: np.ndarray) -> dict[str, np.ndarray]:
        x = {"observation.state": self.norms["state"](agent_pos)}
        if obs is None:
            return x
        if self.inputs == "features":
            x["observation.environment_state"] = self.norms["features"](np.asarray(obs))
        elif self.inputs == "tokens":
            for cam in self.cameras:
                x[f"observation.images.{cam}"] = self.norms["tokens"](obs[cam])
        else:
            for cam in self.cameras:
                x[f"observation.images.{cam}"] = obs[cam]
        return x

    def act(self, slots: list[int], obs, agent_pos: np.ndarray) -> np.ndarray:
        """Actions for the envs ``slots`` (``obs`` ``None`` when :meth:`needs_observation` was false)."""
        for key, value in self._inputs(obs, agent_pos).items():
            if key not in self._last:
                self._last[key] = np.repeat(value[:1], self._n, 0)
            self._last[key][slots] = value
        batch = {}
        for key, value in self._last.items():
            t = torch.from_numpy(value)
            if self.inputs == "tokens" and key.startswith("observation.images."):
                t = tokens_to_grid(t)
            elif self.inputs == "pixels" and key.startswith("observation.images."):
                t = frames_to_float(t)
            batch[key] = t.to(self._device)
        with torch.inference_mode():
            actions = self.policy.select_action(batch)
        return actions.cpu().numpy()[slots]

    # --- save / load ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """lerobot's ``save_pretrained`` plus ``h2r_policy.json`` (encoder card, statistics, settings)."""
        path = Path(path)
        self.policy.save_pretrained(path)
        card = {"format": CARD_FORMAT, "kind": self.cfg.kind, "config": asdict(self.cfg), **self.card,
                "norms": {k: v.as_dict() for k, v in self.norms.items()}}
        from h2r_eval.storage import atomic_write_json

        atomic_write_json(path / CARD_FILE, card)
        return path


def load_actor(path: str | Path, encoder=None) -> ChunkedActor:
    """Load a policy saved by :meth:`ChunkedActor.save`.

    Pooled frozen policies load through lerobot's ``from_pretrained``; policies with swapped modules
    (tokens, fine-tuning) are rebuilt the same way and filled with lerobot's safetensors loader
    (strict). Fine-tuned policies rebuild the encoder's architecture from ``encoder`` or, if not given,
    from the card's encoder name.
    """
    path = Path(path)
    card_path = path / CARD_FILE
    if not card_path.is_file():
        raise ConfigError(f"{path} holds no saved h2r policy ({CARD_FILE} missing)")
    card = json.loads(card_path.read_text())
    if card.get("format") != CARD_FORMAT:
        raise ConfigError(f"{card_path}: unsupported policy card format {card.get('format')!r}")
    fields = dict(card["config"])
    cfg = replace(ChunkedConfig(fields.pop("kind")), **fields).validate()
    _, pol_cls = _policy_classes(cfg.kind)
    from lerobot.configs.policies import PreTrainedConfig

    conf = PreTrainedConfig.from_pretrained(path)
    conf.device = cfg.torch_device  # a policy trained on a GPU loads on a CPU-only machine too
    if not _swaps_modules(cfg):
        policy = pol_cls.from_pretrained(path, config=conf, strict=True)
    else:
        if cfg.mode == "finetune" and encoder is None:
            import encoders

            info = card["encoder"]
            encoder = encoders.make(info["name"], input_size=info["input_size"])
        policy = pol_cls._load_as_safetensor(instantiate(cfg, conf, encoder).to(conf.device),
                                             str(path / "model.safetensors"), conf.device, True)
    policy.eval()
    norms = {k: Standardiser(mean=v["mean"], std=v["std"]) for k, v in card["norms"].items()}
    return ChunkedActor(policy, cfg, norms, {"encoder": card["encoder"], "cameras": card["cameras"]})
