"""What Diffusion Policy and ACT share: lerobot 0.4.4's own policies on a frozen (or fine-tuned) encoder.

The classes doing the work are lerobot's ``DiffusionPolicy`` / ``ACTPolicy``; :mod:`~h2r_eval.policies.dp`
and :mod:`~h2r_eval.policies.act` each contribute a :class:`ChunkedConfig` subclass saying how its
lerobot policy is configured. What reaches the policy depends on ``mode`` and ``inputs``:

* ``frozen`` + ``pooled`` (default): the cached pooled features (cameras concatenated) enter as
  ``observation.environment_state`` beside proprioception as ``observation.state``; no image
  backbone runs and training touches no pixels.
* ``frozen`` + ``tokens`` (ACT): the cached spatial tokens of each camera enter as an image feature
  ``observation.images.<camera>`` laid out as a ``(D, g, g)`` grid; ACT's ResNet backbone is replaced
  by the identity and its 1x1 input projection takes ``D`` channels, so ACT attends over the
  encoder's tokens with its own 2-D sine position embeddings.
* ``finetune``: pixels enter as ``observation.images.<camera>`` (float ``[0, 1]``, lerobot's layout)
  and the encoder runs inside the policy with gradients (sized for GPUs).

Features, tokens and proprioception are standardised with the demo statistics; actions are already
in ``[-1, 1]`` (the env contract), DP's sample range, so they are used as they are. Trained policies
are saved with lerobot's ``save_pretrained`` plus our card (which encoder produced the inputs, the
standardisation statistics, the settings) and loaded with lerobot's ``from_pretrained`` when no
module is swapped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch

from h2r_base.devices import DEVICES, resolve_device
from h2r_base.errors import ConfigError
from h2r_eval.policies.base import Actor, PolicyConfig, PolicySpec, TrainContext, write_card
from h2r_eval.policies.lerobot_adapter import load_weights
from h2r_eval.policies.lerobot_modules import frames_to_float, tokens_to_grid
from h2r_eval.policies.sample_windows import TrainingFrames, demo_norms
from h2r_eval.policies.training import Standardiser, gradient_steps, run_epochs

MODES = ("frozen", "finetune")
INPUTS = ("pooled", "tokens")


@dataclass(frozen=True)
class ChunkedConfig(PolicyConfig):
    """Settings shared by DP and ACT. Subclasses add their own and say how lerobot builds them."""

    epochs: int = 20
    """Passes over the demo frames."""
    batch_size: int = 64
    """Samples per gradient step."""
    mode: str = "frozen"
    """``frozen`` (cached encoder outputs) or ``finetune`` (the encoder trains inside the policy)."""
    inputs: str = "pooled"
    """Frozen mode: ``pooled`` vectors or spatial ``tokens`` (for policies that take them)."""
    device: str = "auto"
    """Where the policy trains and runs: ``cpu``, ``cuda`` or ``auto`` (CUDA when available)."""
    lr: float | None = None
    """AdamW learning rate; ``None``: lerobot's default for the policy (DP 1e-4, ACT 1e-5)."""
    normalize_actions: bool = True
    """Train on demo actions scaled as lerobot's processor scales them (DP: each dimension's range onto
    ``[-1, 1]``; ACT: mean / std) and scale the policy's outputs back. lerobot's policies do not scale
    actions themselves; its training pipeline does, and without it DP's clipped ``[-1, 1]`` samples
    drown small action dimensions (rotations of ~0.01) in denoising error. ``False``: raw actions."""

    #: Whether spatial tokens can feed this policy.
    takes_tokens = False
    #: lerobot's ``normalization_mapping["ACTION"]`` for this policy (``min_max`` or ``mean_std``).
    action_normalization = "mean_std"

    @property
    def torch_device(self) -> str:
        return resolve_device("auto") if self.device == "auto" else self.device

    @property
    def reads(self) -> str:
        if self.mode == "finetune":
            return "pixels"
        return "tokens" if self.inputs == "tokens" else "features"

    @property
    def swaps_modules(self) -> bool:
        """Whether a module of lerobot's policy is replaced (then lerobot cannot rebuild it alone)."""
        return self.reads != "features"

    def validate(self) -> ChunkedConfig:
        if self.mode not in MODES:
            raise ConfigError(f"mode must be one of {', '.join(MODES)}, got '{self.mode}'")
        if self.inputs not in INPUTS:
            raise ConfigError(f"inputs must be one of {', '.join(INPUTS)}, got '{self.inputs}'")
        if self.inputs == "tokens" and not self.takes_tokens:
            raise ConfigError("spatial tokens feed ACT only; Diffusion Policy conditions on pooled vectors")
        if self.device not in DEVICES:
            raise ConfigError(f"device must be auto, cpu or cuda, got '{self.device}'")
        if self.device == "cuda" and not torch.cuda.is_available():
            raise ConfigError("device cuda requested but torch sees no CUDA device")
        if self.epochs < 0 or self.batch_size < 1 or (self.lr is not None and not 0 < self.lr <= 1):
            raise ConfigError("epochs must be >= 0, batch_size >= 1 and 0 < lr <= 1")
        return self

    # --- what each policy says about itself ------------------------------------------------------
    @property
    def n_obs(self) -> int:
        """Observation steps per sample."""
        raise NotImplementedError

    @property
    def horizon_steps(self) -> int:
        """Actions predicted per sample."""
        raise NotImplementedError

    @property
    def obs_time_axis(self) -> bool:
        """Whether lerobot's batches keep an observation-time axis."""
        raise NotImplementedError

    def lerobot_classes(self) -> tuple[Any, Any]:
        """lerobot's ``(<Name>Config, <Name>Policy)``."""
        raise NotImplementedError

    def lerobot_kwargs(self, encoder_dim: int) -> dict[str, Any]:
        """The policy-specific keyword arguments of lerobot's config."""
        raise NotImplementedError

    def install_encoder(self, policy, conf, encoder) -> None:
        """Fine-tuning: put the encoder's network into lerobot's ``policy``."""
        raise NotImplementedError

    def install_token_grid(self, policy, conf, width: int) -> None:
        """Cached tokens: make lerobot's ``policy`` read ``(B, width, g, g)`` grids (``takes_tokens`` only)."""
        raise NotImplementedError

    def needs_observation(self, policy) -> bool:
        """Whether lerobot's ``policy`` reads the coming step's observation (from its queues)."""
        raise NotImplementedError

    def chunk_noise(self, policy, generators: list) -> Any:
        """The initial noise of the chunk the coming ``select_action`` plans, one row per slot from
        that slot's generator, or ``None`` (a policy that does not sample, or no chunk planned now)."""
        return None

    def restartable(self, policy) -> bool:
        """Whether lerobot's ``policy`` plans a new chunk for the whole batch at the coming step, so a
        slot can start a new episode there."""
        raise NotImplementedError


