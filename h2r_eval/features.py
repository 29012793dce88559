"""The feature cache: frozen-encoder outputs for every demo frame, computed once.

A cache entry is keyed by everything its values depend on: encoder fingerprint, dataset (the episode
file's sha256), camera, image size, output (``pooled`` or ``tokens``) and augmentation (``none``). Files live
at ``$H2R_HOME/features/<encoder>/<camera>-<size>-<output>-<augmentation>/<episode>.npy``; a second
run with the same inputs loads them and encodes nothing.

Each file has a sidecar ``<episode>.sha256`` with its hash, written with it (or, for a file cached before
sidecars, on its first load). A cached file that does not load, has the wrong shape or dtype, or no
longer matches its hash is named in one line and encoded again: a damaged cache never reaches a policy.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from encoders.base import Encoder
from h2r_base.progress import progress_bar
from h2r_base.storage import atomic_save_npy, atomic_write_text, file_sha256, h2r_home
from h2r_eval import numerics
from h2r_eval.data import DemoSet, Episode

ENCODE_BATCH = 64


class FeatureCache:
    """Encoded demo frames on disk under ``root`` (default ``$H2R_HOME/features``).

    Attributes:
        frames_encoded: Frames this instance actually ran through an encoder (cache misses).
    """

    def __init__(self, root: Path | None = None):
        self.root = Path(root) if root is not None else h2r_home() / "features"
        self.frames_encoded = 0

    def path(self, encoder: Encoder, episode: Episode | str, camera: str, image_size: int, output: str = "pooled",
             augmentation: str = "none") -> Path:
        """The file of ``episode``'s outputs (an :class:`Episode` or its file's sha256, as the index keeps it)."""
        sha = episode if isinstance(episode, str) else episode.sha256
        view = "state" if not encoder.needs_pixels else f"{camera}-{image_size}"
        # portable kernels give other bits, so their features are kept apart (native paths unchanged)
        mode = numerics.mode()
        kernels = "" if not encoder.needs_pixels or mode == numerics.DEFAULT else f"-{mode}"
        return self.root / f"{encoder.fingerprint[:32]}{kernels}" / f"{view}-{output}-{augmentation}" / f"{sha[:32]}.npy"

    def episode_features(self, encoder: Encoder, episode: Episode, camera: str, image_size: int,
                         output: str = "pooled") -> np.ndarray:
        """Features of every frame of one episode, float32 ``(T, D)`` (``(T, N, D)`` for tokens).

        A cached file is memory-mapped read-only: its pages are read when used, and a policy's training
        set holds the only copy in memory.
        """
        if not episode.sha256:
            raise ValueError("episode has no sha256; load it through a DemoSet")
        path = self.path(encoder, episode, camera, image_size, output)
        cached = self.cached(path, len(episode), 3 if output == "tokens" else 2)
        return cached if cached is not None else self.store(encoder, episode, camera, image_size, output)

    def store(self, encoder: Encoder, episode: Episode, camera: str, image_size: int,
              output: str = "pooled") -> np.ndarray:
        """Encode one episode's frames and cache them (file and sidecar hash), whatever is cached now."""
        feats = encode_frames(encoder, episode.pixels.get(camera), episode.state, output=output)
        self.frames_encoded += len(feats)
        path = self.path(encoder, episode, camera, image_size, output)
        atomic_save_npy(path, feats)
        atomic_write_text(_sidecar(path), file_sha256(path) + "\n")
        return feats

    @staticmethod
    def cached(path: Path, length: int, ndim: int = 2) -> np.ndarray | None:
        """The cached file at ``path`` if it is intact (loads; float32 with ``length`` rows and ``ndim``
        axes; matches its sidecar hash); ``None`` if there is none or it is damaged (said in one line)."""
        if not path.exists():
            return None
        try:
            arr = np.load(path, mmap_mode="r", allow_pickle=False)
            problem = None if arr.dtype == np.float32 and arr.ndim == ndim and len(arr) == length else (
                f"shape {arr.shape} {arr.dtype}, expected {length} float32 rows")
        except (OSError, ValueError, EOFError) as err:
            problem = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else 'unreadable'}"
        if problem is None:
            digest, sidecar = file_sha256(path), _sidecar(path)
            if not sidecar.exists():  # cached before sidecars: recorded on first use
                atomic_write_text(sidecar, digest + "\n")
                return arr
            if sidecar.read_text().strip() == digest:
                return arr
            problem = "changed since it was written (its sha256 differs from the sidecar's)"
        print(f"[h2r-eval] cached features {path} are damaged ({problem}); encoding them again", file=sys.stderr)
        return None

    def demo_features(self, encoder: Encoder, demo_set: DemoSet, cameras: tuple[str, ...], seeds: list[int],
                      *, output: str = "pooled", progress: bool = True) -> list[dict[str, Any]]:
        """Per episode ``{"agent_pos", "actions"}`` (and ``"plans"`` where the demos have them) plus the
        encoder's outputs.

        ``output="pooled"``: ``"features"`` ``(T, C*D)``, the cameras concatenated. ``output="tokens"``:
        ``"tokens"`` ``{camera: (T, N, D)}``.
        """
        image_size = demo_set.meta["image_size"]
        views = cameras if encoder.needs_pixels else ("state",)
        if output == "tokens" and not encoder.needs_pixels:
            raise ValueError(f"{encoder.name} has no spatial tokens")
        out = []
        for seed in progress_bar(seeds, desc=f"features {encoder.name}", unit="ep", enabled=progress):
            ep = demo_set.episode(seed)
            per_cam = {cam: self.episode_features(encoder, ep, cam, image_size, output) for cam in views}
            item: dict[str, Any] = ep.training_labels()
            if output == "tokens":
                item["tokens"] = per_cam
            else:
                item["features"] = np.concatenate(list(per_cam.values()), axis=-1)
            out.append(item)
        return out


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".sha256")


def encode_frames(encoder: Encoder, frames: np.ndarray | None, states: np.ndarray, *, output: str = "pooled",
                  batch: int = ENCODE_BATCH) -> np.ndarray:
    """Run ``encoder`` over ``frames`` (uint8 ``(T, H, W, 3)``) in batches; float32 output."""
    n = len(states)
    chunks = []
    for i in range(0, n, batch):
        imgs = None if frames is None else frames[i : i + batch]
        if output == "tokens":
            chunks.append(encoder.tokens(imgs).numpy())
        else:
            chunks.append(encoder.encode(imgs, state=states[i : i + batch]).numpy())
    return np.concatenate(chunks).astype(np.float32, copy=False)
