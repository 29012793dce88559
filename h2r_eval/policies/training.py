"""What every policy's training shares: the epoch loop and per-dimension standardisation."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from h2r_base.progress import progress_bar


def run_epochs(n_samples: int, step: Callable[[torch.Tensor], float], *, epochs: int, batch_size: int,
               generator: torch.Generator, progress: bool = True, desc: str = "train",
               min_batch: int = 1, every: int | None = None,
               on_checkpoint: Callable[[int], None] | None = None) -> list[float]:
    """Shuffle ``n_samples`` with ``generator`` every epoch and call ``step(indices)`` per batch.

    Args:
        step: Runs one optimiser step on the samples ``indices`` and returns its loss.
        min_batch: Smaller trailing batches are skipped (BatchNorm needs two samples).
        every, on_checkpoint: ``on_checkpoint(epoch)`` after every ``every``-th epoch but the last
            (max-over-training evaluation); it must leave the model as it found it.

    Returns:
        The mean loss of every epoch.
    """
    losses = []
    bar = progress_bar(range(epochs), desc=desc, unit="epoch", enabled=progress)
    for _ in bar:
        order = torch.randperm(n_samples, generator=generator)
        total, steps = 0.0, 0
        for i in range(0, n_samples, batch_size):
            idx = order[i : i + batch_size]
            if len(idx) < min_batch:
                continue
            total += step(idx)
            steps += 1
        losses.append(total / max(steps, 1))
        bar.set_postfix(loss=f"{losses[-1]:.4f}")
        if every and on_checkpoint is not None and len(losses) % every == 0 and len(losses) < epochs:
            on_checkpoint(len(losses))
    return losses


def gradient_steps(n_samples: int, *, epochs: int, batch_size: int, min_batch: int = 1) -> int:
    """The optimiser steps :func:`run_epochs` takes: what a training budget really is (epochs hide it)."""
    full, rest = divmod(n_samples, batch_size)
    return epochs * (full + (1 if rest >= min_batch and rest > 0 else 0))


class Standardiser:
    """Per-dimension affine scaling of demo data (the last axis): ``(x - mean) / std``.

    Built from data it is the mean / std (``mode="mean_std"``) or maps each dimension's demo range onto
    ``[-1, 1]`` (``mode="min_max"``: ``mean`` is the range's centre, ``std`` its half-width) -- lerobot's
    two normalisation modes. :meth:`inverse` maps a policy's output back.
    """

    def __init__(self, x: np.ndarray | None = None, *, mean=None, std=None, mode: str = "mean_std"):
        if x is not None:
            flat = x.reshape(-1, x.shape[-1])
            if mode == "mean_std":
                mean, std = flat.mean(0), flat.std(0) + 1e-6
            elif mode == "min_max":
                lo, hi = flat.min(0), flat.max(0)
                mean, std = (hi + lo) / 2, (hi - lo) / 2 + 1e-6
            else:
                raise ValueError(f"normalisation mode must be mean_std or min_max, got '{mode}'")
        self.mean = np.asarray(mean, np.float32)
        self.std = np.asarray(std, np.float32)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)

    def inverse(self, y: np.ndarray) -> np.ndarray:
        return (y * self.std + self.mean).astype(np.float32)

    def as_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> Standardiser:
        return cls(mean=d["mean"], std=d["std"])
