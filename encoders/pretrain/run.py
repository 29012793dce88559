"""The pre-training entry point: a recipe (preset) + videos -> encoder weights, a card and a report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from encoders.pretrain.data import Video, load_videos, usable
from encoders.pretrain.presets import get_pretrain_preset
from encoders.pretrain.text import make_text_encoder
from encoders.pretrain.train import Pretrainer
from h2r_base.errors import ConfigError
from h2r_base.storage import h2r_home


def min_frames(method: str) -> int:
    """Frames a video needs for ``method`` (R3M samples five frames in order from one video)."""
    return 3 if method == "r3m" else 1


def pretrain(method: str, preset_name: str, *, data: str | None = None, videos: list[Video] | None = None,
             heldout: list[Video] | None = None, labels: str | None = None, out_dir: str | Path | None = None,
             name: str | None = None, text_encoder: str | None = None, progress: bool = True,
             **overrides: Any) -> dict[str, Any]:
    """Run (or resume) one pre-training job.

    Args:
        method: ``mae`` or ``r3m``.
        preset_name: A recipe of :mod:`encoders.pretrain.presets`.
        data: Frame folders or video files (see :func:`encoders.pretrain.data.load_videos`).
        videos: The training videos themselves, instead of ``data``.
        heldout: Videos whose MAE reconstruction loss is reported before and after training.
        labels: Labels file for ``data`` (R3M's language objective).
        out_dir: Output folder (default ``$H2R_HOME/pretrain/<method>-<preset>``).
        name: Name written into the output card (default ``<method>-<preset>``).
        text_encoder: R3M: a local Hugging Face model folder (default: hashed bag of words).
        **overrides: Preset fields to change (``steps``, ``batch_size``, ...; ``None`` keeps the preset's).

    Returns:
        The report, with the ``card`` and ``weights`` paths.
    """
    preset = get_pretrain_preset(method, preset_name).with_overrides(**overrides)
    if videos is None:
        if data is None:
            raise ConfigError("--data is required: a folder of frame folders or videos, or an h2r demo store")
        videos = load_videos(data, image_size=preset.image_size, labels=labels, min_frames=min_frames(preset.method))
    else:
        videos = usable(videos, min_frames(preset.method), where="the videos given")
    out = Path(out_dir) if out_dir else h2r_home() / "pretrain" / f"{preset.method}-{preset.name}"
    text = make_text_encoder(text_encoder) if preset.method == "r3m" else None
    trainer = Pretrainer(preset, videos, out, heldout=heldout, text_encoder=text, progress=progress)
    report = trainer.run()
    if report.get("heldout_loss_init"):
        report["heldout_ratio"] = report["heldout_loss_final"] / report["heldout_loss_init"]
    trainer.report = report
    card = trainer.write_outputs(name or f"{preset.method}-{preset.name}")
    return {**report, "card": str(card), "weights": str(out / "encoder.safetensors")}
