"""Pre-training inputs: frame folders, video files or the h2r demo store, with optional labels.

Accepted ``--data``:

* ``DIR/<video_id>/*.png|jpg|jpeg`` -- one folder of frames per video (sorted by name);
* ``DIR/<video_id>.mp4|webm|avi|mkv`` -- one video file per video (decoded with OpenCV);
* an h2r demo-store entry (a folder with ``meta.json`` and ``episode_*.npz``) or any folder holding
  such entries (e.g. ``$H2R_HOME/demos``): each episode is a video, the task instruction its label.

Labels (for R3M's language objective): ``--labels FILE`` -- SSv2's label JSON (a list of
``{"id", "label", ...}``) or a plain ``{"<video_id>": "<text>"}`` object. Videos without a label get
``""``, which R3M masks out of the language loss.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from h2r_envs.errors import ConfigError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
VIDEO_SUFFIXES = (".mp4", ".webm", ".avi", ".mkv")


@dataclass
class Video:
    """One video: uint8 frames ``(T, S, S, 3)`` and its label."""

    id: str
    frames: np.ndarray
    label: str = ""


def _square(frame: np.ndarray, size: int) -> np.ndarray:
    h, w = frame.shape[:2]
    side = min(h, w)
    top, left = (h - side) // 2, (w - side) // 2
    crop = frame[top : top + side, left : left + side]
    if side == size:
        return np.ascontiguousarray(crop)
    return cv2.resize(crop, (size, size), interpolation=cv2.INTER_AREA)


def read_labels(path: str | Path | None) -> dict[str, str]:
    """``video_id -> text`` from SSv2's label JSON or a plain mapping."""
    if path is None:
        return {}
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ConfigError(f"labels file {path}: {err}") from None
    if isinstance(data, list):
        return {str(d["id"]): str(d.get("label", d.get("template", ""))) for d in data if "id" in d}
    if isinstance(data, dict):
        return {str(k): str(v) for k, v in data.items()}
    raise ConfigError(f"labels file {path}: expected SSv2's list of {{id, label}} or an {{id: text}} object")


def _demo_entries(root: Path) -> list[Path]:
    if (root / "meta.json").exists():
        return [root]
    return sorted(p.parent for p in root.rglob("meta.json"))


def _load_demo_entry(entry: Path, size: int, seeds: set[int] | None) -> list[Video]:
    from h2r_envs.specs import get_spec

    meta = json.loads((entry / "meta.json").read_text())
    camera = meta["cameras"][0]
    label = get_spec(meta["env_id"]).instruction
    out = []
    for path in sorted(entry.glob("episode_*.npz")):
        seed = int(path.stem.split("_")[1])
        if seeds is not None and seed not in seeds:
            continue
        with np.load(path, allow_pickle=False) as z:
            frames = z[f"pixels/{camera}"]
        if frames.shape[1] != size:
            frames = np.stack([_square(f, size) for f in frames])
        out.append(Video(f"{meta['env_id']}/{seed}", frames, label))
    return out


def load_videos(source: str | Path, *, image_size: int, labels: str | Path | None = None,
                demo_seeds: set[int] | None = None, min_frames: int = 1) -> list[Video]:
    """Every video under ``source`` as square uint8 frames of side ``image_size``.

    Raises:
        ConfigError: a missing source or one with no usable video.
    """
    root = Path(source)
    if not root.exists():
        raise ConfigError(f"pre-training data not found: {root}")
    names = read_labels(labels)
    videos: list[Video] = []
    entries = _demo_entries(root) if root.is_dir() else []
    if entries:
        for entry in entries:
            videos += _load_demo_entry(entry, image_size, demo_seeds)
    elif root.is_dir():
        for item in sorted(root.iterdir()):
            if item.is_dir():
                files = sorted(p for p in item.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
                frames = [cv2.cvtColor(cv2.imread(str(p), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB) for p in files]
            elif item.suffix.lower() in VIDEO_SUFFIXES:
                cap = cv2.VideoCapture(str(item))
                frames = []
                while True:
                    ok, frame = cap.read()
                    if not ok:
                        break
                    frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
                cap.release()
            else:
                continue
            if frames:
                vid = item.name if item.is_dir() else item.stem
                videos.append(Video(vid, np.stack([_square(f, image_size) for f in frames]), names.get(vid, "")))
    videos = [v for v in videos if len(v.frames) >= min_frames]
    if not videos:
        raise ConfigError(f"no usable videos under {root} (need folders of {'/'.join(IMAGE_SUFFIXES)} frames, "
                          f"{'/'.join(VIDEO_SUFFIXES)} files, or h2r demo-store entries with >= {min_frames} frames)")
    return videos
