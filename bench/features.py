"""Feature-extraction throughput: our cache path against a bare ``model(batch)`` loop, same run.

Ours is ``FeatureCache.episode_features`` on a fresh cache directory: uint8 frames -> the encoder's
preprocessing (resize if needed, normalise) -> ``inference_mode`` forward in batches of 64 -> one
``.npy`` written atomically. The peer is the loop a user would write: the same model, already
normalised float batches of the same size, ``with torch.inference_mode(): model.forward_features(x)``.
Both see the same frames; the two alternate, 3 repeats; images/s is the median. Target: ours >= 0.9x.

    python bench/features.py [--frames 256]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(len(__import__("os").sched_getaffinity(0)))

    import encoders
    from h2r_eval.data import Episode
    from h2r_eval.features import ENCODE_BATCH, FeatureCache

    rng = np.random.default_rng(0)
    print(f"images/s, batch {ENCODE_BATCH}, {args.frames} frames, median of {args.repeats} alternating repeats")
    print(f"{'encoder':34s} {'ours (cache path)':>18s} {'bare model(batch)':>18s} {'ratio':>7s}")
    for name, size in (("random-vit-tiny", 112), ("random-vit-b16", 224)):
        frames = min(args.frames, 128) if name == "random-vit-b16" else args.frames
        enc = encoders.make(name, input_size=size)
        pixels = rng.integers(0, 256, (frames, size, size, 3), dtype=np.uint8)
        episode = Episode(seed=0, pixels={"cam": pixels}, agent_pos=np.zeros((frames, 1), np.float32),
                          state=np.zeros((frames, 1), np.float32), actions=np.zeros((frames, 1), np.float32),
                          rewards=np.zeros(frames, np.float32), success=np.zeros(frames, bool),
                          subgoals=np.zeros((frames, 0), bool), subgoal_names=(), physics_warnings=np.zeros(frames, np.int32),
                          sha256="bench")
        batches = [enc.preprocess(pixels[i : i + ENCODE_BATCH]) for i in range(0, frames, ENCODE_BATCH)]
        ours, bare = [], []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                cache = FeatureCache(Path(tmp))
                t0 = time.perf_counter()
                cache.episode_features(enc, episode, "cam", size)
                ours.append(frames / (time.perf_counter() - t0))
                assert cache.frames_encoded == frames
            t0 = time.perf_counter()
            with torch.inference_mode():
                for x in batches:
                    enc.model.forward_features(x)
            bare.append(frames / (time.perf_counter() - t0))
        ratio = statistics.median(ours) / statistics.median(bare)
        print(f"{name + f' @ {size}px':34s} {statistics.median(ours):18.1f} {statistics.median(bare):18.1f} {ratio:6.2f}x",
              flush=True)


if __name__ == "__main__":
    main()
