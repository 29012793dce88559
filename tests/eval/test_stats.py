"""Statistics against known values, and the stratified bootstrap's coverage on a simulated case."""

from __future__ import annotations

import numpy as np
import pytest

from h2r_eval.stats import (
    bootstrap_mean_interval,
    iqm,
    mcnemar_exact,
    sign_flip_test,
    stratified_bootstrap,
    wilson_interval,
)


@pytest.mark.parametrize(
    "k,n,expected",
    [(0, 10, (0.0, 0.2775)), (5, 10, (0.2366, 0.7634)), (10, 10, (0.7225, 1.0)), (18, 25, (0.5242, 0.8572))],
)
def test_wilson_interval(k, n, expected):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(expected[0], abs=1e-4) and hi == pytest.approx(expected[1], abs=1e-4)


def test_wilson_rejects_bad_counts():
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_exact_mcnemar_is_a_binomial_test_on_the_discordant_pairs():
    # 1 pair where only A succeeds, 9 where only B does, 10 ties: p = 2 * P(X <= 1 | 10, 1/2) = 22/1024
    a = [1] * 1 + [0] * 9 + [1] * 5 + [0] * 5
    b = [0] * 1 + [1] * 9 + [1] * 5 + [0] * 5
    res = mcnemar_exact(a, b)
    assert (res.a_only, res.b_only, res.n) == (1, 9, 20)
    assert res.p_value == pytest.approx(22 / 1024) and res.difference == pytest.approx(0.4)
    assert mcnemar_exact([1, 0, 1], [1, 0, 1]).p_value == 1.0  # no discordant pair
    assert mcnemar_exact([1, 0, 0, 0, 0], [0, 1, 1, 1, 1]).p_value == pytest.approx(0.375)  # 2 * 5/32
    with pytest.raises(ValueError):
        mcnemar_exact([1, 0], [1])


def test_sign_flip_test_is_exact_on_small_samples():
    # 4 positive differences: the one extreme sign pattern of 2^4 on each side -> p = 2/16
    res = sign_flip_test([0.1, 0.2, 0.3, 0.4], [0.2, 0.4, 0.5, 0.6])
    assert res.difference == pytest.approx(0.175) and res.p_value == pytest.approx(0.125)
    assert sign_flip_test([0.5, 0.5], [0.5, 0.5]).p_value == 1.0


def test_iqm_and_bootstrap_of_a_mean():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(4.5)  # mean of 3..6
    assert iqm([2.0, 2.0, 2.0, 2.0]) == 2.0
    lo, hi = bootstrap_mean_interval(np.linspace(0, 1, 41))
    assert lo < 0.5 < hi and hi - lo < 0.4
    assert bootstrap_mean_interval([0.3]) == (0.3, 0.3)


def test_stratified_bootstrap_covers_the_truth_about_95_percent_of_the_time():
    truth = np.array([0.3, 0.5, 0.8])
    rng = np.random.default_rng(1)
    hits, sims = 0, 1000
    for s in range(sims):
        tasks = [rng.random(40) < p for p in truth]
        _, lo, hi = stratified_bootstrap(tasks, np.mean, seed=s, n_resamples=1000)
        hits += lo <= truth.mean() <= hi
    assert 0.92 <= hits / sims <= 0.98, hits / sims  # percentile intervals run slightly narrow at n = 40


def test_stratified_bootstrap_resamples_within_tasks_only():
    point, lo, hi = stratified_bootstrap([[1.0] * 10, [0.0] * 10])  # no within-task variance
    assert point == lo == hi == 0.5
    point, lo, hi = stratified_bootstrap([[1, 0, 1, 1], [0, 0, 1, 0], [1, 1, 1, 1]], iqm)
    assert lo <= point <= hi and point == pytest.approx(iqm([0.75, 0.25, 1.0]))
