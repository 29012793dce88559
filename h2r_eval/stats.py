"""Statistics of success rates and scores, from scipy where it has them.

* :func:`wilson_interval` -- scipy's ``binomtest(k, n).proportion_ci(method="wilson")``;
* :func:`mcnemar_exact` -- exact McNemar: a two-sided binomial test on the discordant pairs;
* :func:`sign_flip_test` -- paired sign-flip permutation test of a mean difference (scipy's
  ``permutation_test(permutation_type="samples")``), for scores such as PushT's coverage;
* :func:`bootstrap_mean_interval` -- scipy's percentile bootstrap of a mean;
* :func:`iqm` -- the interquartile mean (scipy's ``trim_mean(x, 0.25)``);
* :func:`stratified_bootstrap` -- a confidence interval for an aggregate over tasks (their mean or
  IQM), resampling evaluation episodes *within* each task with a seeded NumPy ``Generator``
  (resampling training runs, as rliable does, is degenerate with 1-3 training seeds);
* :func:`mcnemar_power`, :func:`mcnemar_mde`, :func:`mcnemar_episodes` -- the power of the exact
  McNemar test, the minimum detectable difference and the episodes a difference needs (exact sums
  over the binomial distribution of discordant pairs); :func:`score_power` and friends, the normal
  analogue for the paired sign-flip test of scores; :func:`detectable`, the MDE of a comparison made.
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
    sd: float | None = None
    """Sign-flip: the standard deviation of the paired differences (ddof 1)."""

    @property
    def discordance(self) -> float:
        """McNemar: the share of pairs where exactly one side succeeded."""
        return (self.a_only + self.b_only) / self.n if self.n else 0.0


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> PairedResult:
    """Exact McNemar test of paired successes: a two-sided binomial test of ``b_only`` out of the
    discordant pairs at 1/2 (p = 1 when there are none)."""
    x, y = np.asarray(a, bool), np.asarray(b, bool)
    if x.shape != y.shape:
        raise ValueError(f"paired outcomes need equal lengths, got {x.shape} and {y.shape}")
    a_only, b_only = int((x & ~y).sum()), int((y & ~x).sum())
    p = 1.0 if a_only + b_only == 0 else float(sps.binomtest(b_only, a_only + b_only, 0.5).pvalue)
    return PairedResult(len(x), float(y.mean() - x.mean()) if len(x) else 0.0, p, "exact McNemar", a_only, b_only)


def sign_flip_test(a: Sequence[float], b: Sequence[float], *, seed: int = BOOTSTRAP_SEED,
                   n_resamples: int = N_RESAMPLES) -> PairedResult:
    """Paired sign-flip permutation test of ``mean(b - a) == 0`` (exact when ``2**n <= n_resamples``)."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.shape != y.shape:
        raise ValueError(f"paired values need equal lengths, got {x.shape} and {y.shape}")
    d = y - x
    sd = float(d.std(ddof=1)) if len(d) > 1 else 0.0
    if len(d) == 0 or np.allclose(d, 0.0):
        return PairedResult(len(d), 0.0, 1.0, "paired sign-flip permutation", sd=sd)
    res = sps.permutation_test((y, x), lambda u, v: np.mean(u - v), permutation_type="samples",
                               n_resamples=n_resamples, rng=np.random.default_rng(seed))
    return PairedResult(len(d), float(d.mean()), float(res.pvalue), "paired sign-flip permutation", sd=sd)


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