def input_features(cfg: ChunkedConfig, *, state_dim: int, cameras: tuple[str, ...], feat_dim: int = 0,
                   token_grid: tuple[int, int] | None = None, image_size: int = 0) -> dict:
    """lerobot ``input_features`` for the mode: env state (pooled), token grids or images per camera."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    feats = {"observation.state": PolicyFeature(FeatureType.STATE, (state_dim,))}
    if cfg.reads == "pixels":
        for cam in cameras:
            feats[f"observation.images.{cam}"] = PolicyFeature(FeatureType.VISUAL, (3, image_size, image_size))
    elif cfg.reads == "tokens":
        if token_grid is None:
            raise ConfigError("inputs=tokens needs the encoder's token grid")
        d, g = token_grid
        for cam in cameras:
            feats[f"observation.images.{cam}"] = PolicyFeature(FeatureType.VISUAL, (d, g, g))
    else:
        feats["observation.environment_state"] = PolicyFeature(FeatureType.ENV, (feat_dim,))
    return feats


def lerobot_config(cfg: ChunkedConfig, inputs: dict, action_dim: int, encoder_dim: int = 0, device: str | None = None):
    """lerobot's config for ``cfg`` (no pretrained backbone, nothing downloaded), on ``device`` (default:
    ``cfg``'s)."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    conf_cls, _ = cfg.lerobot_classes()
    outputs = {"action": PolicyFeature(FeatureType.ACTION, (action_dim,))}
    return conf_cls(input_features=inputs, output_features=outputs, device=device or cfg.torch_device,
                    pretrained_backbone_weights=None, **cfg.lerobot_kwargs(encoder_dim))


def instantiate(cfg: ChunkedConfig, conf, encoder=None):
    """lerobot's policy from ``conf``, with the modules of our mode swapped in."""
    _, pol_cls = cfg.lerobot_classes()
    policy = pol_cls(conf)
    if cfg.reads == "pixels":
        if encoder is None:
            raise ConfigError("fine-tuning needs the encoder whose network goes inside the policy")
        cfg.install_encoder(policy, conf, encoder)
    elif cfg.reads == "tokens":
        cfg.install_token_grid(policy, conf, next(iter(conf.image_features.values())).shape[0])
    return policy


