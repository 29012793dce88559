"""The pre-training loop shared by MAE and R3M: data, resumable state, safetensors output and a card.

Outputs in ``out_dir``:

* ``encoder.safetensors`` -- the encoder alone, in timm / torchvision naming;
* ``card.toml`` -- an encoder card pointing at it (``encoders.make("<out>/card.toml")`` loads it);
* ``train_state.pt`` -- model, optimiser, step and RNG states, rewritten every ``save_every`` steps
  and read back (``weights_only=True``) when the same command runs again: a killed run resumes;
* ``report.json`` -- the recipe, loss curve and (MAE) held-out reconstruction loss at random init
  and after training.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from encoders.architectures import build_network
from encoders.base import IMAGENET_MEAN, IMAGENET_STD
from encoders.checkpoints import record_sha256
from encoders.pretrain.data import Video
from encoders.pretrain.presets import PretrainPreset
from h2r_base.devices import device_name, resolve_device
from h2r_base.errors import ConfigError
from h2r_base.progress import progress_bar
from h2r_base.storage import atomic_write, atomic_write_json, atomic_write_text

HELDOUT_MASK_SEED = 12345


def _normalise(x_uint8: torch.Tensor) -> torch.Tensor:
    x = x_uint8.permute(0, 3, 1, 2).float().div_(255.0)
    mean = torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)
    return (x - mean) / std


def random_resized_crop(x: torch.Tensor, size: int, min_scale: float, gen: torch.Generator) -> torch.Tensor:
    """MAE's augmentation on a batch ``(B, 3, H, W)``: random resized crop + horizontal flip."""
    out = []
    h, w = x.shape[-2:]
    for img in x:
        scale = min_scale + (1 - min_scale) * float(torch.rand((), generator=gen))
        ratio = math.exp(math.log(3 / 4) + (math.log(4 / 3) - math.log(3 / 4)) * float(torch.rand((), generator=gen)))
        ch = min(h, int(round(math.sqrt(scale * h * w / ratio))))
        cw = min(w, int(round(math.sqrt(scale * h * w * ratio))))
        top = int(torch.randint(0, h - ch + 1, (), generator=gen))
        left = int(torch.randint(0, w - cw + 1, (), generator=gen))
        crop = img[:, top : top + ch, left : left + cw].unsqueeze(0)
        crop = F.interpolate(crop, size=(size, size), mode="bilinear", align_corners=False, antialias=True)
        if float(torch.rand((), generator=gen)) < 0.5:
            crop = crop.flip(-1)
        out.append(crop)
    return torch.cat(out)


def _lr_at(step: int, preset: PretrainPreset, total: int) -> float:
    if step < preset.warmup_steps:
        return preset.lr * (step + 1) / preset.warmup_steps
    if preset.method == "r3m":
        return preset.lr
    progress = (step - preset.warmup_steps) / max(1, total - preset.warmup_steps)
    return preset.lr * 0.5 * (1 + math.cos(math.pi * progress))