def stratified_bootstrap(groups: Sequence[Sequence[float]], aggregate: Callable[[Any], float] = np.mean, *,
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


# --- power -------------------------------------------------------------------------------------
#: The two-sided level and the power every minimum detectable difference (MDE) is computed for.
MDE_ALPHA, MDE_POWER = 0.05, 0.8
#: The share of discordant pairs assumed where none is given or observed (``h2r-eval power``'s
#: default): between two pixel encoders here it was 0.13-0.18 pooled on CortexBench and 0.37 on the
#: dense RLBench re-makes at ``quick`` (docs/VALIDITY.md, Resolution).
DEFAULT_DISCORDANCE = 0.3


def _check_level(alpha: float, power: float | None = None) -> None:
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    if power is not None and not 0.0 < power < 1.0:
        raise ValueError(f"power must be in (0, 1), got {power}")


def mcnemar_rejects(d: np.ndarray, alpha: float = MDE_ALPHA) -> np.ndarray:
    """Per number of discordant pairs ``d``, the largest ``k`` (B-only pairs) in the lower rejection
    region of the two-sided exact McNemar test at ``alpha`` (``-1``: the region is empty). The test
    is symmetric: ``k`` rejects iff ``k <= r`` or ``k >= d - r``. Its p-value at p = 1/2 is
    ``min(1, 2 min(F(k), 1 - F(k - 1)))``, what scipy's ``binomtest`` gives."""
    d = np.asarray(d, int)
    r = sps.binom.ppf(alpha / 2, d, 0.5).astype(int)  # the smallest k with F(k) >= alpha / 2
    r = np.where(sps.binom.cdf(r, d, 0.5) * 2 <= alpha, r, r - 1)
    return np.where(d > 0, np.minimum(r, (d - 1) // 2), -1)


def mcnemar_power(n: int, discordance: float, delta: float, alpha: float = MDE_ALPHA) -> float:
    """Power of the two-sided exact McNemar test over ``n`` paired episodes.

    Each pair is independently discordant with probability ``discordance``; B - A (in success
    probability) is ``delta``, so a pair is B-only with probability ``(discordance + delta) / 2``.
    The power is the exact sum over the binomial number of discordant pairs ``D`` of the chance that
    the B-only count of ``D`` falls in the test's rejection region.

    Raises:
        ValueError: ``|delta| > discordance``, a discordance outside [0, 1] or ``n < 0``.
    """
    _check_level(alpha)
    if n < 0 or not 0.0 <= discordance <= 1.0 or abs(delta) > discordance + 1e-12:
        raise ValueError(f"need n >= 0, 0 <= |delta| <= discordance <= 1; got n={n}, delta={delta}, "
                         f"discordance={discordance}")
    if n == 0 or discordance == 0.0:
        return 0.0
    d = np.arange(n + 1)
    weight = sps.binom.pmf(d, n, discordance)
    r = mcnemar_rejects(d, alpha)
    q = min(1.0, max(0.0, (discordance + delta) / (2 * discordance)))
    lower = np.where(r >= 0, sps.binom.cdf(r, d, q), 0.0)
    upper = np.where(r >= 0, sps.binom.sf(d - r - 1, d, q), 0.0)
    return float(np.clip(np.sum(weight * (lower + upper)), 0.0, 1.0))


def _smallest(pred, lo: float, hi: float, *, tol: float = 1e-4) -> float:
    """The smallest x in (lo, hi] with ``pred(x)`` (``pred`` monotone, ``pred(hi)`` true), by bisection."""
    while hi - lo > tol:
        mid = (lo + hi) / 2
        if pred(mid):
            hi = mid
        else:
            lo = mid
    return hi


def mcnemar_mde(n: int, discordance: float, alpha: float = MDE_ALPHA, power: float = MDE_POWER) -> float | None:
    """The smallest B - A (a success-rate fraction) the exact McNemar test detects with ``power`` over
    ``n`` paired episodes, at discordance ``max(discordance, delta)`` (a difference of ``delta`` needs at
    least that share of discordant pairs); ``None`` when not even 1.0 is detectable."""
    _check_level(alpha, power)
    ok = lambda delta: mcnemar_power(n, max(discordance, delta), delta, alpha) >= power
    if not ok(1.0):
        return None
    return _smallest(ok, 0.0, 1.0)


def _smallest_n(ok, max_n: int) -> int | None:
    hi = 1
    while not ok(hi):
        if hi >= max_n:
            return None
        hi = min(max_n, hi * 2)
    lo = hi // 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def mcnemar_episodes(delta: float, discordance: float, alpha: float = MDE_ALPHA, power: float = MDE_POWER,
                     max_n: int = 1_000_000) -> int | None:
    """Paired episodes per comparison that detect B - A = ``delta`` with ``power`` (exact McNemar at
    discordance ``max(discordance, |delta|)``), found by bisection on n (a discrete test's power is
    not monotone in n: a neighbour a few episodes away may also reach it); ``None`` beyond ``max_n``."""
    _check_level(alpha, power)
    if not 0.0 < abs(delta) <= 1.0:
        raise ValueError(f"delta must be in (0, 1], got {delta}")
    d = max(discordance, abs(delta))
    return _smallest_n(lambda n: mcnemar_power(n, d, abs(delta), alpha) >= power, max_n)


def score_power(n: int, sd: float, delta: float, alpha: float = MDE_ALPHA) -> float:
    """Power of the paired sign-flip test of a mean score difference ``delta``, by its normal
    analogue (a paired z-test with the differences' standard deviation ``sd``)."""
    _check_level(alpha)
    if n <= 0 or sd <= 0:
        return 0.0
    z = sps.norm.ppf(1 - alpha / 2)
    shift = abs(delta) * np.sqrt(n) / sd
    return float(sps.norm.cdf(shift - z) + sps.norm.cdf(-shift - z))


def score_mde(n: int, sd: float, alpha: float = MDE_ALPHA, power: float = MDE_POWER) -> float | None:
    """The smallest mean score difference the paired sign-flip test detects with ``power`` (normal
    analogue: ``(z_{1-alpha/2} + z_power) sd / sqrt(n)``); ``None`` without spread or episodes."""
    _check_level(alpha, power)
    if n <= 0 or sd <= 0:
        return None
    return float((sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power)) * sd / np.sqrt(n))


def score_episodes(delta: float, sd: float, alpha: float = MDE_ALPHA, power: float = MDE_POWER) -> int | None:
    """Paired episodes that detect a mean score difference ``delta`` (normal analogue)."""
    _check_level(alpha, power)
    if delta == 0 or sd <= 0:
        return None
    return int(np.ceil(((sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power)) * sd / abs(delta)) ** 2))


def detectable(result: PairedResult | None, alpha: float = MDE_ALPHA, power: float = MDE_POWER) -> float | None:
    """The MDE of a comparison made: over its ``n`` pairs at its observed discordance (McNemar) or
    spread of differences (scores); in the result's units (a success fraction, or the score's)."""
    if result is None or not result.n:
        return None
    if result.test == "exact McNemar":
        return mcnemar_mde(result.n, result.discordance, alpha, power)
    return score_mde(result.n, result.sd or 0.0, alpha, power)


def episodes_for(delta: float, result: PairedResult | None, alpha: float = MDE_ALPHA,
                 power: float = MDE_POWER) -> int | None:
    """Episodes per comparison that would detect ``delta`` (a success fraction, or score units) with
    the discordance (or spread) ``result`` observed; :data:`DEFAULT_DISCORDANCE` without one."""
    if delta == 0:
        return None
    if result is not None and result.test != "exact McNemar":
        return score_episodes(delta, result.sd or 0.0, alpha, power)
    d = result.discordance if result is not None and result.n else DEFAULT_DISCORDANCE
    return mcnemar_episodes(max(-1.0, min(1.0, delta)), d, alpha, power)
