"""Pre-training from the harness's side: demo-store episodes as videos, and the default encoder.

``encoders.pretrain`` trains on videos from frame folders or video files; this module adds the demo
store as a source (each episode is a video of its first camera, the task's instruction its label)
and builds ``sim-mae-tiny``, the default encoder of ``make demo``: MAE ViT-tiny on CortexBench
expert-demo frames.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from encoders.pretrain.data import Video, square_frames
from encoders.pretrain.run import min_frames
from encoders.pretrain.run import pretrain as pretrain_videos
from h2r_base.errors import ConfigError
from h2r_base.storage import atomic_write, atomic_write_json, h2r_home
from h2r_envs.specs import get_spec, suite_specs
from h2r_eval.data import DemoSet, DemoStore

#: sim-mae-tiny must reconstruct held-out frames at least this much better than at random init.
SIM_MAE_TINY_MAX_RATIO = 0.7
#: Its frames: expert demos of training seeds (never the evaluation seeds ``100000 + i``).
SIM_MAE_TINY_DATA: dict[str, Any] = {"suite": "cortexbench", "camera": "corner2", "train_seeds": list(range(16)),
                     "heldout_seeds": [16, 17, 18, 19]}


def demo_entries(root: Path) -> list[DemoSet]:
    """The demo-store entries at ``root`` (an entry itself, or any folder holding entries)."""
    root = Path(root)
    if (root / "meta.json").exists():
        return [DemoSet.from_directory(root)]
    return [DemoSet.from_directory(p.parent) for p in sorted(root.rglob("meta.json"))]


def demo_videos(demo_set: DemoSet, image_size: int, seeds: set[int] | None = None) -> list[Video]:
    """The episodes of ``demo_set`` (optionally only ``seeds``) as videos of its first camera."""
    camera = demo_set.meta["cameras"][0]
    label = get_spec(demo_set.env_id).instruction
    return [Video(f"{demo_set.env_id}/{seed}", square_frames(demo_set.episode(seed).pixels[camera], image_size), label)
            for seed in demo_set.seeds if seeds is None or seed in seeds]


def pretrain(method: str, preset_name: str, *, data: str | None = None, **kwargs: Any) -> dict[str, Any]:
    """``h2r-eval pretrain``: ``data`` may be frame folders, video files or a demo store.

    ``sim-mae-tiny`` builds the default encoder (``data`` is not used). Other keyword arguments go to
    :func:`encoders.pretrain.run.pretrain`.
    """
    if preset_name == "sim-mae-tiny":
        return build_sim_mae_tiny(progress=kwargs.get("progress", True))
    entries = demo_entries(Path(data)) if data is not None and Path(data).is_dir() else []
    if not entries:
        return pretrain_videos(method, preset_name, data=data, **kwargs)
    from encoders.pretrain.presets import get_pretrain_preset

    size = get_pretrain_preset(method, preset_name).with_overrides(image_size=kwargs.get("image_size")).image_size
    videos = [v for e in entries for v in demo_videos(e, size)]
    if not any(len(v.frames) >= min_frames(method) for v in videos):
        raise ConfigError(f"the demo store at {data} holds no episode of >= {min_frames(method)} frames")
    return pretrain_videos(method, preset_name, videos=videos, **kwargs)


def build_sim_mae_tiny(*, progress: bool = True, force: bool = False) -> dict[str, Any]:
    """The default encoder: MAE ViT-tiny on CortexBench expert-demo frames of training seeds.

    Demos of ``train_seeds`` feed training, ``heldout_seeds`` (also training-range seeds, never the
    evaluation seeds ``100000 + i``) measure the held-out reconstruction loss. The weights go to
    ``$H2R_HOME/weights/sim-mae-tiny.safetensors``; a second call returns at once.
    """
    from encoders.cards import zoo_cards
    from encoders.checkpoints import record_sha256
    from encoders.pretrain.presets import get_pretrain_preset

    card = zoo_cards()["sim-mae-tiny"]
    preset = get_pretrain_preset("mae", "sim-mae-tiny")
    out = h2r_home() / "pretrain" / "sim-mae-tiny"
    report_path = out / "report.json"
    if card.weights_path.is_file() and report_path.exists() and not force:
        return {**json.loads(report_path.read_text()), "cached": True, "weights": str(card.weights_path)}
    spec = SIM_MAE_TINY_DATA
    seeds = sorted(set(spec["train_seeds"]) | set(spec["heldout_seeds"]))
    store = DemoStore()
    entries = [store.record(task.env_id, seeds, cameras=(spec["camera"],), image_size=preset.image_size,
                            progress=progress)[0] for task in suite_specs(spec["suite"])]
    size = preset.image_size
    videos = [v for e in entries for v in demo_videos(e, size, set(spec["train_seeds"]))]
    heldout = [v for e in entries for v in demo_videos(e, size, set(spec["heldout_seeds"]))]
    report = pretrain_videos("mae", "sim-mae-tiny", videos=videos, heldout=heldout, out_dir=out, name="sim-mae-tiny",
                             progress=progress)
    report["target_ratio"] = SIM_MAE_TINY_MAX_RATIO
    atomic_write_json(report_path, report)
    atomic_write(card.weights_path, lambda f: f.write((out / "encoder.safetensors").read_bytes()))
    record_sha256(card.weights_path)
    return {**report, "weights": str(card.weights_path)}
