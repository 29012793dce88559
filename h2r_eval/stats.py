"""Statistics of success rates and scores, from scipy where it has them.

* :func:`wilson_interval` -- scipy's ``binomtest(k, n).proportion_ci(method="wilson")``;
* :func:`mcnemar_exact` -- exact McNemar: a two-sided binomial test on the discordant pairs;
* :func:`sign_flip_test` -- paired sign-flip permutation test of a mean difference (scipy's
  ``permutation_test(permutation_type="samples")``), for scores such as PushT's coverage;
* :func:`bootstrap_mean_interval` -- scipy's percentile bootstrap of a mean;
* :func:`iqm` -- the interquartile mean (scipy's ``trim_mean(x, 0.25)``);
* :func:`stratified_bootstrap` -- a confidence interval for an aggregate over tasks (their mean or
  IQM), resampling evaluation episodes *within* each task with a seeded NumPy ``Generator``
  (resampling training runs, as rliable does, is degenerate with 1-3 training seeds).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as sps

CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0
N_RESAMPLES = 2000


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    Returns:
        ``(low, high)`` in ``[0, 1]``; ``(0.0, 1.0)`` when ``n == 0``.

    Raises:
        ValueError: unless ``0 <= successes <= n``.
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes}/{n}")
    if n == 0:
        return 0.0, 1.0
    ci = sps.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class PairedResult:
    """A paired comparison of B against A on the same evaluation episodes."""

    n: int
    """Paired episodes."""
    difference: float
    """Mean of B - A (success: in [-1, 1]; scores: in their units)."""
    p_value: float
    """Two-sided."""
    test: str
    """The test's name, for footers."""
    a_only: int = 0
    """McNemar: pairs where only A succeeded."""
    b_only: int = 0
    """McNemar: pairs where only B succeeded."""


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> PairedResult:
    """Exact McNemar test of paired successes: a two-sided binomial test of ``b_only`` out of the
    discordant pairs at 1/2 (p = 1 when there are none)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    if a.shape != b.shape:
        raise ValueError(f"paired outcomes need equal lengths, got {a.shape} and {b.shape}")
    a_only, b_only = int((a & ~b).sum()), int((b & ~a).sum())
    p = 1.0 if a_only + b_only == 0 else float(sps.binomtest(b_only, a_only + b_only, 0.5).pvalue)
    return PairedResult(len(a), float(b.mean() - a.mean()) if len(a) else 0.0, p, "exact McNemar", a_only, b_only)


def sign_flip_test(a: Sequence[float], b: Sequence[float], *, seed: int = BOOTSTRAP_SEED,
                   n_resamples: int = N_RESAMPLES) -> PairedResult:
    """Paired sign-flip permutation test of ``mean(b - a) == 0`` (exact when ``2**n <= n_resamples``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired values need equal lengths, got {a.shape} and {b.shape}")
    d = b - a
    if len(d) == 0 or np.allclose(d, 0.0):
        return PairedResult(len(d), 0.0, 1.0, "paired sign-flip permutation")
    res = sps.permutation_test((b, a), lambda x, y: np.mean(x - y), permutation_type="samples",
                               n_resamples=n_resamples, rng=np.random.default_rng(seed))
    return PairedResult(len(d), float(d.mean()), float(res.pvalue), "paired sign-flip permutation")


def paired_values(a: Mapping[Any, dict], b: Mapping[Any, dict], *, metric: str | None = None,
                  hit: Callable[[dict], bool] | None = None) -> tuple[list, list]:
    """The outcomes of the episodes two maps ``{pairing key: episode}`` share, in key order: each
    episode's ``metric`` when one is named, else ``hit(episode)`` (default: its ``success``)."""
    shared = sorted(set(a) & set(b))
    if metric is not None:
        return [a[k][metric] for k in shared], [b[k][metric] for k in shared]
    hit = hit or (lambda e: bool(e["success"]))
    return [hit(a[k]) for k in shared], [hit(b[k]) for k in shared]


def paired_test(a: Sequence, b: Sequence, *, by_metric: bool) -> PairedResult:
    """:func:`sign_flip_test` on metric values, :func:`mcnemar_exact` on successes."""
    return sign_flip_test(a, b) if by_metric else mcnemar_exact(a, b)


def bootstrap_mean_interval(x: Sequence[float], *, confidence: float = CONFIDENCE, seed: int = BOOTSTRAP_SEED,
                            n_resamples: int = N_RESAMPLES) -> tuple[float, float]:
    """Percentile bootstrap interval of a mean (a single value's interval is that value)."""
    x = np.asarray(x, float)
    if len(x) < 2 or np.allclose(x, x[0]):
        v = float(x[0]) if len(x) else float("nan")
        return v, v
    res = sps.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=n_resamples, method="percentile",
                        rng=np.random.default_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def iqm(x: Sequence[float]) -> float:
    """Interquartile mean: the mean of the middle 50% (scipy's ``trim_mean(x, 0.25)``)."""
    return float(sps.trim_mean(np.asarray(x, float), 0.25))


def stratified_bootstrap(groups: Sequence[Sequence[float]], aggregate: Callable[[np.ndarray], float] = np.mean, *,
                         confidence: float = CONFIDENCE, seed: int = BOOTSTRAP_SEED,
                         n_resamples: int = N_RESAMPLES) -> tuple[float, float, float]:
    """An aggregate over tasks and its percentile interval, resampling episodes within each task.

    Args:
        groups: Per task, its per-episode values (success 0/1, or scores).
        aggregate: Maps the vector of per-task means to one number (``np.mean`` or :func:`iqm`).

    Returns:
        ``(point, low, high)``.
    """
    arrays = [np.asarray(g, float) for g in groups if len(g)]
    if not arrays:
        return float("nan"), float("nan"), float("nan")
    point = float(aggregate(np.array([g.mean() for g in arrays])))
    rng = np.random.default_rng(seed)
    # (n_resamples, tasks): each task's mean over a resample of its own episodes
    means = np.stack([g[rng.integers(0, len(g), (n_resamples, len(g)))].mean(axis=1) for g in arrays], axis=1)
    boot = means.mean(axis=1) if aggregate is np.mean else np.apply_along_axis(aggregate, 1, means)
    alpha = (1.0 - confidence) / 2.0
    return point, float(np.quantile(boot, alpha)), float(np.quantile(boot, 1.0 - alpha))