class Pretrainer:
    """Builds the model for a preset and trains it on videos, resuming from ``out_dir`` if possible."""

    def __init__(self, preset: PretrainPreset, videos: list[Video], out_dir: Path, *, heldout: list[Video] | None = None,
                 text_encoder=None, progress: bool = True, device: str | None = None):
        self.preset, self.out_dir, self.progress = preset, Path(out_dir), progress
        self.device = resolve_device(device)  # None: $H2R_DEVICE, else CUDA when torch sees it
        self.text = text_encoder
        self.videos, self.heldout = videos, heldout or []
        arch_kwargs = dict(preset.arch_kwargs)
        if preset.architecture.startswith("timm:"):
            arch_kwargs["img_size"] = preset.image_size
        self.arch_kwargs = arch_kwargs
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(preset.seed)
            encoder, _, dim = build_network(preset.architecture, arch_kwargs)
            self.encoder, self.dim = encoder, dim
            if preset.method == "mae":
                if not preset.architecture.startswith("timm:"):
                    raise ConfigError("MAE pre-training needs a ViT architecture (timm:...)")
                from encoders.pretrain.mae import MaskedAutoencoder

                self.model = MaskedAutoencoder(encoder, decoder_dim=preset.decoder_dim, decoder_depth=preset.decoder_depth,
                                               decoder_heads=preset.decoder_heads, norm_pix_loss=preset.norm_pix_loss)
            else:
                from encoders.pretrain.r3m import R3MObjective

                self.model = R3MObjective(encoder, dim, text_encoder.dim, hidden=preset.r3m_hidden)
        self.model.to(self.device)
        params = [p for p in self.model.parameters() if p.requires_grad]
        if preset.method == "mae":
            self.opt = torch.optim.AdamW(params, lr=preset.lr, betas=(0.9, 0.95), weight_decay=preset.weight_decay)
        else:
            self.opt = torch.optim.Adam(params, lr=preset.lr)
        self.frames: Any = np.concatenate([v.frames for v in videos]) if preset.method == "mae" else None
        self.total_steps = preset.steps or max(1, math.ceil((preset.epochs or 0) * len(self.frames or ()) / preset.batch_size))
        self.step, self.losses = 0, list[float]()
        self.gen = torch.Generator().manual_seed(preset.seed)
        self.rng = np.random.default_rng(preset.seed)
        self.report: dict[str, Any] = {"preset": preset.as_dict(), "videos": len(videos), "heldout_videos": len(self.heldout),
                                       "device": device_name(self.device)}
        if preset.method == "r3m":
            self.report["text_encoder"] = text_encoder.name
        self._lang_cache: dict[str, torch.Tensor] = {}

    # --- state ---------------------------------------------------------------------------------
    @property
    def state_path(self) -> Path:
        return self.out_dir / "train_state.pt"

    def _save_state(self) -> None:
        state = {"model": self.model.state_dict(), "optimizer": self.opt.state_dict(), "step": self.step,
                 "losses": self.losses, "torch_rng": self.gen.get_state(),
                 "numpy_rng": json.dumps(self.rng.bit_generator.state), "report": json.dumps(self.report)}
        atomic_write(self.state_path, lambda f: torch.save(state, f))

    def _load_state(self) -> bool:
        if not self.state_path.exists():
            return False
        state = torch.load(self.state_path, map_location="cpu", weights_only=True)
        self.model.load_state_dict(state["model"])
        self.opt.load_state_dict(state["optimizer"])
        self.step, self.losses = int(state["step"]), list(state["losses"])
        self.gen.set_state(state["torch_rng"])
        self.rng.bit_generator.state = json.loads(state["numpy_rng"])
        self.report = json.loads(state["report"])
        return True

    # --- batches -------------------------------------------------------------------------------
    def _mae_batch(self) -> torch.Tensor:
        idx = torch.randint(0, len(self.frames), (self.preset.batch_size,), generator=self.gen).numpy()
        x = _normalise(torch.from_numpy(self.frames[idx]))
        return random_resized_crop(x, self.preset.image_size, self.preset.crop_min_scale, self.gen).to(self.device)

    def _lang(self, labels: list[str]) -> torch.Tensor:
        missing = [s for s in set(labels) if s not in self._lang_cache]
        if missing:
            for s, e in zip(missing, self.text(missing)):
                self._lang_cache[s] = e
        return torch.stack([self._lang_cache[s] for s in labels])

    def _r3m_batch(self):
        from encoders.pretrain.r3m import sample_five

        lengths = np.array([len(v.frames) for v in self.videos])
        vids, idx = sample_five(lengths, self.preset.batch_size, self.rng)
        frames = np.stack([self.videos[v].frames[i] for v, i in zip(vids, idx)])  # (B, 5, S, S, 3)
        b = frames.shape[0]
        x = _normalise(torch.from_numpy(frames.reshape(b * 5, *frames.shape[2:]))).reshape(b, 5, 3, *frames.shape[2:4])
        labels = [self.videos[v].label for v in vids]
        return (x.to(self.device), self._lang(labels).to(self.device),
                torch.tensor([bool(s) for s in labels], device=self.device))

    # --- evaluation ----------------------------------------------------------------------------
    @torch.no_grad()
    def heldout_loss(self) -> float | None:
        """MAE loss on every held-out frame with fixed masks (same masks for every call)."""
        if self.preset.method != "mae" or not self.heldout:
            return None
        frames = np.concatenate([v.frames for v in self.heldout])
        gen = torch.Generator().manual_seed(HELDOUT_MASK_SEED)
        self.model.eval()
        total, n = 0.0, 0
        for i in range(0, len(frames), 128):
            x = _normalise(torch.from_numpy(frames[i : i + 128])).to(self.device)
            loss, _, _ = self.model(x, self.preset.mask_ratio, generator=gen)
            total += float(loss) * len(x)
            n += len(x)
        self.model.train()
        return total / n

    # --- the loop ------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        resumed = self._load_state()
        if not resumed:
            self.report["heldout_loss_init"] = self.heldout_loss()
        self.report["resumed_at_step"] = self.step if resumed else None
        self.model.train()
        t0 = time.perf_counter()
        bar = progress_bar(total=self.total_steps, initial=self.step, desc=f"pretrain {self.preset.method} {self.preset.name}",
                           unit="step", enabled=self.progress, leave=True)
        while self.step < self.total_steps:
            for group in self.opt.param_groups:
                group["lr"] = _lr_at(self.step, self.preset, self.total_steps)
            if self.preset.method == "mae":
                loss, _, _ = self.model(self._mae_batch(), self.preset.mask_ratio, generator=self.gen)
            else:
                frames, lang, has_label = self._r3m_batch()
                loss, _ = self.model(frames, lang, has_label, generator=self.gen)
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            self.losses.append(loss.item())
            self.step += 1
            bar.update(1)
            bar.set_postfix(loss=f"{self.losses[-1]:.4f}")
            if self.step % self.preset.save_every == 0 or self.step == self.total_steps:
                self._save_state()
        bar.close()
        self.report["train_seconds_this_run"] = round(time.perf_counter() - t0, 1)
        self.report["steps"] = self.step
        self.report["loss_first"] = self.losses[0] if self.losses else None
        self.report["loss_last_mean"] = float(np.mean(self.losses[-max(1, len(self.losses) // 20):])) if self.losses else None
        self.report["heldout_loss_final"] = self.heldout_loss()
        return self.report

    def write_outputs(self, name: str) -> Path:
        """``encoder.safetensors``, ``card.toml`` and ``report.json`` in ``out_dir``; returns the card path."""
        from safetensors.torch import save

        weights = self.out_dir / "encoder.safetensors"
        tensors = {k: v.detach().cpu().contiguous() for k, v in self.encoder.state_dict().items()}
        atomic_write(weights, lambda f: f.write(save(tensors)))
        record_sha256(weights)
        fmt = "timm" if self.preset.architecture.startswith("timm:") else "torchvision"
        pooling = "cls" if fmt == "timm" else "avg"
        kwargs = "".join(f"{k} = {json.dumps(v)}\n" for k, v in self.arch_kwargs.items())
        card = (
            f'name = "{name}"\n'
            f'description = "{self.preset.method.upper()} pre-trained by h2r-eval pretrain (preset {self.preset.name})"\n'
            f'architecture = "{self.preset.architecture}"\nformat = "{fmt}"\n'
            f"weights_file = {json.dumps(str(weights.resolve()))}\n"
            f'source = "h2r-eval pretrain --method {self.preset.method} --preset {self.preset.name}"\n'
            f"input_size = {self.preset.image_size}\npooling = \"{pooling}\"\n"
            f'pretraining = "{self.preset.method}, {self.report["videos"]} videos, {self.step} steps"\n'
            + (f"\n[arch_kwargs]\n{kwargs}" if kwargs else "")
        )
        atomic_write_text(self.out_dir / "card.toml", card)
        atomic_write_json(self.out_dir / "report.json", self.report)
        return self.out_dir / "card.toml"
