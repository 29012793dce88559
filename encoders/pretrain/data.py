"""Pre-training inputs: frame folders or video files, with optional labels.

Accepted sources:

* ``DIR/<video_id>/*.png|jpg|jpeg`` -- one folder of frames per video (sorted by name);
* ``DIR/<video_id>.mp4|webm|avi|mkv`` -- one video file per video (decoded with OpenCV).

Any other source (the h2r harness's demo store, for one) is turned into :class:`Video` objects by its
owner and handed to the trainer directly.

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

from h2r_base.errors import ConfigError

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


def square_frames(frames: np.ndarray, size: int) -> np.ndarray:
    """uint8 ``(T, H, W, 3)`` centre-cropped to squares and resized to ``(T, size, size, 3)``."""
    if frames.shape[1:3] == (size, size):
        return frames
    return np.stack([_square(f, size) for f in frames])


def load_videos(source: str | Path, *, image_size: int, labels: str | Path | None = None,
                min_frames: int = 1) -> list[Video]:
    """Every video under ``source`` as square uint8 frames of side ``image_size``.

    Raises:
        ConfigError: a missing source or one with no usable video.
    """
    root = Path(source)
    if not root.exists():
        raise ConfigError(f"pre-training data not found: {root}")
    names = read_labels(labels)
    videos: list[Video] = []
    if root.is_dir():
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
    return usable(videos, min_frames, where=str(root))


def usable(videos: list[Video], min_frames: int, *, where: str) -> list[Video]:
    """The videos with at least ``min_frames`` frames; none is a :class:`ConfigError` naming ``where``."""
    videos = [v for v in videos if len(v.frames) >= min_frames]
    if not videos:
        raise ConfigError(f"no usable videos under {where} (need videos of >= {min_frames} frames: folders of "
                          f"{'/'.join(IMAGE_SUFFIXES)} frames or {'/'.join(VIDEO_SUFFIXES)} files)")
    return videos
