"""Entry points behind ``h2r-eval pretrain``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from encoders.checkpoints import record_sha256
from encoders.pretrain.data import load_videos
from encoders.pretrain.presets import PretrainPreset, get_pretrain_preset
from encoders.pretrain.text import make_text_encoder
from encoders.pretrain.train import Pretrainer
from h2r_envs.errors import ConfigError

#: sim-mae-tiny must reconstruct held-out frames at least this much better than at random init.
SIM_MAE_TINY_MAX_RATIO = 0.7


def pretrain(method: str, preset_name: str, *, data: str | None = None, labels: str | None = None,
             out_dir: str | Path | None = None, text_encoder: str | None = None, progress: bool = True,
             **overrides: Any) -> dict[str, Any]:
    """Run (or resume) one pre-training job; returns its report (with ``card`` and ``weights`` paths)."""
    from h2r_eval.storage import h2r_home

    preset = get_pretrain_preset(method, preset_name).with_overrides(**overrides)
    if preset.name == "sim-mae-tiny":
        return build_sim_mae_tiny(preset, progress=progress)
    if data is None:
        raise ConfigError("--data is required: a folder of frame folders or videos, or an h2r demo store")
    out = Path(out_dir) if out_dir else h2r_home() / "pretrain" / f"{preset.method}-{preset.name}"
    min_frames = 3 if preset.method == "r3m" else 1
    videos = load_videos(data, image_size=preset.image_size, labels=labels, min_frames=min_frames)
    trainer = Pretrainer(preset, videos, out, text_encoder=make_text_encoder(text_encoder) if preset.method == "r3m"
                         else None, progress=progress)
    report = trainer.run()
    card = trainer.write_outputs(f"{preset.method}-{preset.name}")
    return {**report, "card": str(card), "weights": str(out / "encoder.safetensors")}


def build_sim_mae_tiny(preset: PretrainPreset, *, progress: bool = True, force: bool = False) -> dict[str, Any]:
    """The default encoder: MAE ViT-tiny on CortexBench expert-demo frames of training seeds.

    Demos of ``train_seeds`` feed training, ``heldout_seeds`` (also training-range seeds, never the
    evaluation seeds ``100000 + i``) measure the held-out reconstruction loss. The weights go to
    ``$H2R_HOME/weights/sim-mae-tiny.safetensors``; a second call returns at once.
    """
    import json

    from encoders.cards import zoo_cards
    from h2r_eval.data import DemoStore
    from h2r_eval.storage import atomic_write, h2r_home
    from h2r_envs.specs import suite_specs

    card = zoo_cards()["sim-mae-tiny"]
    out = h2r_home() / "pretrain" / "sim-mae-tiny"
    report_path = out / "report.json"
    if card.weights_path.is_file() and report_path.exists() and not force:
        return {**json.loads(report_path.read_text()), "cached": True, "weights": str(card.weights_path)}
    spec = preset.demo_data
    seeds = sorted(set(spec["train_seeds"]) | set(spec["heldout_seeds"]))
    store = DemoStore()
    entries = []
    for task in suite_specs(spec["suite"]):
        demo_set, _ = store.record(task.env_id, seeds, cameras=(spec["camera"],), image_size=preset.image_size,
                                   progress=progress)
        entries.append(demo_set.directory)
    videos = [v for e in entries for v in load_videos(e, image_size=preset.image_size, demo_seeds=set(spec["train_seeds"]))]
    heldout = [v for e in entries for v in load_videos(e, image_size=preset.image_size, demo_seeds=set(spec["heldout_seeds"]))]
    trainer = Pretrainer(preset, videos, out, heldout=heldout, progress=progress)
    report = trainer.run()
    ratio = report["heldout_loss_final"] / report["heldout_loss_init"]
    report["heldout_ratio"] = ratio
    report["target_ratio"] = SIM_MAE_TINY_MAX_RATIO
    trainer.report = report
    trainer.write_outputs("sim-mae-tiny")
    atomic_write(card.weights_path, lambda f: f.write((out / "encoder.safetensors").read_bytes()))
    record_sha256(card.weights_path)
    return {**report, "weights": str(card.weights_path)}