# --- training --------------------------------------------------------------------------------------
def train_chunked(name: str, episodes: list[dict], cfg: ChunkedConfig, seed: int,
                  context: TrainContext = TrainContext()) -> ChunkedActor:  # noqa: B008  (frozen)
    """Train lerobot's policy for ``cfg`` on demo episodes (see :class:`~h2r_eval.policies.sample_windows.TrainingFrames`).

    ``context.encoder`` is needed for ``finetune`` (its network trains inside the policy) and
    recorded in the actor's card either way.
    """
    cfg.validate()
    # the run's --device where the policy's own setting is auto (the card keeps auto: it loads anywhere)
    where = context.device if cfg.device == "auto" else cfg.torch_device
    encoder = context.encoder
    norms = demo_norms(episodes, cfg.action_normalization if cfg.normalize_actions else None)
    data = TrainingFrames(episodes, cfg, norms)
    cameras = tuple(episodes[0].get("tokens") or episodes[0].get("pixels") or context.cameras or ())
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
        conf = lerobot_config(cfg, inputs, data.actions.shape[1], encoder.dim if encoder is not None else 0, where)
        device = torch.device(where)
        policy = instantiate(cfg, conf, encoder).to(device)
        gen = torch.Generator().manual_seed(seed)
        opt = torch.optim.AdamW(policy.get_optim_params(), lr=cfg.lr or policy.config.optimizer_lr,
                                weight_decay=policy.config.optimizer_weight_decay)

        def step(idx: torch.Tensor) -> float:
            batch = {k: v.to(device, non_blocking=True) for k, v in data.batch(idx).items()}
            loss, _ = policy.forward(batch)
            opt.zero_grad()
            loss.backward()
            opt.step()
            return loss.detach().item()

        card = {"encoder": encoder.describe() if encoder is not None else None, "cameras": list(cameras)}

        def checkpoint(epoch: int) -> None:
            # the snapshot is evaluated while training pauses; its sampling runs under its own seeds
            assert context.on_checkpoint is not None  # run_epochs calls it only when given
            policy.eval()
            context.on_checkpoint(ChunkedActor(name, policy, cfg, norms, card), epoch)
            policy.train()

        policy.train()
        losses = run_epochs(len(data), step, epochs=cfg.epochs, batch_size=cfg.batch_size, generator=gen,
                            progress=context.progress, desc=context.desc, every=context.checkpoint_every,
                            on_checkpoint=checkpoint if context.on_checkpoint is not None else None)
    policy.eval()
    actor = ChunkedActor(name, policy, cfg, norms, card, losses=losses)
    actor.gradient_steps = gradient_steps(len(data), epochs=cfg.epochs, batch_size=cfg.batch_size)
    return actor


