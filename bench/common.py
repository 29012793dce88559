"""Shared timing helpers for the benchmarks: interleaved medians against a peer in the same run."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

os.environ.setdefault("MUJOCO_GL", "egl")


def interleaved_ms(ours: Callable[[], object], peer: Callable[[], object], *, frames: int = 200, warmup: int = 20,
                   repeats: int = 3, between: Callable[[], object] | None = None) -> tuple[list[float], list[float]]:
    """Per repeat, the median ms of ``ours()`` and of ``peer()``, called alternately.

    Each repeat warms both up with ``warmup`` calls, then times ``frames`` calls of each, interleaved,
    so drift on the machine affects both alike. ``between`` (untimed) runs before every pair.
    """
    between = between or (lambda: None)
    ours_med, peer_med = [], []
    for _ in range(repeats):
        for _ in range(warmup):
            between()
            ours()
            peer()
        a, b = [], []
        for _ in range(frames):
            between()
            t0 = time.perf_counter_ns()
            ours()
            t1 = time.perf_counter_ns()
            peer()
            t2 = time.perf_counter_ns()
            a.append((t1 - t0) / 1e6)
            b.append((t2 - t1) / 1e6)
        ours_med.append(statistics.median(a))
        peer_med.append(statistics.median(b))
    return ours_med, peer_med


def fmt(values: list[float]) -> str:
    return "/".join(f"{v:.3f}" for v in values)
