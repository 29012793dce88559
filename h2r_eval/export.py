"""Export a demo set to lerobot's ``LeRobotDataset`` (images stored as PNG frames, lossless)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import ConfigError
from h2r_base.progress import progress_bar
from h2r_eval.data import DemoSet


def lerobot_features(demo_set: DemoSet, first) -> dict:
    """The ``features`` dict of the exported dataset, from the set's first episode."""
    features: dict[str, dict[str, Any]] = {
        f"observation.images.{cam}": {
            "dtype": "image",
            "shape": tuple(frames.shape[1:]),
            "names": ["height", "width", "channel"],
        }
        for cam, frames in first.pixels.items()
    }
    features["observation.state"] = {"dtype": "float32", "shape": (first.agent_pos.shape[1],), "names": None}
    features["observation.environment_state"] = {"dtype": "float32", "shape": (first.state.shape[1],), "names": None}
    features["action"] = {"dtype": "float32", "shape": (first.actions.shape[1],), "names": None}
    features["next.reward"] = {"dtype": "float32", "shape": (1,), "names": None}
    features["next.success"] = {"dtype": "bool", "shape": (1,), "names": None}
    return features


def export_lerobot(demo_set: DemoSet, root: Path, *, repo_id: str | None = None, fps: int = 80, progress: bool = True):
    """Write ``demo_set`` as a LeRobotDataset at ``root`` (which must not exist yet).

    Returns:
        The finalised ``LeRobotDataset``.
    """
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from h2r_envs import get_spec

    root = Path(root)
    if root.exists():
        raise ConfigError(f"export target {root} already exists; choose a new directory")
    seeds = demo_set.seeds
    if not seeds:
        raise ConfigError("the demo set is empty")
    first = demo_set.episode(seeds[0])
    task = get_spec(demo_set.env_id).instruction
    ds = LeRobotDataset.create(
        repo_id=repo_id or "h2r/" + demo_set.env_id.split("/", 1)[1],
        fps=fps,
        features=lerobot_features(demo_set, first),
        root=root,
        use_videos=False,
    )
    for ep in progress_bar(demo_set.episodes(), total=len(seeds), desc="export", unit="ep", enabled=progress):
        for t in range(len(ep)):
            frame = {f"observation.images.{c}": v[t] for c, v in ep.pixels.items()}
            frame.update(
                {
                    "observation.state": ep.agent_pos[t],
                    "observation.environment_state": ep.state[t],
                    "action": ep.actions[t],
                    "next.reward": np.array([ep.rewards[t]], np.float32),
                    "next.success": np.array([ep.success[t]], bool),
                    "task": task,
                }
            )
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return ds