class ChunkedActor(Actor):
    """Steps a lerobot policy for a lockstep batch of envs.

    lerobot's ``select_action`` keeps batched observation / action queues, so the batch size is kept
    fixed for a whole wave: envs that finished keep their last inputs and their actions are dropped.

    The runner asks :meth:`needs_observation` before each step and renders / encodes only when the
    policy will read that observation (the config says when, from lerobot's queues). On the other
    steps ``act`` gets ``None`` and lerobot's queues receive the previous inputs, which drop out
    before the next chunk is planned -- the actions are exactly those of encoding every step (tested).
    """

    def __init__(self, name: str, policy, cfg: ChunkedConfig, norms: dict[str, Standardiser],
                 card: dict[str, Any], *, losses: list[float] | None = None):
        self.name, self.policy, self.cfg, self.norms, self.card = name, policy, cfg, norms, card
        self.losses = list(losses or [])
        self._device = next(policy.parameters()).device
        self.reads = cfg.reads
        self.cameras = tuple(card.get("cameras") or ())
        self._last: dict[str, np.ndarray] = {}

    def reset(self, n: int) -> None:
        self.policy.reset()
        self._n, self._last, self._fresh = n, {}, list[int]()
        self._generators: list[torch.Generator | None] = [None] * n

    def seed_episodes(self, slots: Sequence[int], seeds: Sequence[int]) -> None:
        for slot, seed in zip(slots, seeds):
            self._generators[slot] = torch.Generator().manual_seed(int(seed))

    def can_restart(self) -> bool:
        # at a chunk boundary (the next call plans a chunk for the whole batch); temporal ensembling
        # blends every slot's chunks in one running state, so it runs whole waves
        return self.cfg.restartable(self.policy)

    def restart(self, slots: Sequence[int]) -> None:
        self._fresh = sorted(set(self._fresh) | set(slots))

    def needs_observation(self) -> bool:
        return self.cfg.needs_observation(self.policy)

    def _inputs(self, obs, agent_pos: np.ndarray) -> dict[str, np.ndarray]:
        x = {"observation.state": self.norms["state"](agent_pos)}
        if obs is None:
            return x
        if self.reads == "features":
            x["observation.environment_state"] = self.norms["features"](np.asarray(obs))
        elif self.reads == "tokens":
            for cam in self.cameras:
                x[f"observation.images.{cam}"] = self.norms["tokens"](obs[cam])
        else:
            for cam in self.cameras:
                x[f"observation.images.{cam}"] = obs[cam]
        return x

    def act(self, slots, obs, agent_pos: np.ndarray) -> np.ndarray:
        for key, value in self._inputs(obs, agent_pos).items():
            if key not in self._last:
                self._last[key] = np.repeat(value[:1], self._n, 0)
            self._last[key][slots] = value
        batch = {}
        for key, value in self._last.items():
            # a copy: lerobot's observation queues keep this step's tensors, and ``_last`` is
            # overwritten next step (sharing its memory made DP's two observations both the latest)
            t = torch.from_numpy(value.copy())
            if self.reads == "tokens" and key.startswith("observation.images."):
                t = tokens_to_grid(t)
            elif self.reads == "pixels" and key.startswith("observation.images."):
                t = frames_to_float(t)
            batch[key] = t.to(self._device)
        if self._fresh:
            self._start_history(batch)
        noise = self.cfg.chunk_noise(self.policy, getattr(self, "_generators", [None] * self._n))
        with torch.inference_mode():
            if noise is None:
                actions = self.policy.select_action(batch)
            else:
                actions = self.policy.select_action(batch, noise=noise.to(self._device))
        actions = actions.cpu().numpy()[slots]
        return self.norms["action"].inverse(actions) if "action" in self.norms else actions

    def _start_history(self, batch: dict[str, torch.Tensor]) -> None:
        """Restarted slots: their earlier steps in lerobot's observation queues become this first
        observation, as lerobot fills a new episode's queue (``populate_queues``)."""
        fresh, self._fresh = self._fresh, []
        queues = getattr(self.policy, "_queues", None) or {}
        image_keys = list(getattr(self.policy.config, "image_features", None) or ())
        for key, queue in queues.items():
            if key == "action" or not queue:
                continue
            if key in batch:
                value = batch[key]
            elif key == "observation.images" and image_keys:  # DP stacks its cameras into one key
                value = torch.stack([batch[k] for k in image_keys], dim=-4)
            else:
                continue
            for entry in queue:
                entry[fresh] = value[fresh].to(entry.device)

    def save(self, path: str | Path) -> Path:
        """lerobot's ``save_pretrained`` plus the card (encoder, statistics, settings)."""
        path = Path(path)
        self.policy.save_pretrained(path)
        return write_card(path, self.name, self.cfg, **self.card,
                          norms={k: v.as_dict() for k, v in self.norms.items()})


def load_chunked(spec: PolicySpec, path: Path, card: dict, encoder=None) -> ChunkedActor:
    """Load a policy :meth:`ChunkedActor.save` wrote.

    Pooled frozen policies load through lerobot's ``from_pretrained``; policies with swapped modules
    (tokens, fine-tuning) are rebuilt the same way and filled with lerobot's safetensors loader
    (strict). Fine-tuned policies rebuild the encoder's architecture from ``encoder`` or, if not given,
    from the card's encoder name.
    """
    from lerobot.configs.policies import PreTrainedConfig

    cfg = cast(ChunkedConfig, spec.make_config((card["config"], True)))
    _, pol_cls = cfg.lerobot_classes()
    conf = PreTrainedConfig.from_pretrained(path)
    conf.device = cfg.torch_device  # a policy trained on a GPU loads on a CPU-only machine too
    if not cfg.swaps_modules:
        policy = pol_cls.from_pretrained(path, config=conf, strict=True)
    else:
        if cfg.reads == "pixels" and encoder is None:
            import encoders

            info = card["encoder"]
            encoder = encoders.make(info["name"], input_size=info["input_size"])
        policy = load_weights(pol_cls, instantiate(cfg, conf, encoder).to(conf.device), str(path / "model.safetensors"),
                              conf.device)
    policy.eval()
    norms = {k: Standardiser.from_dict(v) for k, v in card["norms"].items()}
    return ChunkedActor(spec.name, policy, cfg, norms, {"encoder": card["encoder"], "cameras": card["cameras"]})


def chunked_policy(name: str, config: type[ChunkedConfig], summary: str) -> PolicySpec:
    """The registration of a lerobot chunked policy whose settings are ``config``."""
    spec: PolicySpec

    def train(episodes, cfg, seed, context):
        return train_chunked(name, episodes, cfg, seed, context)

    def load(path, card, encoder=None):
        return load_chunked(spec, path, card, encoder)

    spec = PolicySpec(name, config, train, load, summary=summary, family="chunked")
    return spec
