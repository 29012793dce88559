"""Shared timing helpers for the benchmarks: interleaved medians against a peer in the same run."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

os.environ.setdefault("MUJOCO_GL", "egl")


def interleaved_ms(ours: Callable[[], object], peer: Callable[[], object], *, frames: int = 200, warmup: int = 20,
                   repeats: int = 3, between: Callable[[], object] | None = None,
                   before_each: Callable[[], object] | None = None) -> tuple[list[float], list[float], list[float]]:
    """Per repeat, the median ms of ``ours()``, of ``peer()`` (called alternately) and of their paired difference.

    Each repeat warms both up with ``warmup`` calls, then times ``frames`` calls of each, interleaved,
    so drift on the machine affects both alike; the order
    alternates every call. ``between`` (untimed) runs before every pair, ``before_each`` (untimed)
    before every single call.
    """
    between = between or (lambda: None)
    before_each = before_each or (lambda: None)
    ours_med, peer_med, paired = [], [], []
    for _ in range(repeats):
        for _ in range(warmup):
            between()
            ours()
            peer()
        a, b = [], []
        for i in range(frames):
            between()
            # Alternate which goes first, so neither always runs on caches the other warmed.
            first, second = (ours, peer) if i % 2 == 0 else (peer, ours)
            before_each()
            t0 = time.perf_counter_ns()
            first()
            t1 = time.perf_counter_ns()
            before_each()
            t2 = time.perf_counter_ns()
            second()
            t3 = time.perf_counter_ns()
            ta, tb = ((t1 - t0), (t3 - t2)) if i % 2 == 0 else ((t3 - t2), (t1 - t0))
            a.append(ta / 1e6)
            b.append(tb / 1e6)
        ours_med.append(statistics.median(a))
        peer_med.append(statistics.median(b))
        paired.append(statistics.median(x - y for x, y in zip(a, b)))
    return ours_med, peer_med, paired


def fmt(values: list[float]) -> str:
    return "/".join(f"{v:.3f}" for v in values)
